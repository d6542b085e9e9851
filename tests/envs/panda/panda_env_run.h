// One Panda env with its buffers and views into its Dict observation, shared by the Panda tests.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

#include "envs/core/env.h"

namespace surgym::envs::panda::test_support {

// E: Env, or PandaEnv where a test needs the arm or the config.
template <class E>
struct EnvRun {
  std::unique_ptr<E> env;
  std::vector<std::byte> obs;
  std::vector<double> info, action;

  explicit EnvRun(std::unique_ptr<E> e) : env(std::move(e)) {
    obs.resize(env->spec().observation_space.byte_size());
    info.resize(env->spec().info_fields.size());
    action.resize(env->spec().action_space.size());
  }
  const float* entry(const char* name) const {
    return reinterpret_cast<const float*>(obs.data() +
                                          env->spec().observation_space.entry_offset(name));
  }
  const float* observation() const { return entry("observation"); }
  const float* achieved() const { return entry("achieved_goal"); }
  const float* desired() const { return entry("desired_goal"); }
  void reset(std::uint64_t seed) { env->reset(seed, obs, info); }
  StepResult step() { return env->step(action, obs, info); }
};

}  // namespace surgym::envs::panda::test_support
