#include "common/format.h"

#include <charconv>
#include <cstdio>

namespace surgym::common {

std::string format_number(double value) {
  char text[32];
  std::snprintf(text, sizeof(text), "%.9g", value);
  return text;
}

std::string format_exact(double value) {
  char text[32];
  const auto result = std::to_chars(text, text + sizeof(text), value);
  return std::string(text, result.ptr);
}

}  // namespace surgym::common
