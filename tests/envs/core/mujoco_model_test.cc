#include "envs/core/mujoco_model.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

namespace surgym::envs {
namespace {

std::string error_of(auto&& load) {
  try {
    load();
  } catch (const ModelError& e) {
    return e.what();
  }
  return "";
}

TEST(MujocoModelTest, LoadsInlineModel) {
  auto m = load_model_string("<mujoco><worldbody><geom name='g' size='1'/></worldbody></mujoco>",
                             "inline.xml");
  EXPECT_EQ(m->ngeom, 1);
  EXPECT_EQ(require_id(m.get(), mjOBJ_GEOM, "g"), 0);
  EXPECT_EQ(error_of([&] { require_id(m.get(), mjOBJ_GEOM, "nope"); }),
            "model has no geom named 'nope'");
}

TEST(MujocoModelTest, MalformedModelNamesFileAndMujocoMessage) {
  const std::string e = error_of([] { load_model_string("<mujoco><worldbody>", "broken.xml"); });
  EXPECT_EQ(e.rfind("broken.xml: ", 0), 0u) << e;
  EXPECT_GT(e.size(), std::string("broken.xml: ").size());
  const std::string bad_attr = error_of([] {
    load_model_string("<mujoco><worldbody><geom size='x'/></worldbody></mujoco>", "a.xml");
  });
  EXPECT_NE(bad_attr.find("a.xml"), std::string::npos);
}

TEST(MujocoModelTest, MissingAndMalformedFiles) {
  EXPECT_EQ(error_of([] { load_model_file("/nonexistent/model.xml"); }),
            "/nonexistent/model.xml: no such model file");
  const auto path = std::filesystem::temp_directory_path() / "surgym_bad_model.xml";
  std::ofstream(path) << "<mujoco><worldbody><body></mujoco>";
  const std::string e = error_of([&] { load_model_file(path.string()); });
  EXPECT_EQ(e.rfind(path.string() + ": ", 0), 0u) << e;
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace surgym::envs
