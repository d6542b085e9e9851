#include "envs/core/space.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <vector>

namespace surgym::envs {
namespace {

std::vector<std::byte> floats(std::vector<float> v) {
  std::vector<std::byte> out(v.size() * 4);
  std::memcpy(out.data(), v.data(), out.size());
  return out;
}

TEST(SpaceTest, BoxContainsChecksBoundsAndFiniteness) {
  const Space box = Space::box({2}, {-1, 0}, {1, 2});
  EXPECT_EQ(box.size(), 2u);
  EXPECT_EQ(box.byte_size(), 8u);
  EXPECT_TRUE(box.contains(floats({0.5f, 2.0f}).data()));
  EXPECT_FALSE(box.contains(floats({0.5f, 2.5f}).data()));
  EXPECT_FALSE(box.contains(floats({-1.5f, 1.0f}).data()));
  EXPECT_FALSE(box.contains(floats({NAN, 1.0f}).data()));
  EXPECT_EQ(box.describe(), "Box([-1.0, 0.0], [1.0, 2.0], (2,), float32)");
  EXPECT_EQ(
      Space::box({9}, std::vector<double>(9, 0), std::vector<double>{1, 1, 1, 1, 1, 1, 1, 1, 2})
          .describe(),
      "Box(0.0, [...], (9,), float32)");
}

TEST(SpaceTest, UInt8ImageBox) {
  const Space image = Space::box({4, 4, 3}, 0, 255, DType::kUInt8);
  EXPECT_EQ(image.byte_size(), 48u);
  std::vector<std::byte> pixels(48, std::byte{255});
  EXPECT_TRUE(image.contains(pixels.data()));
  EXPECT_EQ(image.describe(), "Box(0.0, 255.0, (4,4,3), uint8)");
  const Space dark = Space::box({1}, 0, 100, DType::kUInt8);
  EXPECT_FALSE(dark.contains(pixels.data()));
}

TEST(SpaceTest, BadBoxBoundsThrow) {
  EXPECT_THROW(Space::box({2}, {0, 0}, {1}), std::invalid_argument);
  EXPECT_THROW(Space::box({1}, 1, 0), std::invalid_argument);
}

TEST(SpaceTest, ActionChecksNameTheElement) {
  const Space box = Space::box({2}, -1, 1);
  const double good[] = {0.0, 1.0};
  EXPECT_EQ(box.check_action(good), "");
  const double high[] = {0.0, 1.5};
  EXPECT_EQ(box.check_action(high), "action[1] = 1.5 is outside [-1.0, 1.0]");
  const double nan[] = {NAN, 0.0};
  EXPECT_EQ(box.check_action(nan), "action[0] = nan is NaN");
  const double short_action[] = {0.0};
  EXPECT_NE(box.check_action(short_action).find("needs 2"), std::string::npos);

  const Space md = Space::multi_discrete({3, 3, 2});
  const double ok[] = {0, 2, 1};
  EXPECT_EQ(md.check_action(ok), "");
  const double frac[] = {0, 1.5, 1};
  EXPECT_EQ(md.check_action(frac), "action[1] = 1.5 is not in {0, ..., 2}");
  const double big[] = {0, 1, 2};
  EXPECT_EQ(md.check_action(big), "action[2] = 2.0 is not in {0, ..., 1}");
  const double neg[] = {-1};
  EXPECT_NE(Space::discrete(5).check_action(neg), "");
}

TEST(SpaceTest, DiscreteObservationsAreInt64) {
  const Space d = Space::discrete(5);
  EXPECT_EQ(d.byte_size(), 8u);
  std::int64_t v = 4;
  EXPECT_TRUE(d.contains(reinterpret_cast<const std::byte*>(&v)));
  v = 5;
  EXPECT_FALSE(d.contains(reinterpret_cast<const std::byte*>(&v)));
  EXPECT_EQ(d.describe(), "Discrete(5)");
  EXPECT_EQ(Space::multi_discrete({3, 3, 3}).describe(), "MultiDiscrete([3,3,3])");
}

TEST(SpaceTest, DictEntriesAreAlignedAndCheckedInOrder) {
  const Space dict = Space::dict(
      {{"image", Space::box({3}, 0, 255, DType::kUInt8)}, {"goal", Space::box({2}, -1, 1)}});
  EXPECT_EQ(dict.entry_offset("image"), 0u);
  EXPECT_EQ(dict.entry_offset("goal"), 8u);
  EXPECT_EQ(dict.byte_size(), 16u);
  EXPECT_EQ(dict.size(), 5u);
  std::vector<std::byte> obs(16);
  float goal[2] = {0.5f, -0.5f};
  std::memcpy(obs.data() + 8, goal, sizeof goal);
  EXPECT_TRUE(dict.contains(obs.data()));
  goal[1] = -3;
  std::memcpy(obs.data() + 8, goal, sizeof goal);
  EXPECT_FALSE(dict.contains(obs.data()));
  EXPECT_THROW(dict.entry_offset("nope"), std::invalid_argument);
  ASSERT_NE(dict.entry("goal"), nullptr);
  EXPECT_EQ(dict.entry("goal")->describe(), "Box(-1.0, 1.0, (2,), float32)");
  EXPECT_EQ(dict.entry("nope"), nullptr);
  EXPECT_EQ(Space::box({2}, -1, 1).entry("goal"), nullptr);
  const double action[] = {0, 0, 0, 0, 0};
  EXPECT_NE(dict.check_action(action), "");
}

TEST(SpaceTest, SamplesAreValidActions) {
  common::Rng rng(3);
  const Space spaces[] = {Space::box({3}, -2, 5), Space::discrete(4),
                          Space::multi_discrete({3, 1, 7}),
                          Space::box({2}, {0, -INFINITY}, {INFINITY, INFINITY})};
  for (const Space& s : spaces) {
    std::vector<double> a(s.size());
    for (int k = 0; k < 200; ++k) {
      s.sample(rng, a);
      ASSERT_EQ(s.check_action(a), "") << s.describe();
    }
  }
}

}  // namespace
}  // namespace surgym::envs
