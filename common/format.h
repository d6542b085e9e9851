// Numbers as the project writes them in CSV cells, JSON-side text and reports.
#pragma once

#include <string>

namespace surgym::common {

// Nine significant digits ("%.9g"): enough to tell float32 values apart, short in a table.
std::string format_number(double value);
// The shortest text that reads back as exactly `value` (std::to_chars).
std::string format_exact(double value);

}  // namespace surgym::common
