#include "envs/colon/overlays.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

#include "envs/colon/colon_env.h"

namespace surgym::envs::colon {
namespace {

ColonEnv& colon_of(Env& env, const char* what) {
  auto* colon = dynamic_cast<ColonEnv*>(&env.unwrapped());
  if (colon == nullptr)
    throw std::invalid_argument(std::string(what) + " needs a colon env (" + env.spec().id +
                                " is not one)");
  return *colon;
}

// Pixel of world point p in MJCF camera `cam` of a size x size image (false if behind it).
bool project(const mjModel* m, const mjData* d, int cam, const double p[3], int size,
             cv::Point* out) {
  const double* pos = d->cam_xpos + 3 * cam;
  const double* mat = d->cam_xmat + 9 * cam;
  const double rel[3] = {p[0] - pos[0], p[1] - pos[1], p[2] - pos[2]};
  double c[3];
  mju_mulMatTVec(c, mat, rel, 3, 3);
  if (c[2] >= -1e-6) return false;  // MuJoCo cameras look along their -z
  const double f = 0.5 * size / std::tan(0.5 * m->cam_fovy[cam] * mjPI / 180);
  *out = cv::Point(static_cast<int>(0.5 * size + f * c[0] / -c[2]),
                   static_cast<int>(0.5 * size - f * c[1] / -c[2]));
  return true;
}

// Draws `path` on a size x size image of the colon's overview camera.
void draw_path(const ColonEnv& colon, const std::vector<std::array<double, 3>>& path, int size,
               const cv::Scalar& colour, cv::Mat& image) {
  const mjModel* m = colon.physics().model();
  const int cam = mj_name2id(m, mjOBJ_CAMERA, "overview");
  std::vector<cv::Point> points;
  cv::Point p;
  for (const auto& q : path)
    if (project(m, colon.physics().data(), cam, q.data(), size, &p)) points.push_back(p);
  cv::polylines(image, points, false, colour, 2, cv::LINE_AA);
}

std::array<double, 3> tip_of(const ColonEnv& colon) {
  const double* tip = colon.physics().tip_position();
  return {tip[0], tip[1], tip[2]};
}

class ColonVideoOverlay : public suite::VideoOverlay {
 public:
  explicit ColonVideoOverlay(ColonEnv& colon) : colon_(colon) {}
  void new_episode() override { path_.clear(); }
  void record() override { path_.push_back(tip_of(colon_)); }
  void draw(const std::string& camera, int size, std::uint8_t* rgb) override {
    cv::Mat tile(size, size, CV_8UC3, rgb);
    if (camera == "tip" && colon_.lumen().detected) {
      // The lumen as the policy's detector found it, scaled from the observation image.
      const double scale = static_cast<double>(size) / colon_.common().image_size;
      const cv::Point centre(static_cast<int>(colon_.lumen().x * scale),
                             static_cast<int>(colon_.lumen().y * scale));
      cv::circle(tile, centre, std::max(3, size / 40), cv::Scalar(40, 255, 40), 2, cv::LINE_AA);
      cv::drawMarker(tile, cv::Point(size / 2, size / 2), cv::Scalar(255, 255, 255),
                     cv::MARKER_CROSS, size / 20, 1);
    }
    if (camera == "overview" && path_.size() > 1)
      draw_path(colon_, path_, size, cv::Scalar(255, 230, 40), tile);
  }

 private:
  ColonEnv& colon_;
  std::vector<std::array<double, 3>> path_;
};

class ColonTrajectoryPlot : public suite::TrajectoryPlot {
 public:
  ColonTrajectoryPlot(Env& env, ColonEnv& colon)
      : env_(env),
        colon_(colon),
        contact_field_(env.spec().info_index("wall_contact")),
        success_field_(env.spec().info_index("success")) {
    const auto& fields = env.spec().info_fields;
    if (std::find(fields.begin(), fields.end(), "jerk_index") != fields.end())
      jerk_field_ = static_cast<int>(env.spec().info_index("jerk_index"));
  }
  void new_episode() override {
    paths_.emplace_back();
    contacts_.emplace_back();
  }
  void step(std::span<const double> info) override {
    paths_.back().push_back(tip_of(colon_));
    contacts_.back().push_back(info[contact_field_] > 0);
  }
  void end_episode(std::uint64_t seed, std::span<const double> info) override {
    char label[96];
    std::snprintf(
        label, sizeof label, "seed %llu: %s%s", static_cast<unsigned long long>(seed),
        info[success_field_] ? "reached" : "not reached",
        jerk_field_ >= 0
            ? (", J = " + std::to_string(static_cast<int>(info[jerk_field_])) + " cm/s^3").c_str()
            : "");
    labels_.push_back(label);
  }
  void save(const std::string& png, int size) override {
    save_trajectory_plot(env_, paths_, contacts_, labels_, png, size);
  }

 private:
  Env& env_;
  ColonEnv& colon_;
  std::size_t contact_field_, success_field_;
  int jerk_field_ = -1;
  std::vector<std::vector<std::array<double, 3>>> paths_;
  std::vector<std::vector<bool>> contacts_;
  std::vector<std::string> labels_;
};

}  // namespace

std::unique_ptr<suite::VideoOverlay> make_video_overlay(Env& env) {
  return std::make_unique<ColonVideoOverlay>(colon_of(env, "a colon video overlay"));
}

std::unique_ptr<suite::TrajectoryPlot> make_trajectory_plot(Env& env) {
  return std::make_unique<ColonTrajectoryPlot>(env, colon_of(env, "a trajectory plot"));
}

void save_trajectory_plot(Env& env, const std::vector<std::vector<std::array<double, 3>>>& paths,
                          const std::vector<std::vector<bool>>& contacts,
                          const std::vector<std::string>& labels, const std::string& png,
                          int size) {
  ColonEnv& colon = colon_of(env, "a trajectory plot");
  std::vector<std::uint8_t> rgb(static_cast<std::size_t>(size) * size * 3);
  env.render("overview", size, size, rgb.data());
  cv::Mat image(size, size, CV_8UC3, rgb.data());
  // RGB colours that stay apart on the pink colon.
  const cv::Scalar colours[] = {{255, 230, 40},  {60, 200, 255},  {120, 255, 120},
                                {255, 120, 255}, {255, 255, 255}, {255, 150, 40}};
  for (std::size_t i = 0; i < paths.size(); ++i) {
    const cv::Scalar& c = colours[i % std::size(colours)];
    draw_path(colon, paths[i], size, c, image);
    const cv::Point at(10, 24 + 22 * static_cast<int>(i));
    cv::putText(image, i < labels.size() ? labels[i] : "", at, cv::FONT_HERSHEY_SIMPLEX, 0.55, c, 1,
                cv::LINE_AA);
  }
  // Contacts on top of every path, so that no later path hides them.
  const mjModel* m = colon.physics().model();
  const int cam = mj_name2id(m, mjOBJ_CAMERA, "overview");
  cv::Point p;
  for (std::size_t i = 0; i < contacts.size() && i < paths.size(); ++i)
    for (std::size_t k = 0; k < contacts[i].size() && k < paths[i].size(); ++k)
      if (contacts[i][k] && project(m, colon.physics().data(), cam, paths[i][k].data(), size, &p))
        cv::circle(image, p, 2, cv::Scalar(230, 0, 0), cv::FILLED, cv::LINE_AA);
  if (!contacts.empty())
    cv::putText(image, "red: wall contact", cv::Point(10, size - 12), cv::FONT_HERSHEY_SIMPLEX,
                0.55, cv::Scalar(230, 0, 0), 1, cv::LINE_AA);
  cv::Mat bgr;
  cv::cvtColor(image, bgr, cv::COLOR_RGB2BGR);
  if (!cv::imwrite(png, bgr)) throw std::runtime_error("cannot write '" + png + "'");
}

}  // namespace surgym::envs::colon
