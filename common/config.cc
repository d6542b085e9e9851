#include "common/config.h"

namespace surgym::common {

std::pair<std::string, std::string> split_key_value(const std::string& argument) {
  const auto eq = argument.find('=');
  if (eq == std::string::npos || eq == 0)
    throw ConfigError("expected key=value, got '" + argument + "'");
  return {argument.substr(0, eq), argument.substr(eq + 1)};
}

}  // namespace surgym::common
