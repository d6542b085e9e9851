// The sweep report's learning curves say what their x axis counts: env steps, or decisions when
// the env holds each action for several env steps.
#include "tools/surgym/sweep_report.h"

#include <gtest/gtest.h>

namespace surgym::tools {
namespace {

TEST(SweepReport, StepsAxisNamesDecisionsWhenActionsAreHeld) {
  EXPECT_EQ(steps_axis_label({}), "env steps");
  EXPECT_EQ(steps_axis_label({{"colon", "C3"}, {"action_repeat", "1"}}), "env steps");
  EXPECT_EQ(steps_axis_label({{"colon", "C3"}, {"action_repeat", "4"}}),
            "decisions (4 env steps each)");
}

}  // namespace
}  // namespace surgym::tools
