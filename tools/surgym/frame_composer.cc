#include "tools/surgym/frame_composer.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

#include "envs/colon/colon_env.h"

namespace surgym::tools {
namespace {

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
void draw_path(const envs::colon::ColonEnv& colon, const std::vector<std::array<double, 3>>& path,
               int size, const cv::Scalar& colour, cv::Mat& image) {
  const mjModel* m = colon.physics().model();
  const int cam = mj_name2id(m, mjOBJ_CAMERA, "overview");
  std::vector<cv::Point> points;
  cv::Point p;
  for (const auto& q : path)
    if (project(m, colon.physics().data(), cam, q.data(), size, &p)) points.push_back(p);
  cv::polylines(image, points, false, colour, 2, cv::LINE_AA);
}

}  // namespace

FrameComposer::FrameComposer(envs::Env& env, const std::string& cameras, int size)
    : env_(env), size_(size), tile_(static_cast<std::size_t>(size) * size * 3) {
  const auto& known = env.spec().cameras;
  std::size_t start = 0;
  while (start <= cameras.size()) {
    const std::size_t plus = std::min(cameras.find('+', start), cameras.size());
    const std::string name = cameras.substr(start, plus - start);
    if (std::find(known.begin(), known.end(), name) == known.end()) {
      std::string list;
      for (const auto& c : known) list += (list.empty() ? "" : ", ") + c;
      throw std::invalid_argument(env.spec().id + " has no camera '" + name +
                                  "'; it has: " + (list.empty() ? "no cameras" : list));
    }
    views_.push_back(name);
    start = plus + 1;
  }
}

void FrameComposer::new_episode() { path_.clear(); }

void FrameComposer::compose(std::uint8_t* rgb) {
  auto* colon = dynamic_cast<envs::colon::ColonEnv*>(&env_.unwrapped());
  if (colon) {
    const double* tip = colon->physics().tip_position();
    path_.push_back({tip[0], tip[1], tip[2]});
  }
  const int w = width();
  for (std::size_t v = 0; v < views_.size(); ++v) {
    env_.render(views_[v], size_, size_, tile_.data());
    cv::Mat tile(size_, size_, CV_8UC3, tile_.data());
    if (colon && views_[v] == "tip" && colon->lumen().detected) {
      // The lumen as the policy's detector found it, scaled from the observation image.
      const double scale = static_cast<double>(size_) / colon->common().image_size;
      const cv::Point centre(static_cast<int>(colon->lumen().x * scale),
                             static_cast<int>(colon->lumen().y * scale));
      cv::circle(tile, centre, std::max(3, size_ / 40), cv::Scalar(40, 255, 40), 2, cv::LINE_AA);
      cv::drawMarker(tile, cv::Point(size_ / 2, size_ / 2), cv::Scalar(255, 255, 255),
                     cv::MARKER_CROSS, size_ / 20, 1);
    }
    if (colon && views_[v] == "overview" && path_.size() > 1)
      draw_path(*colon, path_, size_, cv::Scalar(255, 230, 40), tile);
    for (int y = 0; y < size_; ++y)
      std::memcpy(rgb + (static_cast<std::size_t>(y) * w + v * size_) * 3,
                  tile_.data() + static_cast<std::size_t>(y) * size_ * 3,
                  static_cast<std::size_t>(size_) * 3);
  }
}

void save_trajectory_plot(envs::Env& env,
                          const std::vector<std::vector<std::array<double, 3>>>& paths,
                          const std::vector<std::vector<bool>>& contacts,
                          const std::vector<std::string>& labels, const std::string& png,
                          int size) {
  auto* colon = dynamic_cast<envs::colon::ColonEnv*>(&env.unwrapped());
  if (colon == nullptr)
    throw std::invalid_argument("a trajectory plot needs a colon env (" + env.spec().id +
                                " is not one)");
  std::vector<std::uint8_t> rgb(static_cast<std::size_t>(size) * size * 3);
  env.render("overview", size, size, rgb.data());
  cv::Mat image(size, size, CV_8UC3, rgb.data());
  // RGB colours that stay apart on the pink colon.
  const cv::Scalar colours[] = {{255, 230, 40},  {60, 200, 255},  {120, 255, 120},
                                {255, 120, 255}, {255, 255, 255}, {255, 150, 40}};
  for (std::size_t i = 0; i < paths.size(); ++i) {
    const cv::Scalar& c = colours[i % std::size(colours)];
    draw_path(*colon, paths[i], size, c, image);
    const cv::Point at(10, 24 + 22 * static_cast<int>(i));
    cv::putText(image, i < labels.size() ? labels[i] : "", at, cv::FONT_HERSHEY_SIMPLEX, 0.55, c, 1,
                cv::LINE_AA);
  }
  // Contacts on top of every path, so that no later path hides them.
  const mjModel* m = colon->physics().model();
  const int cam = mj_name2id(m, mjOBJ_CAMERA, "overview");
  cv::Point p;
  for (std::size_t i = 0; i < contacts.size() && i < paths.size(); ++i)
    for (std::size_t k = 0; k < contacts[i].size() && k < paths[i].size(); ++k)
      if (contacts[i][k] && project(m, colon->physics().data(), cam, paths[i][k].data(), size, &p))
        cv::circle(image, p, 2, cv::Scalar(230, 0, 0), cv::FILLED, cv::LINE_AA);
  if (!contacts.empty())
    cv::putText(image, "red: wall contact", cv::Point(10, size - 12), cv::FONT_HERSHEY_SIMPLEX,
                0.55, cv::Scalar(230, 0, 0), 1, cv::LINE_AA);
  cv::Mat bgr;
  cv::cvtColor(image, bgr, cv::COLOR_RGB2BGR);
  if (!cv::imwrite(png, bgr)) throw std::runtime_error("cannot write '" + png + "'");
}

}  // namespace surgym::tools
