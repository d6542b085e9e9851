// Gymnasium spaces: Box, Discrete, MultiDiscrete and Dict, as one copyable value type.
//
// Buffers: an observation of a space is `byte_size()` bytes laid out flat, row-major; Box
// elements have the Box's dtype, Discrete / MultiDiscrete elements are int64, and a Dict is
// its entries in order, each starting at an 8-byte aligned offset. Actions are always passed
// as `size()` doubles (integers for the discrete spaces), which keeps action batches simple.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "common/rng.h"

namespace surgym::envs {

enum class DType { kFloat32, kUInt8, kInt64 };
std::size_t dtype_size(DType dtype);
const char* dtype_name(DType dtype);

class Space {
 public:
  enum class Kind { kBox, kDiscrete, kMultiDiscrete, kDict };

  // Box with per-element bounds (low/high of size prod(shape)) or one bound for all elements.
  static Space box(std::vector<int> shape, std::vector<double> low, std::vector<double> high,
                   DType dtype = DType::kFloat32);
  static Space box(std::vector<int> shape, double low, double high, DType dtype = DType::kFloat32);
  // Values {0, ..., n-1}.
  static Space discrete(std::int64_t n);
  // Element j takes values {0, ..., nvec[j]-1}.
  static Space multi_discrete(std::vector<std::int64_t> nvec);
  static Space dict(std::vector<std::pair<std::string, Space>> entries);

  Kind kind() const { return kind_; }
  DType dtype() const { return dtype_; }
  const std::vector<int>& shape() const { return shape_; }
  const std::vector<double>& low() const { return low_; }
  const std::vector<double>& high() const { return high_; }
  const std::vector<std::int64_t>& nvec() const { return nvec_; }
  const std::vector<std::pair<std::string, Space>>& entries() const { return entries_; }

  // Number of scalar elements (for a Dict: over all entries).
  std::size_t size() const;
  // Bytes of one observation buffer of this space (see the layout above).
  std::size_t byte_size() const;
  // Byte offset of Dict entry `name` inside an observation buffer; throws if absent.
  std::size_t entry_offset(const std::string& name) const;
  // Dict entry `name`, or nullptr when this is not a Dict or has no such entry.
  const Space* entry(const std::string& name) const;

  // True when `obs` (byte_size() bytes) is a member: finite, inside the bounds, integral.
  bool contains(const std::byte* obs) const;
  // "" when `action` is a valid action of this space, else a one-line reason naming the element.
  std::string check_action(std::span<const double> action) const;
  // Writes a uniformly random action (Box: uniform in the bounds, or normal where unbounded).
  void sample(common::Rng& rng, std::span<double> action) const;

  // Gymnasium-like description, e.g. "Box(-1.0, 1.0, (2,), float32)".
  std::string describe() const;

 private:
  Kind kind_ = Kind::kBox;
  DType dtype_ = DType::kFloat32;
  std::vector<int> shape_;
  std::vector<double> low_, high_;
  std::vector<std::int64_t> nvec_;
  std::vector<std::pair<std::string, Space>> entries_;
};

}  // namespace surgym::envs
