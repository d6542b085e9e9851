#include "tools/surgym/plots.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "common/csv.h"
#include "tests/error_of.h"
#include "tests/temp_dir_test.h"

namespace surgym::tools {
namespace {

using surgym::testing::error_of;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

::testing::AssertionResult Contains(const std::string& text, const std::string& part) {
  if (text.find(part) != std::string::npos) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "'" << text << "' lacks '" << part << "'";
}

class PlotsTest : public surgym::testing::TempDirTest {
 protected:
  std::string prefix() const override { return "plots_test"; }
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

TEST(BoxStats, TukeyBoxesFromLinearPercentiles) {
  // Sorted 1 1 2 3 4 5 6 9: np.percentile gives 1.75, 3.5, 5.25; the fences -3.5 and 10.5 hold
  // every value.
  const BoxStats s = box_stats({3, 1, 4, 1, 5, 9, 2, 6});
  EXPECT_EQ(s.n, 8u);
  EXPECT_DOUBLE_EQ(s.q1, 1.75);
  EXPECT_DOUBLE_EQ(s.median, 3.5);
  EXPECT_DOUBLE_EQ(s.q3, 5.25);
  EXPECT_EQ(s.whisker_low, 1);
  EXPECT_EQ(s.whisker_high, 9);
  EXPECT_TRUE(s.outliers.empty());

  // Quartiles 2 and 4, IQR 2: 100 is beyond 4 + 3 and -50 below 2 - 3.
  const BoxStats o = box_stats({100, 3, -50, 2, 4, 1, 5});
  EXPECT_DOUBLE_EQ(o.q1, 1.5);
  EXPECT_EQ(o.median, 3);
  EXPECT_DOUBLE_EQ(o.q3, 4.5);
  EXPECT_EQ(o.whisker_low, 1);
  EXPECT_EQ(o.whisker_high, 5);
  EXPECT_EQ(o.outliers, (std::vector<double>{-50, 100}));

  // Non-finite values are left out; none left: n = 0 and NaN.
  const BoxStats one = box_stats({kNaN, 2, std::numeric_limits<double>::infinity()});
  EXPECT_EQ(one.n, 1u);
  EXPECT_EQ(one.q1, 2);
  EXPECT_EQ(one.q3, 2);
  EXPECT_EQ(one.whisker_low, 2);
  EXPECT_EQ(one.whisker_high, 2);
  const BoxStats none = box_stats({kNaN});
  EXPECT_EQ(none.n, 0u);
  EXPECT_TRUE(std::isnan(none.median));
  EXPECT_TRUE(box_stats({}).outliers.empty());
}

TEST_F(PlotsTest, WritesABoxPlotOfThePanelsSize) {
  BoxPanel a{.title = "final return",
             .y_label = "return",
             .groups = {{.label = "ppo", .values = {1, 2, 3}}, {.label = "cpo", .values = {2, 4}}}};
  BoxPanel b = a;
  b.title = "final cost";
  const auto png = dir_ / "boxes.png";
  write_box_plot({a, b}, png, 320, 240);
  const cv::Mat image = cv::imread(png.string());
  ASSERT_FALSE(image.empty());
  EXPECT_EQ(image.cols, 640);
  EXPECT_EQ(image.rows, 240);
  EXPECT_GT(count_not_white(image), 2000);
  EXPECT_EQ(cv::imread((dir_ / "boxes.png").string()).size(), cv::Size(640, 240));
  write_box_plot({a}, png);  // the default size
  EXPECT_EQ(cv::imread(png.string()).size(), cv::Size(480, 420));
}

TEST_F(PlotsTest, BoxQuartilesMedianAndWhiskersLandOnTheirGridLines) {
  // Values 0..4: quartiles 1 and 3, median 2, whiskers at 0 and 4, each a y tick (step 1).
  BoxPanel p{.title = "one box", .groups = {{.label = "x", .values = {0, 1, 2, 3, 4}}}};
  const auto png = dir_ / "box.png";
  write_box_plot({p}, png, 480, 420);
  const cv::Mat image = cv::imread(png.string());
  ASSERT_EQ(image.size(), cv::Size(480, 420));
  const auto rgb = series_colour(0);
  const cv::Vec3b blue(rgb[2], rgb[1], rgb[0]), ink(30, 30, 30), grid(232, 232, 232);

  // The grid lines, top to bottom 4, 3, 2, 1, 0: at the right end of the plot, clear of the box.
  std::vector<int> grid_rows;
  for (int y = 0; y < image.rows; ++y)
    if (image.at<cv::Vec3b>(y, 455) == grid) grid_rows.push_back(y);
  ASSERT_EQ(grid_rows.size(), 5u);

  // The box's columns: wherever its exact colour is (its edges are whole pixels, not smoothed).
  int left = image.cols, right = -1;
  for (int y = 0; y < image.rows; ++y)
    for (int x = 0; x < image.cols; ++x)
      if (image.at<cv::Vec3b>(y, x) == blue) {
        left = std::min(left, x);
        right = std::max(right, x);
      }
  ASSERT_GT(right - left, 20);
  EXPECT_NEAR((left + right) / 2.0, 480 / 2.0, 40);  // one group: mid-plot

  // A column inside the box, left of the whiskers' caps: the box's 2-pixel top and bottom edges
  // and the median's 3-pixel line.
  std::vector<int> edge_rows, median_rows;
  for (int y = 0; y < image.rows; ++y) {
    const cv::Vec3b pixel = image.at<cv::Vec3b>(y, left + 3);
    if (pixel == blue) edge_rows.push_back(y);
    if (pixel == ink) median_rows.push_back(y);
  }
  ASSERT_EQ(edge_rows.size(), 4u);
  EXPECT_EQ(edge_rows[1], grid_rows[1]);  // the third quartile's edge, lower of its 2 rows
  EXPECT_EQ(edge_rows[2], grid_rows[3]);  // the first quartile's, upper of its 2 rows
  ASSERT_EQ(median_rows.size(), 3u);
  EXPECT_EQ(median_rows[1], grid_rows[2]);  // centred on the median's row

  // The box's axis: the whiskers run from the top cap at 4 to the bottom one at 0.
  int top = -1, bottom = -1;
  for (int y = 0; y < image.rows; ++y)
    if (image.at<cv::Vec3b>(y, (left + right) / 2) == blue) {
      if (top < 0) top = y;
      bottom = y;
    }
  EXPECT_EQ(top, grid_rows[0]);
  EXPECT_EQ(bottom, grid_rows[4]);
}

TEST_F(PlotsTest, BoxGroupsOutliersLimitAndNoData) {
  // Three slots of about 130 pixels from x = 70: an outlier at 100 far above its whisker (at 4),
  // an orange box, a group without data.
  BoxPanel p{.title = "final cost",
             .y_label = "cost",
             .groups = {{.label = "ppo", .values = {1, 2, 3, 4, 100}},
                        {.label = "ppo-lag", .values = {2, 3, 4}},
                        {.label = "cpo", .values = {kNaN}}},
             .limit = 50.0};
  const auto png = dir_ / "groups.png";
  write_box_plot({p}, png, 480, 420);
  const cv::Mat image = cv::imread(png.string());
  ASSERT_EQ(image.size(), cv::Size(480, 420));
  const auto blue = series_colour(0), orange = series_colour(1), green = series_colour(2);
  EXPECT_GT(count_colour(image, {60, 34, 135, 40}, blue), 5);    // the outlier's dot near the top
  EXPECT_EQ(count_colour(image, {60, 80, 135, 220}, blue), 0);   // nothing between it and the box
  EXPECT_GT(count_colour(image, {60, 300, 135, 70}, blue), 50);  // the box near the bottom
  EXPECT_EQ(count_colour(image, {60, 0, 135, 420}, orange), 0);
  EXPECT_GT(count_colour(image, {215, 300, 105, 70}, orange, 0), 50);
  EXPECT_EQ(count_colour(image, {0, 0, 480, 420}, green), 0);
  EXPECT_GT(count_colour(image, {345, 150, 115, 80}, {150, 150, 150}, 20), 10);  // "no data"
  EXPECT_GT(count_colour(image, {0, 0, 480, 420}, {30, 30, 30}, 10), 150);  // medians, the limit
}

TEST_F(PlotsTest, EmptyBoxPanelsDoNotCrash) {
  BoxPanel none{.title = "no groups", .limit = 3.0};
  BoxPanel empty{.groups = {{.label = "a"}, {.label = "b", .values = {kNaN, kNaN}}}};
  BoxPanel single{.groups = {{.label = "one", .values = {7}}, {.label = "flat", .values = {0, 0}}}};
  const auto png = dir_ / "edge.png";
  write_box_plot({none, empty, single}, png, 320, 240);
  const cv::Mat image = cv::imread(png.string());
  ASSERT_EQ(image.size(), cv::Size(960, 240));
  EXPECT_EQ(count_colour(image, {0, 0, 640, 240}, series_colour(0), 10), 0);
  EXPECT_GT(count_colour(image, {640, 0, 320, 240}, series_colour(0), 10), 10);
  EXPECT_GT(count_colour(image, {640, 0, 320, 240}, series_colour(1), 10), 10);
}

TEST_F(PlotsTest, BadBoxPlotInputIsAnError) {
  EXPECT_TRUE(Contains(error_of([&] { write_box_plot({}, dir_ / "x.png"); }),
                       "a box plot needs at least one panel"));
  EXPECT_TRUE(Contains(error_of([&] { write_box_plot({BoxPanel{}}, dir_ / "x.png", 159, 420); }),
                       "at least 160 x 120 pixels, not 159 x 420"));
  EXPECT_THROW(write_box_plot({BoxPanel{}}, dir_ / "x.png", 480, 100), std::invalid_argument);
  const auto nowhere = dir_ / "no_such_dir" / "x.png";
  const std::string e = error_of([&] { write_box_plot({BoxPanel{}}, nowhere); });
  EXPECT_TRUE(Contains(e, "cannot write the plot '" + nowhere.string() + "'"));
  EXPECT_TRUE(Contains(e, "no directory"));
  EXPECT_THROW(write_box_plot({BoxPanel{}}, nowhere), std::runtime_error);
}

TEST_F(PlotsTest, TrainingCurvesOfALog) {
  // Return logged only on updates where an episode ended; cost every update.
  std::string csv = "global_step,charts/episodic_return,charts/episodic_cost,charts/SPS\n";
  for (int i = 0; i < 200; ++i)
    csv += std::to_string(i * 512) + "," + (i % 3 == 0 ? std::to_string(i * 0.5) : "") + "," +
           std::to_string(600 - i) + ",1000\n";
  const common::Table log = common::read_csv(write_file("run.csv", csv));
  const auto both = dir_ / "both.png";
  plot_training_curves(log, both, 500.0);
  const cv::Mat image = cv::imread(both.string());
  ASSERT_EQ(image.size(), cv::Size(1280, 420));
  EXPECT_GT(count_colour(image, {0, 0, 640, 420}, series_colour(0), 10), 100);
  EXPECT_GT(count_colour(image, {640, 0, 640, 420}, series_colour(3), 10), 100);

  // Without a cost column (or with no cost logged) only the return panel.
  common::Table no_cost = log;
  for (auto& r : no_cost.rows) r[2] = kNaN;
  const auto one = dir_ / "one.png";
  plot_training_curves(no_cost, one, std::nullopt);
  EXPECT_EQ(cv::imread(one.string()).size(), cv::Size(640, 420));

  // Costs that are all 0 without a limit (an env that charges none): no cost panel either; with
  // a limit the panel stays (the limit is worth seeing).
  common::Table zero_cost = log;
  for (auto& r : zero_cost.rows) r[2] = 0;
  plot_training_curves(zero_cost, one, std::nullopt);
  EXPECT_EQ(cv::imread(one.string()).size(), cv::Size(640, 420));
  plot_training_curves(zero_cost, both, 500.0);
  EXPECT_EQ(cv::imread(both.string()).size(), cv::Size(1280, 420));

  // An evaluation's success rate, logged now and then: a panel of its own.
  std::string evals = "global_step,charts/episodic_return,charts/success_rate\n";
  for (int i = 0; i < 50; ++i)
    evals +=
        std::to_string(i * 100) + ",-1," + (i % 10 == 9 ? std::to_string(i / 50.0) : "") + "\n";
  const auto success = dir_ / "success.png";
  plot_training_curves(common::read_csv(write_file("evals.csv", evals)), success, std::nullopt);
  const cv::Mat with_success = cv::imread(success.string());
  ASSERT_EQ(with_success.size(), cv::Size(1280, 420));
  EXPECT_GT(count_colour(with_success, {640, 0, 640, 420}, series_colour(2), 10), 100);

  common::Table no_steps = log;
  no_steps.columns[0] = "step";
  EXPECT_TRUE(Contains(error_of([&] { plot_training_curves(no_steps, one, 500.0); }),
                       "run.csv: no column 'global_step'"));
}

}  // namespace
}  // namespace surgym::tools
