// Policies the CLI can roll out by name (`--policy random`); learners add trained ones.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <string>

#include "envs/core/env.h"

namespace surgym::tools {

class Policy {
 public:
  virtual ~Policy() = default;
  // Writes an action for observation `obs` (the env's observation buffer).
  virtual void act(std::span<const std::byte> obs, std::span<double> action) = 0;
};

// Throws std::invalid_argument listing the known policy names.
std::unique_ptr<Policy> make_policy(const std::string& name, const envs::EnvSpec& spec,
                                    std::uint64_t seed);

}  // namespace surgym::tools
