// FNV-1a, 64 bit: the checksum of checkpoint files and the digests by which a resumed run checks
// that it reads the same data as before (not a cryptographic hash).
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <span>
#include <string>

namespace surgym::common {

constexpr std::uint64_t kFnvOffset = 0xcbf29ce484222325ull;

// Continues hash `h` over `bytes` (start from kFnvOffset).
inline std::uint64_t fnv1a(const void* data, std::size_t bytes, std::uint64_t h = kFnvOffset) {
  const auto* p = static_cast<const unsigned char*>(data);
  for (std::size_t i = 0; i < bytes; ++i) h = (h ^ p[i]) * 0x100000001b3ull;
  return h;
}
inline std::uint64_t fnv1a(std::span<const std::byte> bytes) {
  return fnv1a(bytes.data(), bytes.size());
}

// 16 hex digits.
inline std::string hex_digest(std::uint64_t h) {
  char text[24];
  std::snprintf(text, sizeof(text), "%016llx", static_cast<unsigned long long>(h));
  return text;
}

}  // namespace surgym::common
