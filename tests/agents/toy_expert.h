// Test helper: Target-v0's expert (tests/agents/toy_env.h, Discrete(3): left, stay, right):
// always towards the target, the demonstrator of the learner tests that imitate.
#pragma once

#include <cstring>
#include <span>
#include <string>

#include "agents/core/policy.h"

namespace surgym::testing {

class TowardsTarget : public agents::Policy {
 public:
  void act(const agents::ObservationBatch& obs, std::span<double> action) override {
    float x[2];
    std::memcpy(x, obs.data, sizeof(x));
    action[0] = x[1] > x[0] ? 2 : 0;
  }
  std::string in_control() const override { return "towards"; }
};

}  // namespace surgym::testing
