// The sweep report's learning curves say what their x axis counts: env steps, or decisions when
// the env holds each action for several env steps; the steps to a success rate.
#include "tools/surgym/sweep_report.h"

#include <gtest/gtest.h>

#include <cmath>

namespace surgym::tools {
namespace {

TEST(SweepReport, StepsAxisNamesDecisionsWhenActionsAreHeld) {
  EXPECT_EQ(steps_axis_label({}), "env steps");
  EXPECT_EQ(steps_axis_label({{"colon", "C3"}, {"action_repeat", "1"}}), "env steps");
  EXPECT_EQ(steps_axis_label({{"colon", "C3"}, {"action_repeat", "4"}}),
            "decisions (4 env steps each)");
}

TEST(SweepReport, StepsToASuccessRateAreThoseOfTheFirstEvaluationReachingIt) {
  const double nan = std::nan("");
  common::Table log;
  log.columns = {"global_step", "charts/success_rate"};
  log.rows = {{100, nan}, {200, 0.3}, {300, nan}, {400, 0.5}, {500, 0.2}, {600, 0.95}};
  EXPECT_EQ(steps_to_success(log, 0.5), 400.0);
  EXPECT_EQ(steps_to_success(log, 0.9), 600.0);
  EXPECT_EQ(steps_to_success(log, 0.99), std::nullopt);
  log.columns[1] = "charts/episodic_return";  // a learner that does not evaluate
  EXPECT_EQ(steps_to_success(log, 0.5), std::nullopt);
}

}  // namespace
}  // namespace surgym::tools
