// Line plots of training logs, drawn with OpenCV into PNG files: panels of curves side by side, a
// one-call plot of a run's return and cost (of a log common::read_csv read), and box plots of
// final metrics (one box per algorithm or setting, over seeds).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "common/csv.h"

namespace surgym::tools {

// One curve. Non-finite (NaN, infinite) x or y values are gaps: the line is not drawn across them,
// and a finite point with gaps on both sides is drawn as a dot, so sparse curves still show.
struct Series {
  std::string label{};  // legend entry; empty: not in the legend
  std::vector<double> x{}, y{};
  // An optional shaded band from y_low to y_high (e.g. min..max or a confidence interval over
  // seeds): both empty, or both as long as x.
  std::vector<double> y_low{}, y_high{};
  int colour = -1;     // palette index (see series_colour); -1: the series' index in its panel
  bool faded = false;  // lighter and thinner: raw data under a smoothed curve
};

struct Panel {
  std::string title{}, x_label{}, y_label{};
  std::vector<Series> series{};
  std::optional<double> limit{};  // a dashed horizontal line at this y, e.g. a cost limit
  std::string limit_label{};      // its legend entry; empty: "limit = <value>"
};

// Writes the panels side by side in one row into a PNG of (panels.size() * panel_width) x
// panel_height pixels: white background, light grid, ticks at round numbers, axis titles, a
// legend in the corner that hides the least data. A panel without a finite point says "no data";
// a constant series gets a padded y range. Throws std::invalid_argument on bad input (no panels,
// panels smaller than 160 x 120, a series whose vectors differ in length) and std::runtime_error
// if the file cannot be written.
void write_plot(const std::vector<Panel>& panels, const std::filesystem::path& png,
                int panel_width = 640, int panel_height = 420);

// One box of a box plot: e.g. one algorithm's final returns over seeds. Non-finite values are
// left out.
struct BoxGroup {
  std::string label{};  // under the x axis, scaled down to fit the group's slot
  std::vector<double> values{};
  int colour = -1;  // palette index (see series_colour); -1: the group's index in its panel
};

struct BoxPanel {
  std::string title{}, y_label{};
  std::vector<BoxGroup> groups{};  // side by side, left to right
  std::optional<double> limit{};   // a dashed horizontal line at this y, e.g. a cost limit
  std::string limit_label{};       // its legend entry; empty: "limit = <value>"
};

// Writes the panels side by side in one row into a PNG of (panels.size() * panel_width) x
// panel_height pixels, with the axes, grid, ticks and titles of write_plot. Each group gets a
// Tukey box (see box_stats) in an equal slot of the x axis, its label below: the box spans the
// quartiles, a dark line marks the median, whiskers reach the furthest values within 1.5 IQR of
// the box, outliers are dots on the box's axis, and every value is a small faded dot beside the
// box. A group without a finite value says "no data" in its slot. Throws std::invalid_argument on
// no panels or panels smaller than 160 x 120, and std::runtime_error if the file cannot be written.
void write_box_plot(const std::vector<BoxPanel>& panels, const std::filesystem::path& png,
                    int panel_width = 480, int panel_height = 420);

// What a box plot draws for `values`, from their finite ones: the quartiles and median as
// linear-interpolation percentiles (numpy's default), the whiskers at the lowest and highest
// values within 1.5 IQR below the first and above the third quartile, and the values beyond,
// ascending. Without a finite value n is 0 and the rest NaN.
struct BoxStats {
  std::size_t n = 0;  // finite values
  double q1 = std::numeric_limits<double>::quiet_NaN();
  double median = std::numeric_limits<double>::quiet_NaN();
  double q3 = std::numeric_limits<double>::quiet_NaN();
  double whisker_low = std::numeric_limits<double>::quiet_NaN();
  double whisker_high = std::numeric_limits<double>::quiet_NaN();
  std::vector<double> outliers{};
};
BoxStats box_stats(const std::vector<double>& values);

// RGB of palette entry i (cycled through ten distinct colours): series i's colour by default.
std::array<std::uint8_t, 3> series_colour(int i);

// Trailing moving average: out[i] is the mean of the finite values among y[i-window+1 .. i]
// (fewer at the start), NaN where there are none. Throws std::invalid_argument if window < 1.
std::vector<double> moving_average(const std::vector<double>& y, int window);

// The learning curves of one training run's log against global_step: charts/episodic_return,
// and, if the log has a charts/episodic_cost column with data, the episodic cost with
// `cost_limit` as a dashed line (if given). Each panel shows the raw values faded, with a moving
// average over them. A log whose global_step is 0 throughout (a learner that takes no env
// steps, bc) gets its losses/train_loss and losses/validation_loss against update instead.
// Throws std::runtime_error naming the column and the file if the log lacks global_step or
// charts/episodic_return.
void plot_training_curves(const common::Table& log, const std::filesystem::path& png,
                          std::optional<double> cost_limit);

}  // namespace surgym::tools
