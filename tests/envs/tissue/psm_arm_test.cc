#include "envs/tissue/psm_arm.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <random>
#include <stdexcept>
#include <string>
#include <utility>

#include "envs/core/mujoco_model.h"
#include "tests/error_of.h"
#include "tests/temp_dir_test.h"

namespace surgym::envs::tissue {
namespace {

using surgym::testing::error_of;

// A scene around psm.xml: the RCM on a tilted static body, a free ball below the RCM and a
// static box, so that the PSM's contacts can be checked.
std::string scene(const std::string& rcm_body_extra) {
  return R"(<mujoco model="psm_test">
  <worldbody>
    <body name="holder" pos="0.1 -0.05 0.4" euler="0.2 -0.3 0.5">)" +
         rcm_body_extra + R"(
      <site name="psm_rcm" pos="0.01 0.02 0.03" euler="0.1 0.2 -0.4"/>
    </body>
    <include file="psm.xml"/>
    <body name="ball" pos="0 0 -1"><freejoint/><geom name="ball" type="sphere" size="0.003"/></body>
    <body name="block" pos="0 0 -2"><geom name="block" type="box" size="0.01 0.01 0.01"/></body>
  </worldbody>
</mujoco>)";
}

class PsmArmTest : public surgym::testing::TempDirTest {
 protected:
  std::string prefix() const override { return "psm_arm"; }
  void load(const std::string& rcm_body_extra = "") {
    std::filesystem::copy_file(std::string(SURGYM_MODELS_DIR) + "/tissue/psm.xml", dir_ / "psm.xml",
                               std::filesystem::copy_options::overwrite_existing);
    model_ = load_model_file(write_file("scene.xml", scene(rcm_body_extra)).string());
    data_ = make_data(model_.get());
  }
  int site(const char* name) const { return require_id(model_.get(), mjOBJ_SITE, name); }
  int body(const char* name) const { return require_id(model_.get(), mjOBJ_BODY, name); }
  const double* site_pos(const char* name) const { return data_->site_xpos + 3 * site(name); }

  ModelPtr model_;
  DataPtr data_;
};

double distance(const double* a, const double* b) {
  return std::hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]);
}

TEST_F(PsmArmTest, LoadsAsTopLevelMocapBodies) {
  load();
  EXPECT_EQ(model_->nmocap, 7);
  for (const char* name : {"psm_stage", "psm_carriage", "psm_shaft", "psm_wrist", "psm_jaw_a",
                           "psm_jaw_b", "psm_tool_tip"}) {
    EXPECT_GE(model_->body_mocapid[body(name)], 0) << name;
    EXPECT_EQ(model_->body_parentid[body(name)], 0) << name;
  }
  // The instrument collides (group 1), the arm's visual does not (group 2).
  const int shaft = require_id(model_.get(), mjOBJ_GEOM, "psm_shaft");
  const int rail = require_id(model_.get(), mjOBJ_GEOM, "psm_rail");
  EXPECT_EQ(model_->geom_group[shaft], 1);
  EXPECT_EQ(model_->geom_contype[shaft], 2);
  EXPECT_EQ(model_->geom_group[rail], 2);
  EXPECT_EQ(model_->geom_contype[rail] | model_->geom_conaffinity[rail], 0);
  EXPECT_DOUBLE_EQ(model_->geom_size[3 * shaft], 0.004);  // 8 mm diameter
}

TEST_F(PsmArmTest, TipSiteMatchesTheKinematics) {
  load();
  PsmArm arm(model_.get(), data_.get());
  std::mt19937 rng(2);
  for (int trial = 0; trial < 100; ++trial) {
    PsmJoints q;
    for (int j = 0; j < kPsmJoints; ++j)
      q[j] = std::uniform_real_distribution<double>(kPsmLower[j], kPsmUpper[j])(rng);
    arm.set_joints(q, std::uniform_real_distribution<double>(kJawMin, kJawMax)(rng));
    mj_kinematics(model_.get(), data_.get());
    EXPECT_LT(distance(site_pos("psm_tip"), arm.tip_position().data()), 1e-9) << trial;
    // The same point from the RCM site's pose as MuJoCo computes it.
    const Pose tip = psm_tip_pose(q);
    const double* rcm_pos = site_pos("psm_rcm");
    const double* rcm_mat = data_->site_xmat + 9 * site("psm_rcm");
    double want[3];
    mju_mulMatVec(want, rcm_mat, tip.position.data(), 3, 3);
    mju_addTo3(want, rcm_pos);
    EXPECT_LT(distance(site_pos("psm_tip"), want), 1e-9) << trial;
    // The jaws open symmetrically about the tip frame by the jaw angle.
    const double* a = data_->xmat + 9 * body("psm_jaw_a");
    const double* b = data_->xmat + 9 * body("psm_jaw_b");
    const double cos_opening = a[1] * b[1] + a[4] * b[4] + a[7] * b[7];  // y . y
    EXPECT_NEAR(std::acos(std::clamp(cos_opening, -1.0, 1.0)), std::abs(arm.jaw_angle()), 1e-6);
  }
}

TEST_F(PsmArmTest, SolveTipHoldsTheToolOrientation) {
  load();
  PsmArm arm(model_.get(), data_.get());
  const std::array<double, 3> start = arm.tip_position();
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> offset(-0.04, 0.04);
  for (int trial = 0; trial < 200; ++trial) {
    const double target[3] = {start[0] + offset(rng), start[1] + offset(rng),
                              start[2] + offset(rng)};
    PsmJoints q;
    ASSERT_TRUE(arm.solve_tip(target, q).within_limits) << trial;
    ASSERT_TRUE(arm.reachable(target));
    arm.set_joints(q, 0.5);
    mj_kinematics(model_.get(), data_.get());
    EXPECT_LT(distance(site_pos("psm_tip"), target), 1e-9) << trial;
    const double* tip_mat = data_->site_xmat + 9 * site("psm_tip");
    for (int k = 0; k < 9; ++k) EXPECT_NEAR(tip_mat[k], arm.tool_rotation()[k], 1e-9);
  }
  // The tool points down the shaft at the nominal pose: tip z along the shaft's z.
  arm.set_joints(kPsmNominal, 0);
  mj_kinematics(model_.get(), data_.get());
  const double* shaft = data_->xmat + 9 * body("psm_shaft");
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(arm.tool_rotation()[3 * k + 2], shaft[3 * k + 2], 1e-12);
  // Far below the RCM: out of the insertion range.
  const double deep[3] = {start[0] - 0.3 * shaft[2], start[1] - 0.3 * shaft[5],
                          start[2] - 0.3 * shaft[8]};
  PsmJoints q;
  EXPECT_EQ(arm.solve_tip(deep, q).joint, 2);
  EXPECT_FALSE(arm.reachable(deep));
}

TEST_F(PsmArmTest, ChecksAWorkspaceBox) {
  load();
  PsmArm arm(model_.get(), data_.get());
  const std::array<double, 3> c = arm.tip_position();
  const double lo[3] = {c[0] - 0.045, c[1] - 0.045, c[2] - 0.03};
  const double hi[3] = {c[0] + 0.045, c[1] + 0.045, c[2] + 0.03};
  EXPECT_TRUE(arm.box_reachable(lo, hi, 5));
  // 200 mm beyond the tip along the shaft: past the insertion range.
  mj_kinematics(model_.get(), data_.get());
  const double* shaft = data_->xmat + 9 * body("psm_shaft");
  const double far[3] = {c[0] + 0.2 * shaft[2], c[1] + 0.2 * shaft[5], c[2] + 0.2 * shaft[8]};
  double bad[3] = {0, 0, 0};
  EXPECT_FALSE(arm.box_reachable(lo, far, 3, bad));
  EXPECT_FALSE(arm.reachable(bad));
  EXPECT_EQ(error_of([&] { arm.box_reachable(lo, hi, 1); }), "box_reachable: samples 1 < 2");
}

TEST_F(PsmArmTest, InsertionMovesTheSiteAlongTheShaft) {
  load();
  PsmArm arm(model_.get(), data_.get());
  PsmJoints q = {0.2, -0.3, 0.1, 1.0, 0.4, -0.5};
  arm.set_joints(q, 0);
  mj_kinematics(model_.get(), data_.get());
  const double before[3] = {site_pos("psm_tip")[0], site_pos("psm_tip")[1], site_pos("psm_tip")[2]};
  const double* shaft = data_->xmat + 9 * body("psm_shaft");
  const double axis[3] = {shaft[2], shaft[5], shaft[8]};
  const double h = 1e-4;
  q[2] += h;
  arm.set_joints(q, 0);
  mj_kinematics(model_.get(), data_.get());
  for (int k = 0; k < 3; ++k) EXPECT_NEAR((site_pos("psm_tip")[k] - before[k]) / h, axis[k], 1e-9);
}

TEST_F(PsmArmTest, InstrumentTouchesMovingBodiesOnly) {
  load();
  PsmArm arm(model_.get(), data_.get());
  // The free ball and the static block, both at the jaws' tip.
  const int ball_q = model_->jnt_qposadr[model_->body_jntadr[body("ball")]];
  for (int k = 0; k < 3; ++k) data_->qpos[ball_q + k] = arm.tip_position()[k];
  mju_copy3(model_->body_pos + 3 * body("block"), arm.tip_position().data());
  mj_forward(model_.get(), data_.get());
  const int ball = require_id(model_.get(), mjOBJ_GEOM, "ball");
  const int block = require_id(model_.get(), mjOBJ_GEOM, "block");
  const auto psm = [&](int geom) {
    return std::string(mj_id2name(model_.get(), mjOBJ_BODY, model_->geom_bodyid[geom]))
        .starts_with("psm_");
  };
  int with_ball = 0, with_block = 0;
  for (int c = 0; c < data_->ncon; ++c) {
    const mjContact& con = data_->contact[c];
    for (const auto& [mine, other] : {std::pair{con.geom1, con.geom2}, {con.geom2, con.geom1}}) {
      if (!psm(mine)) continue;
      with_ball += other == ball;
      with_block += other == block;
    }
  }
  EXPECT_GT(with_ball, 0);
  EXPECT_EQ(with_block, 0);
}

TEST_F(PsmArmTest, RejectsJointsOutsideTheLimits) {
  load();
  PsmArm arm(model_.get(), data_.get());
  EXPECT_EQ(error_of([&] {
              arm.set_joints({0, 0, 0.3, 0, 0, 0}, 0);
            }),
            "PSM joint insertion = 0.300000 is outside its limits");
  EXPECT_EQ(error_of([&] { arm.set_joints(kPsmNominal, 2.0); }),
            "PSM jaw angle 2.000000 is outside its limits");
  EXPECT_EQ(arm.joints(), kPsmNominal);  // unchanged
}

TEST_F(PsmArmTest, RequiresAStaticRcmSite) {
  load("<joint type='hinge'/><geom size='0.01' contype='0' conaffinity='0'/>");
  EXPECT_EQ(error_of([&] { PsmArm(model_.get(), data_.get()); }),
            "psm_rcm: its body holder moves; the RCM must be on a static body");
  const ModelPtr bare = load_model_string(
      "<mujoco><worldbody><body name='x'><geom size='1'/></body></worldbody></mujoco>", "bare.xml");
  const DataPtr data = make_data(bare.get());
  EXPECT_NE(error_of([&] { PsmArm(bare.get(), data.get()); }).find("psm_stage"), std::string::npos);
}

}  // namespace
}  // namespace surgym::envs::tissue
