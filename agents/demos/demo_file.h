// Demonstration files: episodes of a policy in an env, as HDF5 (the C library of Debian's
// libhdf5), in a layout close to robomimic's and Minari's so that their users' tools read it:
//
//   /                  attrs format = "surgym-demos", format_version = 1, env_id, env_args (JSON
//                      object), policy, observation_space and action_space (Gymnasium-like
//                      text), info_fields (strings)
//   /observation_space /action_space   the spaces, one group each (kind, shape, dtype, low, high,
//                      n or nvec; a Dict: its entries as subgroups, their order in attr keys)
//   /data              attrs total (steps of all episodes), num_episodes, env_args (robomimic's
//                      JSON: env_name, type, env_kwargs)
//   /data/demo_K       attrs num_samples (T, the episode's steps), seed (its reset seed)
//     obs              T+1 rows (Minari's convention): obs[t] is what the policy saw before
//                      actions[t], the last row what the final step returned. A Dict
//                      observation is a group with one dataset per entry (obs/observation,
//                      obs/desired_goal, ...), as robomimic's; images are uint8 (T+1, H, W, C)
//     actions          T rows: float64 for Box actions (T, *shape), int64 for Discrete (T) and
//                      MultiDiscrete (T, heads)
//     rewards, costs   T float64
//     terminated, truncated, dones   T uint8 (dones = terminated or truncated, robomimic's)
//     infos/<field>    T+1 float64 per info field of the env (the reset's info first)
//
// Readers check everything they rely on: a file that is not HDF5, a truncated one, an HDF5 file
// of another program, a missing or misshapen dataset each give a one-line DemoFileError naming
// the file and the fault.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "common/config.h"
#include "envs/core/space.h"

namespace surgym::agents::demos {

// A missing, damaged or foreign demonstration file; the message names the file and the fault.
class DemoFileError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// One episode. Observations are the env's raw buffers (observation_space.byte_size() bytes
// each, the layout of envs/core/space.h); actions as the env takes them (doubles).
struct DemoEpisode {
  std::uint64_t seed = 0;
  std::vector<std::byte> obs;   // (length() + 1) x obs bytes
  std::vector<double> actions;  // length() x action size
  std::vector<double> rewards, costs;
  std::vector<std::uint8_t> terminated, truncated;
  std::vector<double> infos;  // (length() + 1) x info fields

  long long length() const { return static_cast<long long>(rewards.size()); }
};

// What a file holds: the env, its spaces and the episodes.
struct DemoSet {
  std::string env_id;
  common::KeyValues env_args;
  std::string policy;  // who acted ("scripted", a checkpoint's path, ...)
  envs::Space observation_space, action_space;
  std::vector<std::string> info_fields;
  std::vector<DemoEpisode> episodes;

  long long total_steps() const;
};

// Writes a file episode by episode (so that a long recording holds one episode in memory), to
// PATH.tmp renamed over PATH by close(): an interrupted recording leaves no half-written file
// under the real name. Throws DemoFileError naming the file when it cannot be written, and
// std::invalid_argument when an episode's sizes do not fit the spaces.
class DemoWriter {
 public:
  // `header` gives the env, policy and spaces; its episodes are ignored.
  DemoWriter(const std::filesystem::path& path, const DemoSet& header);
  ~DemoWriter();  // without close(): the temporary file is removed
  DemoWriter(const DemoWriter&) = delete;
  DemoWriter& operator=(const DemoWriter&) = delete;

  void write(const DemoEpisode& episode);
  // Writes the totals, closes the file and renames it into place.
  void close();
  long long episodes() const { return episodes_; }

 private:
  struct File;
  std::unique_ptr<File> file_;
  std::filesystem::path path_, temporary_;
  long long episodes_ = 0, total_ = 0;
};

// Writes a whole set (DemoWriter, episode by episode).
void write_demos(const std::filesystem::path& path, const DemoSet& set);
// Reads a file written by write_demos (or any file of this layout).
DemoSet read_demos(const std::filesystem::path& path);
// Throws std::invalid_argument, one line naming `path`, unless `set` holds demonstrations of
// env `env_id` with these observation and action spaces (a learner's check of its input).
void check_demos_fit(const DemoSet& set, const std::string& path, const std::string& env_id,
                     const envs::Space& observation_space, const envs::Space& action_space);

}  // namespace surgym::agents::demos
