#include "tools/surgym/plots.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <initializer_list>
#include <limits>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <utility>

namespace surgym::tools {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// ---------------------------------------------------------------------------------------------
// Drawing. Colours are BGR, as cv::imwrite wants them.

// Matplotlib's "tab10" palette, RGB.
constexpr std::array<std::array<std::uint8_t, 3>, 10> kPalette = {{{31, 119, 180},
                                                                   {255, 127, 14},
                                                                   {44, 160, 44},
                                                                   {214, 39, 40},
                                                                   {148, 103, 189},
                                                                   {140, 86, 75},
                                                                   {227, 119, 194},
                                                                   {127, 127, 127},
                                                                   {188, 189, 34},
                                                                   {23, 190, 207}}};

const cv::Scalar kWhite(255, 255, 255);
const cv::Scalar kInk(30, 30, 30);        // titles, the limit line
const cv::Scalar kText(70, 70, 70);       // tick labels, axis titles
const cv::Scalar kFrame(140, 140, 140);   // the axes' box and tick marks
const cv::Scalar kGrid(232, 232, 232);    // grid lines
const cv::Scalar kNoData(150, 150, 150);  // "no data"
constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;
constexpr int kShift = 4;  // sub-pixel bits of the drawn coordinates
constexpr double kSub = 1 << kShift;

cv::Scalar bgr(int i) {
  const auto& c = kPalette[static_cast<std::size_t>(((i % 10) + 10) % 10)];
  return cv::Scalar(c[2], c[1], c[0]);
}

cv::Scalar fade(const cv::Scalar& c) { return c * 0.45 + kWhite * 0.55; }

cv::Size text_size(const std::string& s, double scale) {
  int baseline = 0;
  return cv::getTextSize(s, kFont, scale, 1, &baseline);
}

// The largest scale up to `scale` at which `s` is at most `width` pixels wide (within reason).
double fit_scale(const std::string& s, double scale, int width) {
  while (scale > 0.3 && text_size(s, scale).width > width) scale *= 0.9;
  return scale;
}

// Draws `s` with its anchor point `at`: ax 0/0.5/1 = left/centre/right, ay 0/0.5/1 =
// top/middle/baseline of the capitals.
void put_text(cv::Mat& image, const std::string& s, cv::Point2d at, double scale,
              const cv::Scalar& colour, double ax, double ay) {
  const cv::Size size = text_size(s, scale);
  const cv::Point origin(static_cast<int>(std::lround(at.x - ax * size.width)),
                         static_cast<int>(std::lround(at.y + (1 - ay) * size.height)));
  cv::putText(image, s, origin, kFont, scale, colour, 1, cv::LINE_AA);
}

// Draws `s` turned a quarter anticlockwise (reading upwards), centred on `centre`.
void put_vertical_text(cv::Mat& image, const std::string& s, cv::Point centre, double scale,
                       const cv::Scalar& colour) {
  int baseline = 0;
  const cv::Size size = cv::getTextSize(s, kFont, scale, 1, &baseline);
  cv::Mat flat(size.height + baseline + 4, size.width + 4, CV_8UC3, kWhite);
  cv::putText(flat, s, cv::Point(2, size.height + 2), kFont, scale, colour, 1, cv::LINE_AA);
  cv::Mat turned;
  cv::rotate(flat, turned, cv::ROTATE_90_COUNTERCLOCKWISE);
  const cv::Rect to(centre.x - turned.cols / 2, centre.y - turned.rows / 2, turned.cols,
                    turned.rows);
  const cv::Rect clipped = to & cv::Rect(0, 0, image.cols, image.rows);
  if (clipped.empty()) return;
  cv::Mat target = image(clipped);
  cv::min(target, turned(clipped - to.tl()), target);  // dark text over what is there
}

// Fills `area`'s pixels inside `polygons` with `colour` at opacity `alpha`.
void fill_translucent(cv::Mat& area, const std::vector<std::vector<cv::Point>>& polygons,
                      const cv::Scalar& colour, double alpha) {
  cv::Mat mask(area.size(), CV_8U, cv::Scalar(0));
  cv::fillPoly(mask, polygons, cv::Scalar(255), cv::LINE_AA, kShift);
  cv::Mat paint(area.size(), CV_8UC3, colour);
  cv::Mat blended;
  cv::addWeighted(paint, alpha, area, 1 - alpha, 0, blended);
  blended.copyTo(area, mask);
}

struct Range {
  double lo = std::numeric_limits<double>::infinity();
  double hi = -std::numeric_limits<double>::infinity();
  void add(double v) {
    if (!std::isfinite(v)) return;
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  bool empty() const { return !(lo <= hi); }
  // Widens a single value to a visible range, else adds `margin` of the span on both sides.
  void pad(double margin) {
    const double d = hi > lo ? margin * (hi - lo) : (lo == 0 ? 1 : 0.1 * std::abs(lo));
    lo -= d;
    hi += d;
  }
};

// The smallest of 1, 2, 5 times a power of ten that is at least `raw`.
double nice_step(double raw) {
  const double magnitude = std::pow(10, std::floor(std::log10(raw)));
  for (const double m : {1.0, 2.0, 5.0})
    if (m * magnitude >= raw * (1 - 1e-9)) return m * magnitude;
  return 10 * magnitude;
}

struct Ticks {
  std::vector<double> values;
  std::vector<std::string> labels;
  int widest = 0;  // pixels of the widest label
};

constexpr double kTickScale = 0.42;

// Ticks at the multiples of `step` in [lo, hi], labelled with the decimals the step needs and
// k/M/G for large numbers.
Ticks make_ticks(double lo, double hi, double step) {
  Ticks t;
  const auto first = static_cast<long long>(std::ceil(lo / step - 1e-9));
  const auto last = static_cast<long long>(std::floor(hi / step + 1e-9));
  double largest = 0;
  for (long long k = first; k <= last && k - first < 200; ++k) {
    const double v = std::abs(static_cast<double>(k)) < 0.5 ? 0.0 : static_cast<double>(k) * step;
    t.values.push_back(v);
    largest = std::max(largest, std::abs(v));
  }
  double unit = 1;
  const char* suffix = "";
  if (largest >= 1e9) {
    unit = 1e9;
    suffix = "G";
  } else if (largest >= 1e6) {
    unit = 1e6;
    suffix = "M";
  } else if (largest >= 1e4) {
    unit = 1e3;
    suffix = "k";
  }
  const int decimals =
      std::clamp(static_cast<int>(-std::floor(std::log10(step / unit) + 1e-9)), 0, 9);
  for (const double v : t.values) {
    char text[64];
    if (v == 0)
      std::snprintf(text, sizeof text, "0");
    else
      std::snprintf(text, sizeof text, "%.*f%s", decimals, v / unit, suffix);
    t.labels.emplace_back(text);
    t.widest = std::max(t.widest, text_size(text, kTickScale).width);
  }
  return t;
}

// The runs of consecutive indices where every one of `columns` is finite.
std::vector<std::pair<std::size_t, std::size_t>> finite_runs(
    std::size_t n, std::initializer_list<const std::vector<double>*> columns) {
  std::vector<std::pair<std::size_t, std::size_t>> runs;  // [begin, end)
  std::size_t begin = 0;
  bool in_run = false;
  for (std::size_t i = 0; i <= n; ++i) {
    bool ok = i < n;
    for (const auto* c : columns) ok = ok && std::isfinite((*c)[i]);
    if (ok && !in_run) begin = i;
    if (!ok && in_run) runs.emplace_back(begin, i);
    in_run = ok;
  }
  return runs;
}

struct LegendEntry {
  std::string label;
  cv::Scalar colour;
  int thickness;
  enum { kLine, kDot, kDashed } sample;
};

void draw_dashed(cv::Mat& image, cv::Point2d from, cv::Point2d to, const cv::Scalar& colour,
                 int thickness) {
  const double length = cv::norm(to - from);
  if (length <= 0) return;
  const cv::Point2d unit = (to - from) / length;
  for (double s = 0; s < length; s += 12) {
    const cv::Point2d a = from + unit * s, b = from + unit * std::min(s + 7, length);
    cv::line(image, cv::Point(cvRound(a.x * kSub), cvRound(a.y * kSub)),
             cv::Point(cvRound(b.x * kSub), cvRound(b.y * kSub)), colour, thickness, cv::LINE_AA,
             kShift);
  }
}

// Draws the legend in whichever corner of `plot` (a rectangle of `image`) covers the fewest
// data in `occupied` (plot-sized: 255 where a line or dot is, less under a band).
void draw_legend(cv::Mat& image, const cv::Rect& plot, const cv::Mat& occupied,
                 const std::vector<LegendEntry>& entries) {
  if (entries.empty()) return;
  constexpr double scale = 0.42;
  constexpr int pad = 7, row = 18, sample = 24;
  int widest = 0;
  for (const auto& e : entries) widest = std::max(widest, text_size(e.label, scale).width);
  const int w = std::min(plot.width - 12, pad + sample + 6 + widest + pad);
  const int h = std::min(plot.height - 12, pad + row * static_cast<int>(entries.size()) + 1);
  if (w <= 0 || h <= 0) return;
  const int left = 6, right = plot.width - 6 - w, top = 6, bottom = plot.height - 6 - h;
  const cv::Rect corners[] = {
      {right, top, w, h}, {left, top, w, h}, {right, bottom, w, h}, {left, bottom, w, h}};
  cv::Rect best = corners[0];
  double least = std::numeric_limits<double>::infinity();
  for (const auto& c : corners) {
    const double covered = cv::sum(occupied(c))[0];
    if (covered < least) {
      least = covered;
      best = c;
    }
  }
  const cv::Rect box = best + plot.tl();
  cv::Mat under = image(box);
  cv::Mat white(under.size(), under.type(), kWhite);
  cv::addWeighted(white, 0.85, under, 0.15, 0, under);
  cv::rectangle(image, box, cv::Scalar(200, 200, 200), 1);
  for (std::size_t i = 0; i < entries.size(); ++i) {
    const auto& e = entries[i];
    const double y = box.y + pad + row * (static_cast<double>(i) + 0.5);
    const cv::Point2d a(box.x + pad, y), b(box.x + pad + sample, y);
    if (e.sample == LegendEntry::kDashed)
      draw_dashed(image, a, b, e.colour, e.thickness);
    else if (e.sample == LegendEntry::kDot)
      cv::circle(image, cv::Point(cvRound((a.x + b.x) / 2 * kSub), cvRound(y * kSub)),
                 static_cast<int>(3 * kSub), e.colour, cv::FILLED, cv::LINE_AA, kShift);
    else
      cv::line(image, cv::Point(cvRound(a.x * kSub), cvRound(y * kSub)),
               cv::Point(cvRound(b.x * kSub), cvRound(y * kSub)), e.colour, e.thickness,
               cv::LINE_AA, kShift);
    const double text_scale = fit_scale(e.label, scale, box.width - 2 * pad - sample - 6);
    put_text(image, e.label, {b.x + 6, y}, text_scale, kText, 0, 0.5);
  }
}

std::string format_number(double v) {
  char text[64];
  std::snprintf(text, sizeof text, "%g", v);
  return text;
}

// The y axis of a panel: where its plot area lies in the panel and how values map to its rows.
// Line plots and box plots share it, so their axes, ticks and titles look the same.
struct Frame {
  cv::Rect plot;  // the plot area, in panel pixels
  Range y;        // the values at its bottom and top row
  Ticks y_ticks;  // none for a panel without data
  // The row of value v in the plot area (0 at the top), sub-pixel.
  double row(double v) const { return (y.hi - v) / (y.hi - y.lo) * (plot.height - 1); }
};

constexpr int kTop = 34, kBottom = 50, kRight = 16;  // margins around the plot area

// Lays out an image-sized panel for the (padded) value range `y`: the y ticks' labels decide the
// left margin. Without data there are no ticks.
Frame layout_frame(const cv::Mat& image, const Range& y, bool has_data) {
  Frame f;
  f.y = y;
  const int plot_h = image.rows - kTop - kBottom;
  if (has_data)
    f.y_ticks = make_ticks(y.lo, y.hi, nice_step((y.hi - y.lo) / std::max(2, plot_h / 50)));
  const int left = 10 + 14 + 8 + f.y_ticks.widest + 8;
  f.plot = cv::Rect(left, kTop, image.cols - left - kRight, plot_h);
  return f;
}

// The horizontal grid lines at the y ticks, on the plot area.
void draw_y_grid(cv::Mat& area, const Frame& f) {
  for (const double v : f.y_ticks.values) {
    const int y = cvRound(f.row(v));
    cv::line(area, {0, y}, {f.plot.width - 1, y}, kGrid, 1);
  }
}

// The limit's dashed line across the plot area, marked in `occupied`; returns its legend entry.
LegendEntry draw_limit(cv::Mat& area, cv::Mat& occupied, const Frame& f, double limit,
                       const std::string& label) {
  const double y = f.row(limit);
  const int plot_w = f.plot.width;
  draw_dashed(area, {0, y}, {plot_w - 1.0, y}, kInk, 2);
  cv::line(occupied, {0, cvRound(y)}, {plot_w - 1, cvRound(y)}, cv::Scalar(255), 4);
  return {label.empty() ? "limit = " + format_number(limit) : label, kInk, 2, LegendEntry::kDashed};
}

// The plot area's box, and the y axis's tick marks and labels.
void draw_y_axis(cv::Mat& image, const Frame& f) {
  cv::rectangle(image, f.plot, kFrame, 1);
  const int left = f.plot.x;
  for (std::size_t i = 0; i < f.y_ticks.values.size(); ++i) {
    const double y = f.plot.y + f.row(f.y_ticks.values[i]);
    cv::line(image, {left - 4, cvRound(y)}, {left, cvRound(y)}, kFrame, 1);
    put_text(image, f.y_ticks.labels[i], {left - 7.0, y}, kTickScale, kText, 1, 0.5);
  }
}

// A tick mark under the plot area at panel column x, labelled `label` (scaled down to fit
// `width` pixels if given).
void draw_x_tick(cv::Mat& image, const Frame& f, double x, const std::string& label,
                 int width = 0) {
  const int bottom = f.plot.y + f.plot.height - 1;
  cv::line(image, {cvRound(x), bottom}, {cvRound(x), bottom + 4}, kFrame, 1);
  const double scale = width > 0 ? fit_scale(label, kTickScale, width) : kTickScale;
  put_text(image, label, {x, bottom + 10.0}, scale, kText, 0.5, 0);
}

// The panel's title above the plot area, its x axis title below and its y axis title on the
// left.
void draw_titles(cv::Mat& image, const Frame& f, const std::string& title,
                 const std::string& x_label, const std::string& y_label) {
  const int plot_w = f.plot.width, plot_h = f.plot.height;
  const double centre_x = f.plot.x + plot_w / 2.0;
  put_text(image, title, {centre_x, 12}, fit_scale(title, 0.55, plot_w), kInk, 0.5, 0);
  put_text(image, x_label, {centre_x, image.rows - 10.0}, fit_scale(x_label, 0.48, plot_w), kText,
           0.5, 1);
  put_vertical_text(image, y_label, {18, f.plot.y + plot_h / 2}, fit_scale(y_label, 0.48, plot_h),
                    kText);
}

// "no data" centred on `at`, at most `width` pixels wide.
void draw_no_data(cv::Mat& area, cv::Point2d at, int width, double scale = 0.7) {
  put_text(area, "no data", at, fit_scale("no data", scale, width), kNoData, 0.5, 0.5);
}

void check_panel_size(int panel_width, int panel_height) {
  if (panel_width < 160 || panel_height < 120)
    throw std::invalid_argument("plot panels must be at least 160 x 120 pixels, not " +
                                std::to_string(panel_width) + " x " + std::to_string(panel_height));
}

// Draws each panel on its own part of one row of panels and writes the figure to `png`.
template <typename P, typename Draw>
void write_panels(const std::vector<P>& panels, const std::filesystem::path& png, int panel_width,
                  int panel_height, Draw draw) {
  cv::Mat image(panel_height, panel_width * static_cast<int>(panels.size()), CV_8UC3, kWhite);
  for (std::size_t i = 0; i < panels.size(); ++i) {
    cv::Mat part = image(cv::Rect(panel_width * static_cast<int>(i), 0, panel_width, panel_height));
    draw(part, panels[i]);
  }
  const std::string file = png.string();
  bool written = false;
  try {
    written = cv::imwrite(file, image);
  } catch (const cv::Exception& e) {
    throw std::runtime_error("cannot write the plot '" + file + "': " + e.err);
  }
  if (!written) {
    const auto dir = png.parent_path();
    std::error_code ec;
    throw std::runtime_error("cannot write the plot '" + file + "'" +
                             (!dir.empty() && !std::filesystem::is_directory(dir, ec)
                                  ? ": no directory '" + dir.string() + "'"
                                  : ""));
  }
}

// Draws `p` on `image`, the panel's own part of the figure.
void draw_panel(cv::Mat& image, const Panel& p) {
  Range xr, yr;
  for (const auto& s : p.series) {
    for (std::size_t i = 0; i < s.x.size(); ++i) {
      if (!std::isfinite(s.x[i])) continue;
      if (std::isfinite(s.y[i])) {
        xr.add(s.x[i]);
        yr.add(s.y[i]);
      }
      if (!s.y_low.empty() && std::isfinite(s.y_low[i]) && std::isfinite(s.y_high[i])) {
        xr.add(s.x[i]);
        yr.add(s.y_low[i]);
        yr.add(s.y_high[i]);
      }
    }
  }
  const bool has_data = !xr.empty();
  if (has_data && p.limit) yr.add(*p.limit);
  if (has_data) {
    xr.pad(0.03);
    yr.pad(0.05);
  } else {
    xr = {0, 1};
    yr = {0, 1};
  }

  // Layout: the y ticks' labels decide the left margin, which decides the x axis's length.
  const Frame frame = layout_frame(image, yr, has_data);
  const int plot_w = frame.plot.width, plot_h = frame.plot.height;
  Ticks x_ticks;
  if (has_data) {
    const double span = xr.hi - xr.lo;
    double step = nice_step(span / std::max(2, plot_w / 60));
    for (int tries = 0; tries < 20; ++tries) {
      x_ticks = make_ticks(xr.lo, xr.hi, step);
      if (x_ticks.widest + 16 <= step / span * plot_w) break;
      step = nice_step(step * 1.01);
    }
  }
  cv::Mat area = image(frame.plot);
  const auto to_px = [&](double x, double y) {
    return cv::Point2d((x - xr.lo) / (xr.hi - xr.lo) * (plot_w - 1), frame.row(y));
  };
  const auto fixed = [](cv::Point2d q) {
    return cv::Point(cvRound(q.x * kSub), cvRound(q.y * kSub));
  };

  draw_y_grid(area, frame);
  for (const double v : x_ticks.values) {
    const int x = cvRound(to_px(v, 0).x);
    cv::line(area, {x, 0}, {x, plot_h - 1}, kGrid, 1);
  }

  // Bands under every line, then the lines; `occupied` records where data went, for the legend.
  cv::Mat occupied(area.size(), CV_8U, cv::Scalar(0));
  std::vector<LegendEntry> legend;
  for (std::size_t k = 0; k < p.series.size(); ++k) {
    const Series& s = p.series[k];
    if (s.y_low.empty()) continue;
    std::vector<std::vector<cv::Point>> polygons;
    for (const auto& [begin, end] : finite_runs(s.x.size(), {&s.x, &s.y_low, &s.y_high})) {
      if (end - begin < 2) continue;
      auto& polygon = polygons.emplace_back();
      for (std::size_t i = begin; i < end; ++i) polygon.push_back(fixed(to_px(s.x[i], s.y_low[i])));
      for (std::size_t i = end; i-- > begin;) polygon.push_back(fixed(to_px(s.x[i], s.y_high[i])));
    }
    const cv::Scalar colour = bgr(s.colour >= 0 ? s.colour : static_cast<int>(k));
    if (polygons.empty()) continue;
    fill_translucent(area, polygons, colour, s.faded ? 0.12 : 0.22);
    cv::fillPoly(occupied, polygons, cv::Scalar(40), cv::LINE_8, kShift);
  }
  for (std::size_t k = 0; k < p.series.size(); ++k) {
    const Series& s = p.series[k];
    const cv::Scalar base = bgr(s.colour >= 0 ? s.colour : static_cast<int>(k));
    const cv::Scalar colour = s.faded ? fade(base) : base;
    const int thickness = s.faded ? 1 : 2;
    const int radius = static_cast<int>((s.faded ? 2 : 3) * kSub);
    bool any_line = false, any_point = false;
    for (const auto& [begin, end] : finite_runs(s.x.size(), {&s.x, &s.y})) {
      any_point = true;
      if (end - begin == 1) {
        const cv::Point q = fixed(to_px(s.x[begin], s.y[begin]));
        cv::circle(area, q, radius, colour, cv::FILLED, cv::LINE_AA, kShift);
        cv::circle(occupied, q, radius, cv::Scalar(255), cv::FILLED, cv::LINE_8, kShift);
        continue;
      }
      any_line = true;
      std::vector<cv::Point> line;
      line.reserve(end - begin);
      for (std::size_t i = begin; i < end; ++i) line.push_back(fixed(to_px(s.x[i], s.y[i])));
      cv::polylines(area, line, false, colour, thickness, cv::LINE_AA, kShift);
      cv::polylines(occupied, line, false, cv::Scalar(255), thickness + 2, cv::LINE_8, kShift);
    }
    if (!s.label.empty())
      legend.push_back({s.label + (any_point ? "" : " (no data)"), colour, thickness,
                        any_line || !any_point ? LegendEntry::kLine : LegendEntry::kDot});
  }
  if (has_data && p.limit)
    legend.push_back(draw_limit(area, occupied, frame, *p.limit, p.limit_label));

  // The box, ticks and titles.
  draw_y_axis(image, frame);
  for (std::size_t i = 0; i < x_ticks.values.size(); ++i)
    draw_x_tick(image, frame, frame.plot.x + to_px(x_ticks.values[i], 0).x, x_ticks.labels[i]);
  draw_titles(image, frame, p.title, p.x_label, p.y_label);
  if (!has_data) {
    draw_no_data(area, {plot_w / 2.0, plot_h / 2.0}, plot_w);
    return;
  }
  draw_legend(image, frame.plot, occupied, legend);
}

// The q-quantile, q in [0, 1], of ascending `x` with linear interpolation (numpy's default).
double quantile_sorted(const std::vector<double>& x, double q) {
  const double h = static_cast<double>(x.size() - 1) * q;
  const double below = std::floor(h);
  const auto lo = static_cast<std::size_t>(below);
  if (lo + 1 >= x.size()) return x.back();
  return x[lo] + (x[lo + 1] - x[lo]) * (h - below);
}

// Draws the box plot `p` on `image`, the panel's own part of the figure.
void draw_box_panel(cv::Mat& image, const BoxPanel& p) {
  std::vector<BoxStats> stats;
  Range yr;
  for (const auto& g : p.groups) {
    stats.push_back(box_stats(g.values));
    for (const double v : g.values) yr.add(v);
  }
  const bool has_data = !yr.empty();
  if (has_data && p.limit) yr.add(*p.limit);
  if (has_data)
    yr.pad(0.05);
  else
    yr = {0, 1};
  const Frame frame = layout_frame(image, yr, has_data);
  const int plot_w = frame.plot.width, plot_h = frame.plot.height;
  cv::Mat area = image(frame.plot);
  draw_y_grid(area, frame);

  cv::Mat occupied(area.size(), CV_8U, cv::Scalar(0));
  std::vector<LegendEntry> legend;
  if (has_data && p.limit)
    legend.push_back(draw_limit(area, occupied, frame, *p.limit, p.limit_label));

  // One slot of the x axis per group, its box in the middle: whole pixels, so edges are crisp.
  const double slot = plot_w / static_cast<double>(std::max<std::size_t>(1, p.groups.size()));
  const int slot_w = std::max(1, static_cast<int>(slot) - 6);      // for labels
  const int half = std::clamp(static_cast<int>(slot / 4), 2, 30);  // the box's half width
  const auto row = [&](double v) { return cvRound(frame.row(v)); };
  const auto fill = [&](int x0, int y0, int x1, int y1, const cv::Scalar& colour) {
    cv::rectangle(area, cv::Point(x0, y0), cv::Point(x1, y1), colour, cv::FILLED);
    cv::rectangle(occupied, cv::Point(x0, y0), cv::Point(x1, y1), cv::Scalar(255), cv::FILLED);
  };
  for (std::size_t k = 0; k < p.groups.size(); ++k) {
    const BoxGroup& g = p.groups[k];
    const BoxStats& s = stats[k];
    const double centre = (static_cast<double>(k) + 0.5) * slot;
    draw_x_tick(image, frame, frame.plot.x + centre, g.label, slot_w);
    if (s.n == 0) {
      draw_no_data(area, {centre, plot_h / 2.0}, slot_w, 0.5);
      continue;
    }
    const cv::Scalar colour = bgr(g.colour >= 0 ? g.colour : static_cast<int>(k));
    const int cx = cvRound(centre), left = cx - half, right = cx + half;
    const int top = row(s.q3), bottom = row(s.q1);
    const int high = row(s.whisker_high), low = row(s.whisker_low);
    // Whiskers with caps of half the box's width, 1 pixel thick.
    fill(cx, high, cx, top, colour);
    fill(cx, bottom, cx, low, colour);
    fill(cx - half / 2, high, cx + half / 2, high, colour);
    fill(cx - half / 2, low, cx + half / 2, low, colour);
    // The box from the first to the third quartile, translucent inside, with a 2 pixel outline,
    // and the median across it, 3 pixels centred on its row.
    cv::Mat inside = area(cv::Rect(left, top, right - left + 1, bottom - top + 1));
    cv::addWeighted(cv::Mat(inside.size(), inside.type(), colour), 0.22, inside, 0.78, 0, inside);
    fill(left - 1, top - 1, right + 1, top, colour);
    fill(left - 1, bottom, right + 1, bottom + 1, colour);
    fill(left - 1, top, left, bottom, colour);
    fill(right, top, right + 1, bottom, colour);
    const int middle = row(s.median);
    fill(left + 1, middle - 1, right - 1, middle + 1, kInk);
    // Outliers as dots on the box's axis; every value as a small dot beside the box.
    for (const double v : s.outliers) {
      const cv::Point q(cvRound(centre * kSub), cvRound(frame.row(v) * kSub));
      cv::circle(area, q, static_cast<int>(3 * kSub), colour, cv::FILLED, cv::LINE_AA, kShift);
      cv::circle(occupied, q, static_cast<int>(4 * kSub), cv::Scalar(255), cv::FILLED, cv::LINE_8,
                 kShift);
    }
    const double dots_x = right + 7.0;
    if (dots_x + 3 < (static_cast<double>(k) + 1) * slot)
      for (const double v : g.values) {
        if (!std::isfinite(v)) continue;
        const cv::Point q(cvRound(dots_x * kSub), cvRound(frame.row(v) * kSub));
        cv::circle(area, q, static_cast<int>(2 * kSub), fade(colour), cv::FILLED, cv::LINE_AA,
                   kShift);
        cv::circle(occupied, q, static_cast<int>(3 * kSub), cv::Scalar(255), cv::FILLED, cv::LINE_8,
                   kShift);
      }
  }

  draw_y_axis(image, frame);
  draw_titles(image, frame, p.title, "", p.y_label);
  if (p.groups.empty()) {
    draw_no_data(area, {plot_w / 2.0, plot_h / 2.0}, plot_w);
    return;
  }
  draw_legend(image, frame.plot, occupied, legend);
}

}  // namespace

// ---------------------------------------------------------------------------------------------

std::array<std::uint8_t, 3> series_colour(int i) {
  return kPalette[static_cast<std::size_t>(((i % 10) + 10) % 10)];
}

std::vector<double> moving_average(const std::vector<double>& y, int window) {
  if (window < 1)
    throw std::invalid_argument("moving average: the window must be at least 1, not " +
                                std::to_string(window));
  const auto w = static_cast<std::size_t>(window);
  std::vector<double> out(y.size(), kNaN);
  double sum = 0;
  std::size_t count = 0;
  for (std::size_t i = 0; i < y.size(); ++i) {
    if (std::isfinite(y[i])) {
      sum += y[i];
      ++count;
    }
    if (i >= w && std::isfinite(y[i - w])) {
      sum -= y[i - w];
      --count;
    }
    if (count > 0) out[i] = sum / static_cast<double>(count);
    if (count == 0) sum = 0;  // drops rounding left over from values that left the window
  }
  return out;
}

void write_plot(const std::vector<Panel>& panels, const std::filesystem::path& png, int panel_width,
                int panel_height) {
  if (panels.empty()) throw std::invalid_argument("a plot needs at least one panel");
  check_panel_size(panel_width, panel_height);
  for (const auto& p : panels)
    for (const auto& s : p.series) {
      const std::string name = "series '" + s.label + "' of panel '" + p.title + "'";
      if (s.y.size() != s.x.size())
        throw std::invalid_argument(name + ": " + std::to_string(s.x.size()) + " x values but " +
                                    std::to_string(s.y.size()) + " y values");
      if (s.y_low.size() != s.y_high.size() || (!s.y_low.empty() && s.y_low.size() != s.x.size()))
        throw std::invalid_argument(name + ": its band has " + std::to_string(s.y_low.size()) +
                                    " low and " + std::to_string(s.y_high.size()) +
                                    " high values for " + std::to_string(s.x.size()) + " x values");
    }
  write_panels(panels, png, panel_width, panel_height, draw_panel);
}

BoxStats box_stats(const std::vector<double>& values) {
  std::vector<double> x;
  for (const double v : values)
    if (std::isfinite(v)) x.push_back(v);
  BoxStats s;
  s.n = x.size();
  if (x.empty()) return s;
  std::sort(x.begin(), x.end());
  s.q1 = quantile_sorted(x, 0.25);
  s.median = quantile_sorted(x, 0.5);
  s.q3 = quantile_sorted(x, 0.75);
  const double reach = 1.5 * (s.q3 - s.q1);
  const double lowest = s.q1 - reach, highest = s.q3 + reach;
  s.whisker_low = s.q1;
  s.whisker_high = s.q3;
  for (const double v : x) {
    if (v < lowest || v > highest)
      s.outliers.push_back(v);
    else {
      s.whisker_low = std::min(s.whisker_low, v);
      s.whisker_high = std::max(s.whisker_high, v);
    }
  }
  return s;
}

void write_box_plot(const std::vector<BoxPanel>& panels, const std::filesystem::path& png,
                    int panel_width, int panel_height) {
  if (panels.empty()) throw std::invalid_argument("a box plot needs at least one panel");
  check_panel_size(panel_width, panel_height);
  write_panels(panels, png, panel_width, panel_height, draw_box_panel);
}

void plot_training_curves(const common::Table& log, const std::filesystem::path& png,
                          std::optional<double> cost_limit) {
  const std::vector<double> steps = log.values("global_step");
  // A learner that takes no env steps (bc) has no episodes to plot: its losses per update.
  const bool no_steps = std::all_of(steps.begin(), steps.end(), [](double v) { return v == 0; });
  if (no_steps && !steps.empty() && log.column("update") >= 0) {
    const std::vector<double> updates = log.values("update");
    Panel p;
    p.title = "losses";
    p.x_label = "update";
    p.y_label = "loss";
    for (const char* column : {"losses/train_loss", "losses/validation_loss"})
      if (log.column(column) >= 0)
        p.series.push_back({.label = std::string(column).substr(7),
                            .x = updates,
                            .y = log.values(column),
                            .colour = static_cast<int>(p.series.size())});
    write_plot({p}, png);
    return;
  }
  // The raw values faded, under a moving average over the logged (finite) ones only, so a sparse
  // log (a value on updates where an episode ended) still gets a continuous smoothed curve.
  const auto curve = [&](const std::string& column, const std::string& what, int colour) {
    Panel p;
    p.title = "episodic " + what;
    p.x_label = "global step";
    p.y_label = what;
    const std::vector<double> y = log.values(column);
    p.series.push_back(
        {.label = "episodic " + what, .x = steps, .y = y, .colour = colour, .faded = true});
    std::vector<double> xs, ys;
    for (std::size_t i = 0; i < y.size(); ++i)
      if (std::isfinite(steps[i]) && std::isfinite(y[i])) {
        xs.push_back(steps[i]);
        ys.push_back(y[i]);
      }
    if (ys.size() >= 5) {
      const int window = std::clamp(static_cast<int>(ys.size() / 10), 2, 50);
      p.series.push_back({.label = "moving average of " + std::to_string(window),
                          .x = xs,
                          .y = moving_average(ys, window),
                          .colour = colour});
    }
    return p;
  };
  std::vector<Panel> panels = {curve("charts/episodic_return", "return", 0)};
  if (const int c = log.column("charts/episodic_cost"); c >= 0) {
    // An env that charges no cost (and a learner that keeps to no limit): no cost panel.
    const bool any = std::any_of(log.rows.begin(), log.rows.end(), [&](const auto& r) {
      const double v = r[static_cast<std::size_t>(c)];
      return std::isfinite(v) && (v != 0 || cost_limit);
    });
    if (any) {
      Panel& p = panels.emplace_back(curve("charts/episodic_cost", "cost", 3));
      if (cost_limit) {
        p.limit = cost_limit;
        p.limit_label = "cost limit d = " + format_number(*cost_limit);
      }
    }
  }
  // A learner that evaluates now and then (ddpg_her after each epoch): its success rate.
  if (const int c = log.column("charts/success_rate"); c >= 0) {
    std::vector<double> xs, ys;
    for (std::size_t i = 0; i < log.rows.size(); ++i)
      if (std::isfinite(log.rows[i][static_cast<std::size_t>(c)])) {
        xs.push_back(steps[i]);
        ys.push_back(log.rows[i][static_cast<std::size_t>(c)]);
      }
    if (!ys.empty()) {
      Panel& p = panels.emplace_back();
      p.title = "evaluation success rate";
      p.x_label = "global step";
      p.y_label = "success rate";
      p.series.push_back({.label = "deterministic policy", .x = xs, .y = ys, .colour = 2});
    }
  }
  write_plot(panels, png);
}

}  // namespace surgym::tools
