#include "common/csv.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cstddef>
#include <fstream>
#include <limits>
#include <stdexcept>
#include <string_view>
#include <system_error>
#include <utility>

namespace surgym::common {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::string trim(std::string_view s) {
  const auto first = s.find_first_not_of(" \t");
  if (first == std::string_view::npos) return "";
  return std::string(s.substr(first, s.find_last_not_of(" \t") - first + 1));
}

// The cells of one CSV line; a cell may be double-quoted ("" inside is a quote).
std::vector<std::string> split_cells(const std::string& line, const std::string& where) {
  std::vector<std::string> cells;
  std::string cell;
  bool quoted = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c != '"') {
        cell += c;
      } else if (i + 1 < line.size() && line[i + 1] == '"') {
        cell += '"';
        ++i;
      } else {
        quoted = false;
      }
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      cells.push_back(trim(cell));
      cell.clear();
    } else {
      cell += c;
    }
  }
  if (quoted) throw std::runtime_error(where + ": a quote is not closed");
  cells.push_back(trim(cell));
  return cells;
}

// Parses a whole cell as a number; empty and "nan" are NaN.
bool parse_number(const std::string& cell, double* out) {
  std::string lower = cell;
  for (char& c : lower) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (lower.empty() || lower == "nan" || lower == "-nan" || lower == "+nan") {
    *out = kNaN;
    return true;
  }
  const char* begin = cell.data();
  const char* end = begin + cell.size();
  if (*begin == '+') ++begin;
  const auto [stop, error] = std::from_chars(begin, end, *out);
  return error == std::errc() && stop == end;
}

std::string quoted_excerpt(const std::string& s) {
  return "'" + (s.size() > 40 ? s.substr(0, 37) + "..." : s) + "'";
}

}  // namespace

int Table::column(const std::string& name) const {
  const auto it = std::find(columns.begin(), columns.end(), name);
  return it == columns.end() ? -1 : static_cast<int>(it - columns.begin());
}

std::vector<double> Table::values(const std::string& name) const {
  const int c = column(name);
  if (c < 0) {
    std::string list;
    for (const auto& n : columns) list += (list.empty() ? "" : ", ") + n;
    throw std::runtime_error(source + ": no column '" + name + "'; columns: " + list);
  }
  std::vector<double> out;
  out.reserve(rows.size());
  for (const auto& r : rows) out.push_back(r[static_cast<std::size_t>(c)]);
  return out;
}

Table read_csv(const std::filesystem::path& path) {
  const std::string file = path.string();
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec))
    throw std::runtime_error(file + ": is a directory, not a CSV file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(file + ": cannot open the CSV file");
  Table t;
  t.source = file;
  bool have_header = false;
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (number == 1 && line.starts_with("\xEF\xBB\xBF")) line.erase(0, 3);  // a UTF-8 BOM
    if (trim(line).empty()) continue;
    const std::string where = file + ":" + std::to_string(number);
    std::vector<std::string> cells = split_cells(line, where);
    if (!have_header) {
      for (std::size_t c = 0; c < cells.size(); ++c) {
        if (cells[c].empty())
          throw std::runtime_error(where + ": column " + std::to_string(c + 1) +
                                   " of the header has no name");
        if (std::find(cells.begin(), cells.begin() + static_cast<std::ptrdiff_t>(c), cells[c]) !=
            cells.begin() + static_cast<std::ptrdiff_t>(c))
          throw std::runtime_error(where + ": column '" + cells[c] + "' is named twice");
      }
      t.columns = std::move(cells);
      have_header = true;
      continue;
    }
    if (cells.size() != t.columns.size())
      throw std::runtime_error(where + ": " + std::to_string(cells.size()) +
                               (cells.size() == 1 ? " cell" : " cells") + ", but the header has " +
                               std::to_string(t.columns.size()) + " columns");
    std::vector<double>& row = t.rows.emplace_back(cells.size());
    for (std::size_t c = 0; c < cells.size(); ++c)
      if (!parse_number(cells[c], &row[c]))
        throw std::runtime_error(where + ": " + quoted_excerpt(cells[c]) + " in column '" +
                                 t.columns[c] + "' is not a number");
  }
  if (in.bad()) throw std::runtime_error(file + ": cannot read the CSV file");
  if (!have_header)
    throw std::runtime_error(file + ": empty file; expected a header line naming the columns");
  return t;
}

}  // namespace surgym::common
