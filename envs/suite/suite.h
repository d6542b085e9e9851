// The env suite: every env family surgym ships, and what the tools ask of them. A C++ user gets
// every env from registry(); the CLI finds an env's scripted policies, supervision, overlays,
// trajectory plots and property files here, by env id, without naming a family's types.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "agents/core/policy.h"
#include "envs/core/env.h"
#include "envs/core/registry.h"
#include "envs/suite/family.h"

namespace surgym::envs::suite {

// The shipped families, in the suite's order (fixture, colon).
const std::vector<Family>& families();
// The global registry (Registry::global()) with every family's envs, registered once.
Registry& registry();
// The family that registered env `id`; nullptr for an env no family ships.
const Family* family_of(const std::string& id);
// The family of `env` (of the env a wrapper wraps, when the wrapper keeps no id of its own).
const Family* family_of(Env& env);

// "random" (uniform samples of the action space, its own stream seeded `seed`) or a family's
// scripted policy for `env`; `supervised` wraps it in the env's family's supervision protocol.
// Throws std::invalid_argument listing the known names, or saying why `env` does not fit.
std::unique_ptr<agents::Policy> make_policy(const std::string& name, Env& env, std::uint64_t seed,
                                            bool supervised);
// `policy` under the supervision protocol of `env`'s family; throws std::invalid_argument when
// the family has none.
std::unique_ptr<agents::Policy> supervise(std::unique_ptr<agents::Policy> policy, Env& env);
// The names make_policy knows, "random, pcontroller, ...", for help texts and errors.
std::string policy_names();

// The video overlay of `env`'s family; nullptr when it has none.
std::unique_ptr<VideoOverlay> make_overlay(Env& env);
// The trajectory plot of `env`'s family; throws std::invalid_argument naming the families that
// have one when `env`'s has none.
std::unique_ptr<TrajectoryPlot> make_trajectory_plot(Env& env);
// The property file env `id` ships; "" when it ships none.
std::string property_file(const std::string& id);
// The env ids that ship a property file, for error messages.
std::vector<std::string> envs_with_property_files();

}  // namespace surgym::envs::suite
