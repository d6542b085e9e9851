#include "tools/surgym/plots.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "tests/error_of.h"

namespace surgym::tools {
namespace {

using surgym::testing::error_of;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

::testing::AssertionResult Contains(const std::string& text, const std::string& part) {
  if (text.find(part) != std::string::npos) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "'" << text << "' lacks '" << part << "'";
}

// Each test gets its own folder: the tests run as parallel processes.
class PlotsTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = std::filesystem::temp_directory_path() /
           ("plots_test_" + std::to_string(getpid()) + "_" + info->name());
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  std::filesystem::path write_file(const std::string& name, const std::string& text) {
    const auto path = dir_ / name;
    std::ofstream(path, std::ios::binary) << text;
    return path;
  }
  std::filesystem::path dir_;
};

// How many pixels of `region` of a BGR image are within `tolerance` of the RGB colour `rgb`.
int count_colour(const cv::Mat& image, const cv::Rect& region, std::array<std::uint8_t, 3> rgb,
                 int tolerance = 30) {
  int n = 0;
  for (int y = region.y; y < region.y + region.height; ++y)
    for (int x = region.x; x < region.x + region.width; ++x) {
      const cv::Vec3b p = image.at<cv::Vec3b>(y, x);
      if (std::abs(p[2] - rgb[0]) <= tolerance && std::abs(p[1] - rgb[1]) <= tolerance &&
          std::abs(p[0] - rgb[2]) <= tolerance)
        ++n;
    }
  return n;
}

int count_not_white(const cv::Mat& image) {
  int n = 0;
  for (int y = 0; y < image.rows; ++y)
    for (int x = 0; x < image.cols; ++x)
      if (image.at<cv::Vec3b>(y, x) != cv::Vec3b(255, 255, 255)) ++n;
  return n;
}

TEST_F(PlotsTest, ReadsHeaderNumbersAndMissingValues) {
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

TEST_F(PlotsTest, ReadsQuotedHeaderAndAHeaderOnlyFile) {
  const Table t = read_csv(write_file("quoted.csv", "\"a\",\"b, c\"\n"));
  EXPECT_EQ(t.columns, (std::vector<std::string>{"a", "b, c"}));
  EXPECT_TRUE(t.rows.empty());
  EXPECT_TRUE(t.values("b, c").empty());
}

TEST_F(PlotsTest, WrongCellCountNamesTheLine) {
  const auto path = write_file("short.csv", "a,b\n1,2\n3\n");
  const std::string e = error_of([&] { read_csv(path); });
  EXPECT_TRUE(Contains(e, path.string() + ":3: 1 cell, but the header has 2 columns"));
  EXPECT_EQ(e.find('\n'), std::string::npos);
}

TEST_F(PlotsTest, NonNumericCellNamesLineColumnAndCell) {
  const auto path = write_file("words.csv", "global_step,safety/lambda\n0,0.5\n8,high\n");
  EXPECT_TRUE(Contains(error_of([&] { read_csv(path); }),
                       path.string() + ":3: 'high' in column 'safety/lambda' is not a number"));
  const auto partly = write_file("partly.csv", "a\n12abc\n");
  EXPECT_TRUE(Contains(error_of([&] { read_csv(partly); }), ":2: '12abc' in column 'a'"));
}

TEST_F(PlotsTest, BadHeaderIsAnError) {
  EXPECT_TRUE(Contains(error_of([&] { read_csv(write_file("twice.csv", "a,b,a\n1,2,3\n")); }),
                       ":1: column 'a' is named twice"));
  EXPECT_TRUE(Contains(error_of([&] { read_csv(write_file("unnamed.csv", "a,,c\n")); }),
                       ":1: column 2 of the header has no name"));
}

TEST_F(PlotsTest, MissingOrEmptyFileIsAnError) {
  const auto missing = dir_ / "nope.csv";
  EXPECT_EQ(error_of([&] { read_csv(missing); }), missing.string() + ": cannot open the CSV file");
  const auto empty = write_file("empty.csv", "");
  EXPECT_TRUE(Contains(error_of([&] { read_csv(empty); }), empty.string() + ": empty file"));
  EXPECT_THROW(read_csv(dir_), std::runtime_error);
}

TEST_F(PlotsTest, ValuesOfAnAbsentColumnNamesColumnAndFile) {
  const Table t = read_csv(write_file("log.csv", "global_step,charts/SPS\n0,1\n"));
  const std::string e = error_of([&] { t.values("charts/episodic_cost"); });
  EXPECT_TRUE(Contains(e, "log.csv: no column 'charts/episodic_cost'"));
  EXPECT_TRUE(Contains(e, "columns: global_step, charts/SPS"));
}

TEST(MovingAverage, SkipsMissingValues) {
  const std::vector<double> y = {1, 2, kNaN, 4, 6};
  const auto two = moving_average(y, 2);
  const std::vector<double> expect_two = {1, 1.5, 2, 4, 5};
  ASSERT_EQ(two.size(), y.size());
  for (std::size_t i = 0; i < y.size(); ++i) EXPECT_DOUBLE_EQ(two[i], expect_two[i]) << i;
  const auto three = moving_average(y, 3);
  const std::vector<double> expect_three = {1, 1.5, 1.5, 3, 5};
  for (std::size_t i = 0; i < y.size(); ++i) EXPECT_DOUBLE_EQ(three[i], expect_three[i]) << i;
  const auto one = moving_average(y, 1);
  EXPECT_TRUE(std::isnan(one[2]));
  EXPECT_EQ(one[4], 6);

  const auto gap = moving_average({kNaN, 3, kNaN, kNaN, kNaN}, 2);
  EXPECT_TRUE(std::isnan(gap[0]));
  EXPECT_EQ(gap[1], 3);
  EXPECT_EQ(gap[2], 3);
  EXPECT_TRUE(std::isnan(gap[3]));
  EXPECT_TRUE(std::isnan(gap[4]));
  EXPECT_TRUE(moving_average({}, 3).empty());
  EXPECT_TRUE(Contains(error_of([] { moving_average({1.0}, 0); }), "at least 1, not 0"));
}

TEST_F(PlotsTest, WritesAPngOfThePanelsSize) {
  Panel a{.title = "a",
          .x_label = "x",
          .y_label = "y",
          .series = {{.label = "s", .x = {0, 1, 2}, .y = {3, 1, 2}}}};
  Panel b = a;
  b.title = "b";
  const auto png = dir_ / "two.png";
  write_plot({a, b}, png, 320, 240);
  const cv::Mat image = cv::imread(png.string());
  ASSERT_FALSE(image.empty());
  EXPECT_EQ(image.cols, 640);
  EXPECT_EQ(image.rows, 240);
  EXPECT_GT(count_not_white(image), 2000);  // axes, labels and the curves
}

TEST_F(PlotsTest, SeriesIsDrawnInItsColourWhereItsDataIs) {
  // A rising diagonal without a label (so no legend): bottom-left to top-right.
  Panel p{.title = "diagonal", .series = {{.x = {0, 1}, .y = {0, 1}}}};
  const auto png = dir_ / "diagonal.png";
  write_plot({p}, png, 600, 400);
  const cv::Mat image = cv::imread(png.string());
  ASSERT_EQ(image.size(), cv::Size(600, 400));
  const auto blue = series_colour(0);
  EXPECT_GT(count_colour(image, {0, 200, 300, 200}, blue), 100);  // bottom left
  EXPECT_GT(count_colour(image, {300, 0, 300, 200}, blue), 100);  // top right
  EXPECT_EQ(count_colour(image, {0, 0, 200, 130}, blue), 0);      // well above the line
  EXPECT_EQ(count_colour(image, {400, 270, 200, 130}, blue), 0);  // well below it
  EXPECT_EQ(count_colour(image, {0, 0, 600, 400}, series_colour(1)), 0);
}

TEST_F(PlotsTest, GapsAreNotBridgedAndLonePointsAreDots) {
  // Constant y (a padded range) with a gap from x = 3 to 7 and a lone point at x = 9.
  Panel p{.series = {{.x = {0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10},
                      .y = {1, 1, 1, 1, kNaN, kNaN, kNaN, 1, kNaN, 1, kNaN}}}};
  const auto png = dir_ / "gap.png";
  write_plot({p}, png, 640, 420);
  const cv::Mat image = cv::imread(png.string());
  ASSERT_FALSE(image.empty());
  const auto blue = series_colour(0);
  EXPECT_GT(count_colour(image, {60, 0, 150, 420}, blue), 100);  // the run 0..3
  EXPECT_EQ(count_colour(image, {290, 0, 100, 420}, blue), 0);   // the gap
  // The lone points at x = 7 and x = 9 (the right end of the x axis) show as dots.
  EXPECT_GT(count_colour(image, {465, 0, 50, 420}, blue), 5);
  EXPECT_GT(count_colour(image, {580, 0, 50, 420}, blue), 5);
}

TEST_F(PlotsTest, BandsLimitsAndLegendDraw) {
  Series s{.label = "mean over seeds",
           .x = {0, 1e5, 2e5, 3e5},
           .y = {100, 300, 450, 480},
           .y_low = {50, 200, 380, 400},
           .y_high = {150, 380, 520, 560}};
  Panel p{.title = "cost",
          .x_label = "global step",
          .y_label = "cost",
          .series = {s},
          .limit = 500.0,
          .limit_label = "d = 500"};
  const auto png = dir_ / "band.png";
  write_plot({p}, png);
  const cv::Mat image = cv::imread(png.string());
  ASSERT_EQ(image.size(), cv::Size(640, 420));
  EXPECT_GT(count_colour(image, {0, 0, 640, 420}, series_colour(0), 10), 200);
  EXPECT_GT(count_colour(image, {0, 0, 640, 420}, {30, 30, 30}, 10), 100);  // the dashed limit
}

TEST_F(PlotsTest, NoDataSinglePointAndConstantSeriesDoNotCrash) {
  Panel empty{.title = "nothing", .series = {{.label = "nan", .x = {0, 1}, .y = {kNaN, kNaN}}}};
  Panel none{.title = "no series", .limit = 3.0};
  Panel single{.series = {{.label = "one", .x = {5}, .y = {7}}}};
  Panel constant{.series = {{.label = "flat", .x = {0, 1, 2}, .y = {0, 0, 0}}}};
  const auto png = dir_ / "edge.png";
  write_plot({empty, none, single, constant}, png, 320, 240);
  const cv::Mat image = cv::imread(png.string());
  ASSERT_EQ(image.size(), cv::Size(1280, 240));
  EXPECT_EQ(count_colour(image, {0, 0, 640, 240}, series_colour(0), 10), 0);
  EXPECT_GT(count_colour(image, {640, 0, 320, 240}, series_colour(0), 10), 5);
  EXPECT_GT(count_colour(image, {960, 0, 320, 240}, series_colour(0), 10), 50);
}

TEST_F(PlotsTest, BadPlotInputIsAnError) {
  Panel p{.title = "p", .series = {{.label = "s", .x = {0, 1}, .y = {1}}}};
  EXPECT_TRUE(Contains(error_of([&] { write_plot({p}, dir_ / "x.png"); }),
                       "series 's' of panel 'p': 2 x values but 1 y values"));
  p.series[0].y = {1, 2};
  p.series[0].y_low = {0, 1};
  EXPECT_TRUE(Contains(error_of([&] { write_plot({p}, dir_ / "x.png"); }),
                       "band has 2 low and 0 high values"));
  EXPECT_THROW(write_plot({}, dir_ / "x.png"), std::invalid_argument);
  EXPECT_THROW(write_plot({Panel{}}, dir_ / "x.png", 100, 100), std::invalid_argument);
  const auto nowhere = dir_ / "no_such_dir" / "x.png";
  EXPECT_TRUE(Contains(error_of([&] { write_plot({Panel{}}, nowhere); }),
                       "cannot write the plot '" + nowhere.string() + "'"));
}

TEST_F(PlotsTest, TrainingCurvesOfALog) {
  // Return logged only on updates where an episode ended; cost every update.
  std::string csv = "global_step,charts/episodic_return,charts/episodic_cost,charts/SPS\n";
  for (int i = 0; i < 200; ++i)
    csv += std::to_string(i * 512) + "," + (i % 3 == 0 ? std::to_string(i * 0.5) : "") + "," +
           std::to_string(600 - i) + ",1000\n";
  const Table log = read_csv(write_file("run.csv", csv));
  const auto both = dir_ / "both.png";
  plot_training_curves(log, both, 500.0);
  const cv::Mat image = cv::imread(both.string());
  ASSERT_EQ(image.size(), cv::Size(1280, 420));
  EXPECT_GT(count_colour(image, {0, 0, 640, 420}, series_colour(0), 10), 100);
  EXPECT_GT(count_colour(image, {640, 0, 640, 420}, series_colour(3), 10), 100);

  // Without a cost column (or with no cost logged) only the return panel.
  Table no_cost = log;
  for (auto& r : no_cost.rows) r[2] = kNaN;
  const auto one = dir_ / "one.png";
  plot_training_curves(no_cost, one, std::nullopt);
  EXPECT_EQ(cv::imread(one.string()).size(), cv::Size(640, 420));

  Table no_steps = log;
  no_steps.columns[0] = "step";
  EXPECT_TRUE(Contains(error_of([&] { plot_training_curves(no_steps, one, 500.0); }),
                       "run.csv: no column 'global_step'"));
}

}  // namespace
}  // namespace surgym::tools
