// What an env family declares in its register.cc: its envs, its scripted policies, and what the
// tools draw or check for its envs (video overlays, trajectory plots, property files). The suite
// (envs/suite/suite.h) lists the families; the CLI asks it and never names a family's types.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "agents/core/policy.h"
#include "envs/core/env.h"
#include "envs/core/registry.h"

namespace surgym::envs::suite {

// A scripted policy (controller, expert) a family offers by name (`--policy NAME`).
struct NamedPolicy {
  std::string name;
  std::string help;  // one line for help texts
  // Makes it for `env` (a batch of one unless it says otherwise); throws std::invalid_argument
  // saying which envs it drives when `env` is not one of them.
  std::function<std::unique_ptr<agents::Policy>(Env& env, std::uint64_t seed)> make;
};

// Drawing on a video's camera views (e.g. the colon's detected lumen and the capsule's path).
class VideoOverlay {
 public:
  virtual ~VideoOverlay() = default;
  // After each env reset: forget what the last episode drew.
  virtual void new_episode() = 0;
  // Once per composed frame, before its views are drawn on: record the env's state.
  virtual void record() = 0;
  // Draws on camera `camera`'s view, `rgb` (size x size x 3, RGB).
  virtual void draw(const std::string& camera, int size, std::uint8_t* rgb) = 0;
};

// A picture of an evaluation's episodes (e.g. the colon's tip paths, like the thesis's Fig 5.9).
class TrajectoryPlot {
 public:
  virtual ~TrajectoryPlot() = default;
  // After each env reset.
  virtual void new_episode() = 0;
  // After each step, with the step's info fields.
  virtual void step(std::span<const double> info) = 0;
  // After the episode's last step (seeded `seed`), with its final info fields.
  virtual void end_episode(std::uint64_t seed, std::span<const double> info) = 0;
  // Writes the plot as a PNG of size x size pixels; throws if it cannot.
  virtual void save(const std::string& png, int size) = 0;
};

struct Family {
  std::string name;  // "colon"; error messages say "a colon env"
  // Adds the family's envs (with their quick-check arguments) to a registry.
  std::function<void(Registry&)> register_envs;
  std::vector<NamedPolicy> policies;
  // Optional: the supervision protocol around any policy acting in one of the family's envs
  // (the counted interventions come as the policy's episode_stats).
  std::function<std::unique_ptr<agents::Policy>(std::unique_ptr<agents::Policy>, Env&)> supervise;
  // Optional: a video overlay for one of its envs.
  std::function<std::unique_ptr<VideoOverlay>(Env&)> overlay;
  // Optional: a trajectory plot for one of its envs.
  std::function<std::unique_ptr<TrajectoryPlot>(Env&)> trajectory_plot;
  // The safety property files (agents/verify) its envs ship, by env id.
  std::map<std::string, std::string> property_files;
};

}  // namespace surgym::envs::suite
