// The env checker: the contract every registered env must meet (Gymnasium's check_env, plus
// bitwise determinism and the VectorEnv equivalence surgym promises).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "envs/core/registry.h"

namespace surgym::envs {

struct CheckOptions {
  std::uint64_t seed = 7;
  int trajectory_steps = 200;            // steps compared for determinism and vector equivalence
  int max_steps_to_episode_end = 20000;  // budget for reaching the end of one episode
  int vector_envs = 3;
  std::vector<int> thread_counts = {1, 2};
};

struct CheckResult {
  std::string name;
  bool passed = false;
  std::string detail;  // why it failed, or what was checked
};

// Runs every check; a check that throws is reported as failed with the exception's message.
std::vector<CheckResult> check_env(const EnvFactory& factory, const CheckOptions& options = {});

}  // namespace surgym::envs
