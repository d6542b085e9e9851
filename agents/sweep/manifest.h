// What produced a run's numbers: the code (git commit, local changes), the libraries (MuJoCo,
// Eigen, OpenCV), the compiler and its flags, and a hash of the run's configuration. Written
// beside every sweep run; a report that merges runs built differently says so.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

namespace surgym::agents::sweep {

// The manifest of this build for a run whose configuration hashes to `config_hash`.
nlohmann::json build_manifest(const std::string& config_hash);

// The fields of two manifests that describe the build (all but config_hash) and differ, as
// "field: a vs b" lines; empty when they were built alike.
std::vector<std::string> manifest_differences(const nlohmann::json& a, const nlohmann::json& b);

}  // namespace surgym::agents::sweep
