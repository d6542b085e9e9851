// The safe env's property file (Table 9.2): it parses, fits a network of the env's shape (8
// inputs, three heads of three), and each property's box is the band along its phase's safe
// workspace limit, as the env defines the workspaces.
#include <gtest/gtest.h>

#include <cmath>
#include <map>

#include "agents/verify/property.h"
#include "envs/suite/suite.h"
#include "envs/tissue/tissue_env.h"

namespace surgym::envs::tissue {
namespace {

constexpr double kBand = 0.005;  // the file's "near a limit" (m)

agents::verify::ReluNetwork network_of_the_envs_shape() {
  agents::verify::AffineLayer hidden{Eigen::MatrixXd::Ones(4, 8), Eigen::VectorXd::Zero(4)};
  agents::verify::AffineLayer out{Eigen::MatrixXd::Ones(9, 4), Eigen::VectorXd::Zero(9)};
  return agents::verify::ReluNetwork(std::vector<double>(8, 0), std::vector<double>(8, 1),
                                     std::vector<double>(8, INFINITY), {hidden, out}, {3, 3, 3});
}

TEST(TissueProperties, TheElevenPropertiesOfTable92FitTheSafeEnvsWorkspaces) {
  const std::string file = suite::property_file("TissueRetractSafe-v0");
  ASSERT_FALSE(file.empty());
  const auto net = network_of_the_envs_shape();
  const auto properties = agents::verify::load_properties(file, net);
  ASSERT_EQ(11u, properties.size());
  // name -> (phase is retract, axis of ours, upper limit)
  const std::map<std::string, std::tuple<bool, int, bool>> expected = {
      {"theta_1L", {false, 0, false}}, {"theta_1R", {false, 0, true}},
      {"theta_2L", {false, 2, false}}, {"theta_3L", {false, 1, false}},
      {"theta_3R", {false, 1, true}},  {"theta_4L", {true, 0, false}},
      {"theta_4R", {true, 0, true}},   {"theta_5L", {true, 2, false}},
      {"theta_5R", {true, 2, true}},   {"theta_6L", {true, 1, false}},
      {"theta_6R", {true, 1, true}}};
  for (const auto& p : properties) {
    ASSERT_TRUE(expected.contains(p.name)) << p.name;
    const auto [retract, axis, upper] = expected.at(p.name);
    const SafeCylinder& w = retract ? kRetractWorkspace : kApproachWorkspace;
    EXPECT_EQ(retract ? 1 : 0, p.low[0]) << p.name << ": g";
    EXPECT_EQ(p.low[0], p.high[0]) << p.name;
    // The cylinder's bounding box, in metres, normalised as the observation is.
    const double box_low[3] = {w.centre[0] - w.radius, w.centre[1] - w.radius, w.z_low};
    const double box_high[3] = {w.centre[0] + w.radius, w.centre[1] + w.radius, w.z_high};
    for (int k = 0; k < 3; ++k) {
      double low = box_low[k], high = box_high[k];
      if (k == axis) (upper ? low : high) = upper ? high - kBand : low + kBand;
      double l[3] = {}, h[3] = {}, a[3] = {low, low, low}, b[3] = {high, high, high};
      TissueEnv::normalise(a, l);
      TissueEnv::normalise(b, h);
      EXPECT_NEAR(l[k], p.low[1 + k], 1e-8) << p.name << " axis " << k;
      EXPECT_NEAR(h[k], p.high[1 + k], 1e-8) << p.name << " axis " << k;
    }
    // p_i: the tumour before the grasp, the target after it.
    double goal[3];
    TissueEnv::normalise(retract ? Layout::kTarget : Layout::kTumourCentre, goal);
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(goal[k], p.low[4 + k], 1e-8) << p.name;
    ASSERT_EQ(1u, p.postconditions.size());
    EXPECT_EQ(axis, p.postconditions[0].head) << p.name;
    EXPECT_EQ(upper ? 2 : 0, p.postconditions[0].action) << p.name << ": the outward move";
  }
}

}  // namespace
}  // namespace surgym::envs::tissue
