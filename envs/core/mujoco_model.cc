#include "envs/core/mujoco_model.h"

#include <cstring>
#include <filesystem>

namespace surgym::envs {

ModelPtr load_model_file(const std::string& path) {
  if (!std::filesystem::exists(path)) throw ModelError(path + ": no such model file");
  char error[1000] = "";
  mjModel* m = path.ends_with(".mjb") ? mj_loadModel(path.c_str(), nullptr)
                                      : mj_loadXML(path.c_str(), nullptr, error, sizeof error);
  if (m == nullptr)
    throw ModelError(path + ": " + (error[0] ? error : "MuJoCo could not load the model"));
  return ModelPtr(m);
}

ModelPtr load_model_string(const std::string& xml, const std::string& name) {
  // The VFS is a large struct (thousands of file slots): keep it off the stack.
  auto vfs = std::make_unique<mjVFS>();
  mj_defaultVFS(vfs.get());
  if (mj_makeEmptyFileVFS(vfs.get(), name.c_str(), static_cast<int>(xml.size())) != 0)
    throw ModelError(name + ": cannot create an in-memory model file");
  const int slot = mj_findFileVFS(vfs.get(), name.c_str());
  std::memcpy(vfs->filedata[slot], xml.data(), xml.size());
  char error[1000] = "";
  mjModel* m = mj_loadXML(name.c_str(), vfs.get(), error, sizeof error);
  mj_deleteVFS(vfs.get());
  if (m == nullptr)
    throw ModelError(name + ": " + (error[0] ? error : "MuJoCo could not compile it"));
  return ModelPtr(m);
}

DataPtr make_data(const mjModel* model) {
  mjData* d = mj_makeData(model);
  if (d == nullptr) throw ModelError("MuJoCo could not allocate mjData");
  return DataPtr(d);
}

int require_id(const mjModel* model, mjtObj type, const std::string& name) {
  const int id = mj_name2id(model, type, name.c_str());
  if (id < 0)
    throw ModelError(std::string("model has no ") + mju_type2Str(type) + " named '" + name + "'");
  return id;
}

}  // namespace surgym::envs
