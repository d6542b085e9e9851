// OctScan-v0: its spaces, the start (the polyp detected in image quadrant 1, the lumen centred),
// joint motion and limits, reset options and their errors, the Dict observation, and the HQP
// controller's S1-S2: after the safety buffer it brings the probe tip to the polyp (one
// placement).
#include "envs/oct/oct_env.h"

#include <gtest/gtest.h>

#include <vector>

#include "envs/oct/policies.h"
#include "tests/error_of.h"

namespace surgym::envs::oct {
namespace {

using testing::error_of;

struct Episode {
  explicit Episode(const OctScanConfig& config = {})
      : env(config),
        obs(env.spec().observation_space.byte_size()),
        info(env.spec().info_fields.size()) {}
  double field(OctInfo k) const { return info[k]; }
  OctScanEnv env;
  std::vector<std::byte> obs;
  std::vector<double> info;
};

TEST(OctScanEnv, StartsWithThePolypInQuadrantOneAndTheLumenCentred) {
  Episode e;
  for (std::uint64_t seed : {1, 2, 3}) {
    e.env.reset(seed, e.obs, e.info);
    EXPECT_EQ(e.field(kInfoPolypFound), 1) << seed;
    EXPECT_GT(e.field(kInfoPolypX), 0.5) << seed;
    EXPECT_LT(e.field(kInfoPolypY), 0.5) << seed;
    EXPECT_EQ(e.field(kInfoLumenFound), 1) << seed;
    EXPECT_NEAR(e.field(kInfoLumenX), 0.5, 0.1) << seed;
    EXPECT_EQ(e.field(kInfoClassification), 0);
    EXPECT_GT(e.field(kInfoDPolyp), 0.02);  // the probe starts well away from it
  }
}

TEST(OctScanEnv, ActionsMoveTheJointsWithinTheirLimits) {
  Episode e;
  e.env.reset(1, e.obs, e.info);
  const std::vector<double> advance = {0, 0, 0, 1, 0, 0, 1};
  e.env.step(advance, e.obs, e.info);
  const auto& kin = e.env.kinematics();
  EXPECT_NEAR(e.env.q_e()[kTranslation], kin.max_speed()[kTranslation] * 0.02, 1e-12);
  const std::vector<double> back = {0, 0, 0, -1, 0, 0, -1};
  for (int k = 0; k < 5; ++k) e.env.step(back, e.obs, e.info);
  EXPECT_EQ(e.env.q_e()[kTranslation], kin.lower()[kTranslation]);
  EXPECT_EQ(e.env.q_r()[kProbeTranslation], kin.lower()[kEndoscopeDofs + kProbeTranslation]);
}

TEST(OctScanEnv, ResetOptionsSetThePolypAndBadOnesAreNamed) {
  Episode e;
  e.env.reset(1, {{"polyp", "unhealthy"}, {"polyp_diameter", "0.012"}}, e.obs, e.info);
  EXPECT_EQ(e.field(kInfoUnhealthy), 1);
  EXPECT_DOUBLE_EQ(e.env.scene().polyp().diameter, 0.012);
  e.env.reset(1, {{"polyp", "healthy"}}, e.obs, e.info);
  EXPECT_EQ(e.field(kInfoUnhealthy), 0);
  EXPECT_NE(error_of([&] {
              e.env.reset(1, {{"polyp", "sick"}}, e.obs, e.info);
            }).find("reset option polyp='sick': expected healthy or unhealthy"),
            std::string::npos);
  EXPECT_NE(error_of([&] {
              e.env.reset(1, {{"polyp_s", "far"}}, e.obs, e.info);
            }).find("reset option polyp_s='far' is not a number"),
            std::string::npos);
}

TEST(OctScanEnv, DictObservationHoldsTheImageTheBScanAndTheJoints) {
  OctScanConfig c;
  c.obs = "dict";
  Episode e(c);
  const auto& space = e.env.spec().observation_space;
  ASSERT_EQ(space.kind(), Space::Kind::kDict);
  EXPECT_EQ(space.entry("bscan")->shape(), (std::vector<int>{64, 64, 1}));
  e.env.reset(1, e.obs, e.info);
  EXPECT_TRUE(space.contains(e.obs.data()));
  // Straight and retracted at the start: the normalised joints are the limits' midpoints or
  // their lower ends.
  const auto* joints = reinterpret_cast<const float*>(e.obs.data() + space.entry_offset("joints"));
  EXPECT_FLOAT_EQ(joints[kTranslation], -1.0f);
  EXPECT_FLOAT_EQ(joints[kBendHorizontal], 0.0f);
}

// A regression check of S1-S2 on one placement (seed 0): the controller does not reach every
// polyp yet (of seeds 0-5, two come within 2 mm and three within 8 mm; see
// docs/envs/OctScan-v0.md).
TEST(OctScanEnv, HqpWaitsOutTheBufferThenBringsTheProbeToThePolyp) {
  Episode e;
  e.env.reset(0, e.obs, e.info);
  auto hqp = make_hqp_policy(e.env, 0);
  hqp->reset(0);
  const double start = e.field(kInfoDPolyp);
  std::vector<double> action(kDofs);
  double nearest = start;
  for (int t = 0; t < 2450; ++t) {
    hqp->act_one(e.obs, action);
    if (t < 830) {
      for (double a : action) EXPECT_EQ(a, 0) << t;  // the safety buffer
    }
    e.env.step(action, e.obs, e.info);
    nearest = std::min(nearest, e.field(kInfoDPolyp));
  }
  EXPECT_GT(start, 0.035);
  EXPECT_LT(nearest, 0.002);
  // Past the buffer and S1: approaching (S2) or, having seen the tissue, scanning (S3).
  const std::string control = hqp->in_control();
  EXPECT_TRUE(control == "hqp S2 approach" || control == "hqp S3 scan") << control;
}

}  // namespace
}  // namespace surgym::envs::oct
