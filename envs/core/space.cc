#include "envs/core/space.h"

#include <cmath>
#include <cstring>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace surgym::envs {
namespace {

constexpr std::size_t kDictAlignment = 8;

std::size_t align_up(std::size_t n) {
  return (n + kDictAlignment - 1) / kDictAlignment * kDictAlignment;
}

std::size_t product(const std::vector<int>& shape) {
  std::size_t n = 1;
  for (int d : shape) n *= static_cast<std::size_t>(d);
  return n;
}

double element(const std::byte* data, DType dtype, std::size_t i) {
  switch (dtype) {
    case DType::kFloat32: {
      float v;
      std::memcpy(&v, data + i * sizeof(float), sizeof v);
      return v;
    }
    case DType::kUInt8:
      return static_cast<double>(std::to_integer<std::uint8_t>(data[i]));
    case DType::kInt64: {
      std::int64_t v;
      std::memcpy(&v, data + i * sizeof v, sizeof v);
      return static_cast<double>(v);
    }
  }
  return 0;
}

std::string format_number(double v) {
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  std::ostringstream s;
  s << v;
  if (s.str().find_first_of(".en") == std::string::npos) s << ".0";
  return s.str();
}

std::string values_of(std::int64_t n) { return "{0, ..., " + std::to_string(n - 1) + "}"; }

}  // namespace

std::size_t dtype_size(DType dtype) {
  switch (dtype) {
    case DType::kFloat32:
      return 4;
    case DType::kUInt8:
      return 1;
    case DType::kInt64:
      return 8;
  }
  return 0;
}

const char* dtype_name(DType dtype) {
  switch (dtype) {
    case DType::kFloat32:
      return "float32";
    case DType::kUInt8:
      return "uint8";
    case DType::kInt64:
      return "int64";
  }
  return "?";
}

Space Space::box(std::vector<int> shape, std::vector<double> low, std::vector<double> high,
                 DType dtype) {
  if (dtype == DType::kInt64) throw std::invalid_argument("Box: dtype int64 is not supported");
  const std::size_t n = product(shape);
  if (low.size() != n || high.size() != n)
    throw std::invalid_argument("Box: bounds have " + std::to_string(low.size()) + "/" +
                                std::to_string(high.size()) + " elements, shape needs " +
                                std::to_string(n));
  for (std::size_t i = 0; i < n; ++i)
    if (!(low[i] <= high[i]))
      throw std::invalid_argument("Box: low[" + std::to_string(i) + "] > high");
  Space s;
  s.kind_ = Kind::kBox;
  s.dtype_ = dtype;
  s.shape_ = std::move(shape);
  s.low_ = std::move(low);
  s.high_ = std::move(high);
  return s;
}

Space Space::box(std::vector<int> shape, double low, double high, DType dtype) {
  const std::size_t n = product(shape);
  return box(std::move(shape), std::vector<double>(n, low), std::vector<double>(n, high), dtype);
}

Space Space::discrete(std::int64_t n) {
  if (n < 1) throw std::invalid_argument("Discrete: n must be >= 1");
  Space s;
  s.kind_ = Kind::kDiscrete;
  s.dtype_ = DType::kInt64;
  s.nvec_ = {n};
  return s;
}

Space Space::multi_discrete(std::vector<std::int64_t> nvec) {
  if (nvec.empty()) throw std::invalid_argument("MultiDiscrete: nvec is empty");
  for (auto n : nvec)
    if (n < 1) throw std::invalid_argument("MultiDiscrete: every n must be >= 1");
  Space s;
  s.kind_ = Kind::kMultiDiscrete;
  s.dtype_ = DType::kInt64;
  s.shape_ = {static_cast<int>(nvec.size())};
  s.nvec_ = std::move(nvec);
  return s;
}

Space Space::dict(std::vector<std::pair<std::string, Space>> entries) {
  if (entries.empty()) throw std::invalid_argument("Dict: no entries");
  for (const auto& [name, space] : entries)
    if (space.kind() == Kind::kDict)
      throw std::invalid_argument("Dict: nested Dict '" + name + "'");
  Space s;
  s.kind_ = Kind::kDict;
  s.entries_ = std::move(entries);
  return s;
}

std::size_t Space::size() const {
  switch (kind_) {
    case Kind::kBox:
      return product(shape_);
    case Kind::kDiscrete:
      return 1;
    case Kind::kMultiDiscrete:
      return nvec_.size();
    case Kind::kDict: {
      std::size_t n = 0;
      for (const auto& e : entries_) n += e.second.size();
      return n;
    }
  }
  return 0;
}

std::size_t Space::byte_size() const {
  if (kind_ != Kind::kDict) return size() * dtype_size(dtype_);
  std::size_t bytes = 0;
  for (const auto& e : entries_) bytes = align_up(bytes) + e.second.byte_size();
  return bytes;
}

std::size_t Space::entry_offset(const std::string& name) const {
  std::size_t offset = 0;
  for (const auto& [entry_name, space] : entries_) {
    offset = align_up(offset);
    if (entry_name == name) return offset;
    offset += space.byte_size();
  }
  throw std::invalid_argument("Dict has no entry '" + name + "'");
}

const Space* Space::entry(const std::string& name) const {
  for (const auto& [entry_name, space] : entries_)
    if (entry_name == name) return &space;
  return nullptr;
}

bool Space::contains(const std::byte* obs) const {
  switch (kind_) {
    case Kind::kBox:
      for (std::size_t i = 0; i < low_.size(); ++i) {
        const double v = element(obs, dtype_, i);
        if (!std::isfinite(v) || v < low_[i] || v > high_[i]) return false;
      }
      return true;
    case Kind::kDiscrete:
    case Kind::kMultiDiscrete:
      for (std::size_t i = 0; i < nvec_.size(); ++i) {
        const double v = element(obs, dtype_, i);
        if (v < 0 || v >= static_cast<double>(nvec_[i])) return false;
      }
      return true;
    case Kind::kDict: {
      std::size_t offset = 0;
      for (const auto& e : entries_) {
        offset = align_up(offset);
        if (!e.second.contains(obs + offset)) return false;
        offset += e.second.byte_size();
      }
      return true;
    }
  }
  return false;
}

std::string Space::check_action(std::span<const double> action) const {
  if (kind_ == Kind::kDict) return "Dict action spaces are not supported";
  if (action.size() != size())
    return "action has " + std::to_string(action.size()) + " elements, " + describe() + " needs " +
           std::to_string(size());
  // Messages are built only on failure: this runs inside every step().
  auto at = [&](std::size_t i) {
    return "action[" + std::to_string(i) + "] = " + format_number(action[i]);
  };
  for (std::size_t i = 0; i < action.size(); ++i) {
    const double v = action[i];
    if (std::isnan(v)) return at(i) + " is NaN";
    if (kind_ == Kind::kBox) {
      if (v < low_[i] || v > high_[i])
        return at(i) + " is outside [" + format_number(low_[i]) + ", " + format_number(high_[i]) +
               "]";
    } else if (v != std::floor(v) || v < 0 || v >= static_cast<double>(nvec_[i])) {
      return at(i) + " is not in " + values_of(nvec_[i]);
    }
  }
  return "";
}

void Space::sample(common::Rng& rng, std::span<double> action) const {
  if (kind_ == Kind::kDict) throw std::invalid_argument("cannot sample a Dict action");
  for (std::size_t i = 0; i < size(); ++i) {
    if (kind_ != Kind::kBox) {
      action[i] = static_cast<double>(rng.below(static_cast<std::uint64_t>(nvec_[i])));
    } else if (std::isfinite(low_[i]) && std::isfinite(high_[i])) {
      action[i] = rng.uniform(low_[i], high_[i]);
    } else {
      const double v = rng.normal();
      action[i] = std::isfinite(low_[i])    ? low_[i] + std::abs(v)
                  : std::isfinite(high_[i]) ? high_[i] - std::abs(v)
                                            : v;
    }
  }
}

std::string Space::describe() const {
  std::ostringstream s;
  switch (kind_) {
    case Kind::kBox: {
      // One number when all elements share the bound, else the list (elided when long).
      auto bound = [](const std::vector<double>& b) {
        bool uniform = true;
        for (double v : b) uniform = uniform && v == b.front();
        if (uniform) return b.empty() ? std::string("?") : format_number(b.front());
        if (b.size() > 8) return std::string("[...]");
        std::string list = "[";
        for (std::size_t i = 0; i < b.size(); ++i) list += (i ? ", " : "") + format_number(b[i]);
        return list + "]";
      };
      s << "Box(" << bound(low_) << ", " << bound(high_) << ", (";
      for (std::size_t i = 0; i < shape_.size(); ++i) s << (i ? "," : "") << shape_[i];
      s << (shape_.size() == 1 ? ",), " : "), ") << dtype_name(dtype_) << ")";
      break;
    }
    case Kind::kDiscrete:
      s << "Discrete(" << nvec_[0] << ")";
      break;
    case Kind::kMultiDiscrete:
      s << "MultiDiscrete([";
      for (std::size_t i = 0; i < nvec_.size(); ++i) s << (i ? "," : "") << nvec_[i];
      s << "])";
      break;
    case Kind::kDict:
      s << "Dict(";
      for (std::size_t i = 0; i < entries_.size(); ++i)
        s << (i ? ", " : "") << entries_[i].first << ": " << entries_[i].second.describe();
      s << ")";
      break;
  }
  return s.str();
}

}  // namespace surgym::envs
