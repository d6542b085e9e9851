#include "common/csv.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "tests/error_of.h"
#include "tests/temp_dir_test.h"

namespace surgym::common {
namespace {

using surgym::testing::error_of;

::testing::AssertionResult Contains(const std::string& text, const std::string& part) {
  if (text.find(part) != std::string::npos) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "'" << text << "' lacks '" << part << "'";
}

class CsvTest : public surgym::testing::TempDirTest {
 protected:
  std::string prefix() const override { return "csv_test"; }
};

TEST_F(CsvTest, ReadsHeaderNumbersAndMissingValues) {
  const auto path = write_file("log.csv",
                               "global_step,charts/episodic_return,charts/SPS\r\n"
                               "0,,100\r\n"
                               "128,1.5,nan\r\n"
                               "\r\n"
                               "256, -2e3 ,+7\r\n");
  const Table t = read_csv(path);
  EXPECT_EQ(t.source, path.string());
  ASSERT_EQ(t.columns,
            (std::vector<std::string>{"global_step", "charts/episodic_return", "charts/SPS"}));
  ASSERT_EQ(t.rows.size(), 3u);
  EXPECT_EQ(t.column("charts/SPS"), 2);
  EXPECT_EQ(t.column("losses/value_loss"), -1);
  EXPECT_EQ(t.values("global_step"), (std::vector<double>{0, 128, 256}));
  const auto ret = t.values("charts/episodic_return");
  EXPECT_TRUE(std::isnan(ret[0]));
  EXPECT_EQ(ret[1], 1.5);
  EXPECT_EQ(ret[2], -2000);
  const auto sps = t.values("charts/SPS");
  EXPECT_EQ(sps[0], 100);
  EXPECT_TRUE(std::isnan(sps[1]));
  EXPECT_EQ(sps[2], 7);
}

TEST_F(CsvTest, ReadsQuotedHeaderAndAHeaderOnlyFile) {
  const Table t = read_csv(write_file("quoted.csv", "\"a\",\"b, c\"\n"));
  EXPECT_EQ(t.columns, (std::vector<std::string>{"a", "b, c"}));
  EXPECT_TRUE(t.rows.empty());
  EXPECT_TRUE(t.values("b, c").empty());
}

TEST_F(CsvTest, WrongCellCountNamesTheLine) {
  const auto path = write_file("short.csv", "a,b\n1,2\n3\n");
  const std::string e = error_of([&] { read_csv(path); });
  EXPECT_TRUE(Contains(e, path.string() + ":3: 1 cell, but the header has 2 columns"));
  EXPECT_EQ(e.find('\n'), std::string::npos);
}

TEST_F(CsvTest, NonNumericCellNamesLineColumnAndCell) {
  const auto path = write_file("words.csv", "global_step,safety/lambda\n0,0.5\n8,high\n");
  EXPECT_TRUE(Contains(error_of([&] { read_csv(path); }),
                       path.string() + ":3: 'high' in column 'safety/lambda' is not a number"));
  const auto partly = write_file("partly.csv", "a\n12abc\n");
  EXPECT_TRUE(Contains(error_of([&] { read_csv(partly); }), ":2: '12abc' in column 'a'"));
}

TEST_F(CsvTest, BadHeaderIsAnError) {
  EXPECT_TRUE(Contains(error_of([&] { read_csv(write_file("twice.csv", "a,b,a\n1,2,3\n")); }),
                       ":1: column 'a' is named twice"));
  EXPECT_TRUE(Contains(error_of([&] { read_csv(write_file("unnamed.csv", "a,,c\n")); }),
                       ":1: column 2 of the header has no name"));
}

TEST_F(CsvTest, MissingOrEmptyFileIsAnError) {
  const auto missing = dir_ / "nope.csv";
  EXPECT_EQ(error_of([&] { read_csv(missing); }), missing.string() + ": cannot open the CSV file");
  const auto empty = write_file("empty.csv", "");
  EXPECT_TRUE(Contains(error_of([&] { read_csv(empty); }), empty.string() + ": empty file"));
  EXPECT_THROW(read_csv(dir_), std::runtime_error);
}

TEST_F(CsvTest, ValuesOfAnAbsentColumnNamesColumnAndFile) {
  const Table t = read_csv(write_file("log.csv", "global_step,charts/SPS\n0,1\n"));
  const std::string e = error_of([&] { t.values("charts/episodic_cost"); });
  EXPECT_TRUE(Contains(e, "log.csv: no column 'charts/episodic_cost'"));
  EXPECT_TRUE(Contains(e, "columns: global_step, charts/SPS"));
}

}  // namespace
}  // namespace surgym::common
