// What produced a run's numbers: the code (git commit, local changes), the libraries (MuJoCo,
// Eigen, OpenCV), the compiler and its flags, and a hash of the run's configuration. Written
// beside every sweep run; a report that merges runs built differently says so.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

namespace surgym::agents::sweep {

// The manifest of this build for a run whose configuration hashes to `config_hash`.
nlohmann::json build_manifest(const std::string& config_hash);

// The fields of two manifests that describe the build (all but config_hash and resumed_by) and
// differ, as "field: a vs b" lines; empty when they were built alike.
std::vector<std::string> manifest_differences(const nlohmann::json& a, const nlohmann::json& b);

// A run's manifest once `current` launches it again: the build that started the run stays on
// top, and a launch by another build than the last one is added to its "resumed_by" list, so
// that a run trained by one build and resumed (or only evaluated) by another says so. A
// missing or damaged `existing` gives `current`.
nlohmann::json relaunched_manifest(const nlohmann::json& existing, const nlohmann::json& current);

}  // namespace surgym::agents::sweep
