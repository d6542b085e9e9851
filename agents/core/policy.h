// What acts in an env: a scripted controller, an expert, a trained network. One interface for
// evaluation, videos, behavioural cloning's experts and DAgger's driver.
//
// A policy acts on a batch of observations laid out as a VectorEnv's (slot i at i * stride
// bytes); a single env is a batch of one. Policies that read their env's simulator state (the
// colon's scripted baselines) are made for one env and act on batches of one.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "envs/core/env.h"

namespace surgym::agents {

// `count` observations, slot i at data + i * stride bytes.
struct ObservationBatch {
  const std::byte* data = nullptr;
  std::size_t stride = 0;
  int count = 0;

  static ObservationBatch one(std::span<const std::byte> obs) {
    return {obs.data(), obs.size(), 1};
  }
  std::span<const std::byte> slot(int i) const {
    return {data + static_cast<std::size_t>(i) * stride, stride};
  }
};

class Policy {
 public:
  virtual ~Policy() = default;
  // Called when slot `slot`'s episode starts (after its env's reset).
  virtual void reset(int slot) { (void)slot; }
  // Writes obs.count x action-size doubles into `actions`, slot-major, each inside the action
  // space. No heap allocation once a first call has sized the policy's scratch.
  virtual void act(const ObservationBatch& obs, std::span<double> actions) = 0;
  // Who chose slot 0's last action, for video overlays ("policy", "grid", "human (oracle)").
  virtual std::string in_control() const = 0;
  // Counters of slot 0's current episode (e.g. supervision interventions), as (name, value).
  virtual std::vector<std::pair<std::string, double>> episode_stats() const { return {}; }

  // One env's observation buffer and action.
  void act_one(std::span<const std::byte> obs, std::span<double> action) {
    act(ObservationBatch::one(obs), action);
  }
};

// Makes the policy called `name` for `env` (its seed seeds any sampling it does); throws
// std::invalid_argument listing the names it knows, or saying why `env` does not fit.
using PolicyMaker = std::function<std::unique_ptr<Policy>(const std::string& name, envs::Env& env,
                                                          std::uint64_t seed)>;

}  // namespace surgym::agents
