// A hyper-parameter value as a training run's key=value params hold it.
#pragma once

#include <sstream>
#include <string>
#include <type_traits>

namespace surgym::testing {

template <class T>
std::string param(const T& value) {
  if constexpr (std::is_convertible_v<T, std::string>) {
    return value;
  } else if constexpr (std::is_same_v<T, bool>) {
    return value ? "true" : "false";
  } else if constexpr (std::is_integral_v<T>) {
    return std::to_string(value);
  } else {
    std::ostringstream text;
    text.precision(17);
    text << value;
    return text.str();
  }
}

}  // namespace surgym::testing
