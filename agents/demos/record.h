// Recording demonstrations: a policy drives one env for N episodes and each episode becomes a
// DemoEpisode (observations, actions, rewards, costs, terminated / truncated, infos).
// Deterministic: episode k is reset with seed + k, as `surgym eval --seed` seeds its episodes,
// so `eval` with the same seed replays the recorded episodes.
#pragma once

#include <cstdint>
#include <functional>

#include "agents/core/policy.h"
#include "agents/demos/demo_file.h"
#include "envs/core/env.h"

namespace surgym::agents::demos {

struct RecordOptions {
  int episodes = 10;
  std::uint64_t seed = 0;  // episode k: seed + k
};

// The DemoSet's header for `env` (id, spaces, info fields; no episodes); env_args and policy
// are the caller's to fill in.
DemoSet demo_header(const envs::Env& env);

// Runs the episodes; `on_episode` gets each finished one (episode index, the episode). `stop`
// (may be empty) is asked before each episode: true ends the recording there. Returns the
// episodes recorded.
int record_demos(envs::Env& env, Policy& policy, const RecordOptions& options,
                 const std::function<void(int, const DemoEpisode&)>& on_episode,
                 const std::function<bool()>& stop = {});

}  // namespace surgym::agents::demos
