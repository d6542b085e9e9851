// Loading MuJoCo models with errors that name the file and MuJoCo's message, and owning
// handles for mjModel / mjData.
#pragma once

#include <mujoco/mujoco.h>

#include <memory>
#include <stdexcept>
#include <string>

namespace surgym::envs {

class ModelError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct ModelDeleter {
  void operator()(mjModel* m) const { mj_deleteModel(m); }
};
struct DataDeleter {
  void operator()(mjData* d) const { mj_deleteData(d); }
};
using ModelPtr = std::unique_ptr<mjModel, ModelDeleter>;
using DataPtr = std::unique_ptr<mjData, DataDeleter>;

// Loads an MJCF (or .mjb) file; throws ModelError "<path>: <MuJoCo's message>".
ModelPtr load_model_file(const std::string& path);
// Compiles MJCF text; `name` (e.g. "fixture.xml") appears in errors.
ModelPtr load_model_string(const std::string& xml, const std::string& name);
DataPtr make_data(const mjModel* model);

// Id of a named object; throws ModelError naming the object type and the name.
int require_id(const mjModel* model, mjtObj type, const std::string& name);

}  // namespace surgym::envs
