// The CSV tables of numbers the learners log (progress.csv) and the tools read back: plots, sweep
// reports, the reward-curve regression.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace surgym::common {

// A CSV file of numbers under a header line: rows[r][c] is column c of data row r. A missing
// value (an empty cell, "nan") is NaN.
struct Table {
  std::vector<std::string> columns{};
  std::vector<std::vector<double>> rows{};
  std::string source{};  // the file it was read from, named in errors

  // Index of the column `name`, -1 if there is none.
  int column(const std::string& name) const;
  // The column `name`, one value per row. Throws std::runtime_error naming the column and the
  // file (and the columns there are) if there is none.
  std::vector<double> values(const std::string& name) const;
};

// Reads a CSV table: the first line names the columns, each further line holds one number per
// column (blank lines are skipped; cells may be double-quoted; "inf" and "nan" are numbers).
// Throws std::runtime_error, one line "file:line: problem", on a missing or empty file, a bad
// header (empty or repeated name), a row with the wrong number of cells, or a cell that is not a
// number.
Table read_csv(const std::filesystem::path& path);

}  // namespace surgym::common
