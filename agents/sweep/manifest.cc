#include "agents/sweep/manifest.h"

#include <mujoco/mujoco.h>

#include <Eigen/Core>
#include <opencv2/core/version.hpp>

#include "surgym/build_info.h"

namespace surgym::agents::sweep {
namespace {
#ifdef __clang__
constexpr const char* kCompiler = "clang " __clang_version__;
#else
constexpr const char* kCompiler = "gcc " __VERSION__;
#endif
}  // namespace

nlohmann::json build_manifest(const std::string& config_hash) {
  const std::string eigen = std::to_string(EIGEN_WORLD_VERSION) + "." +
                            std::to_string(EIGEN_MAJOR_VERSION) + "." +
                            std::to_string(EIGEN_MINOR_VERSION);
  return {{"format", "surgym-manifest-v1"},
          {"git_commit", SURGYM_GIT_COMMIT},
          {"git_dirty", SURGYM_GIT_DIRTY},
          {"mujoco", mj_versionString()},
          {"eigen", eigen},
          {"opencv", CV_VERSION},
          {"compiler", kCompiler},
          {"build_type", SURGYM_BUILD_TYPE},
          {"flags", SURGYM_CXX_FLAGS},
          {"config_hash", config_hash}};
}

std::vector<std::string> manifest_differences(const nlohmann::json& a, const nlohmann::json& b) {
  std::vector<std::string> out;
  for (const auto& [key, value] : a.items()) {
    if (key == "config_hash" || key == "resumed_by") continue;
    const auto other = b.find(key);
    if (other == b.end() || *other != value)
      out.push_back(key + ": " + value.dump() + " vs " +
                    (other == b.end() ? std::string("(missing)") : other->dump()));
  }
  return out;
}

nlohmann::json relaunched_manifest(const nlohmann::json& existing, const nlohmann::json& current) {
  if (!existing.is_object() || existing.value("format", "") != current.value("format", ""))
    return current;
  nlohmann::json out = existing;
  const nlohmann::json& last =
      out.contains("resumed_by") && out["resumed_by"].is_array() && !out["resumed_by"].empty()
          ? out["resumed_by"].back()
          : out;
  if (!manifest_differences(last, current).empty() || !manifest_differences(current, last).empty())
    out["resumed_by"].push_back(current);
  return out;
}

}  // namespace surgym::agents::sweep
