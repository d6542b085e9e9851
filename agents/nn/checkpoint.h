// The checkpoint container: a versioned binary file with a JSON header (what the file holds:
// algorithm, env, architecture and sizes, training progress) and named binary sections (float
// parameters, optimiser moments, RNG state, ...), closed by a 64-bit checksum. Written to a
// temporary file and renamed over the target, so a crash never leaves a half-written file under
// the real name.
//
// Layout: "SURGYMCK" | u32 version | u64 header bytes | header JSON |
//         u32 section count | per section: u32 name bytes | name | u64 data bytes | data |
//         u64 FNV-1a checksum of everything before it. Integers little-endian.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

namespace surgym::agents::nn {

// A missing, truncated, damaged or foreign checkpoint; the message names the file and the fault.
class CheckpointError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class Checkpoint {
 public:
  static constexpr std::uint32_t kVersion = 1;

  nlohmann::json header;

  // Stores a copy of the values as section `name` (replacing one of the same name).
  void put(const std::string& name, std::span<const float> values);
  void put(const std::string& name, std::span<const double> values);
  void put(const std::string& name, std::span<const std::uint64_t> values);
  bool has(const std::string& name) const { return sections_.count(name) != 0; }
  // The section's values; throws CheckpointError naming the section when it is absent or its
  // size is not `count` values (count < 0: any size).
  std::vector<float> floats(const std::string& name, long long count = -1) const;
  std::vector<double> doubles(const std::string& name, long long count = -1) const;
  std::vector<std::uint64_t> words(const std::string& name, long long count = -1) const;

  // Serialised bytes (deterministic: sections in name order, header keys sorted).
  std::vector<std::byte> serialize() const;
  // Writes atomically: `path`.tmp, flushed, then renamed over `path`.
  void save(const std::filesystem::path& path) const;
  static Checkpoint load(const std::filesystem::path& path);
  static Checkpoint parse(std::span<const std::byte> bytes, const std::string& source);

 private:
  template <typename T>
  void put_raw(const std::string& name, std::span<const T> values);
  template <typename T>
  std::vector<T> get_raw(const std::string& name, long long count) const;

  std::map<std::string, std::vector<std::byte>> sections_;
  std::string source_ = "checkpoint";
};

}  // namespace surgym::agents::nn
