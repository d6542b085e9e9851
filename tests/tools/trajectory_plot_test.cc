// eval --trajectory-plot marks the steps where the tip touched the wall: red dots on the path of
// an episode with contacts, none on one without.
#include <gtest/gtest.h>

#include <filesystem>
#include <opencv2/imgcodecs.hpp>

#include "tools/surgym/commands.h"

namespace surgym::tools {
namespace {

// Pixels of the contact red (RGB 230, 0, 0) above the legend line at the image's bottom.
int red_pixels(const std::string& png) {
  const cv::Mat bgr = cv::imread(png);
  EXPECT_FALSE(bgr.empty()) << png;
  int n = 0;
  for (int y = 0; y < bgr.rows - 30; ++y)
    for (int x = 0; x < bgr.cols; ++x) {
      const cv::Vec3b p = bgr.at<cv::Vec3b>(y, x);
      n += p[2] > 180 && p[1] < 50 && p[0] < 50;
    }
  return n;
}

// The first 800 steps of C3: the grid controller touches the wall in 175 of them (through the
// model's 100 deg camera), the centerline oracle in none.
nlohmann::json plot(const char* policy, const std::string& png) {
  EvalArgs a;
  a.id = "ColonNavSafe-v0";
  a.policy = policy;
  a.env_args = {"colon=C3", "max_steps=800"};
  a.episodes = 1;
  a.trajectory_plot = png;
  return run_eval(a);
}

TEST(TrajectoryPlot, WallContactsAreMarkedInRed) {
  const auto dir = std::filesystem::temp_directory_path();
  const std::string touching = (dir / "surgym_traj_grid.png").string(),
                    clear = (dir / "surgym_traj_oracle.png").string();
  const nlohmann::json grid = plot("grid", touching), oracle = plot("oracle", clear);
  ASSERT_GT(grid["per_episode"][0]["collisions"].get<double>(), 100);
  ASSERT_EQ(oracle["per_episode"][0]["collisions"].get<double>(), 0);
  EXPECT_GT(red_pixels(touching), 100);
  EXPECT_EQ(red_pixels(clear), 0);
}

}  // namespace
}  // namespace surgym::tools
