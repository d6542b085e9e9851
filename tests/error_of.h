// Test helper: the message of the exception `f` throws, or "" when it throws none.
#pragma once

#include <exception>
#include <string>

namespace surgym::testing {

std::string error_of(auto&& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

}  // namespace surgym::testing
