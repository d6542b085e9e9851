// GAIL's discriminator: the pair encoding (standardised observations, one-hot and scaled
// actions, the spaces it refuses), its rewards, and that it learns to separate two known
// distributions.
#include "agents/gail/discriminator.h"

#include <gtest/gtest.h>

#include <cmath>

#include "tests/error_of.h"

namespace surgym::agents::gail {
namespace {

using envs::Space;
using testing::error_of;

TEST(PairEncoderTest, StandardisesObservationsAndEncodesMultiDiscreteOneHot) {
  PairEncoder encoder(Space::box({2}, -10, 10), Space::multi_discrete({3, 2}));
  ASSERT_EQ(encoder.input_size(), 2 + 3 + 2);
  // Expert observations: the first input has mean 2 and sd 1, the second never varies.
  const std::vector<float> obs = {1, 5, 3, 5, 2, 5};
  encoder.fit(obs, 3);
  const float x[2] = {4, 7}, action[2] = {2, 0};
  float column[7];
  encoder.encode(x, action, column);
  EXPECT_FLOAT_EQ(column[0], 2.0f);  // (4 - 2) / 1
  EXPECT_FLOAT_EQ(column[1], 2.0f);  // constant input: centred only
  EXPECT_EQ(std::vector<float>(column + 2, column + 7), (std::vector<float>{0, 0, 1, 1, 0}));
  // Far outside the expert's range: clipped.
  const float far[2] = {1000, 5};
  encoder.encode(far, action, column);
  EXPECT_FLOAT_EQ(column[0], 10.0f);
}

TEST(PairEncoderTest, ScalesBoxActionsFromTheirBoundsAndClipsThem) {
  PairEncoder encoder(Space::box({1}, -1, 1), Space::box({2}, {-2, 0}, {2, 4}));
  const float x[1] = {0}, action[2] = {1, 9};
  float column[3];
  encoder.encode(x, action, column);
  EXPECT_FLOAT_EQ(column[1], 0.5f);
  EXPECT_FLOAT_EQ(column[2], 1.0f);  // 9 clipped to 4, the bound
}

TEST(PairEncoderTest, RefusesWhatItCannotEncode) {
  EXPECT_NE(error_of([] {
              PairEncoder(Space::box({4, 4, 3}, 0, 255, envs::DType::kUInt8), Space::discrete(3));
            }).find("flat float32 Box observations"),
            std::string::npos);
  EXPECT_NE(error_of([] {
              PairEncoder(Space::dict({{"a", Space::box({1}, 0, 1)}}), Space::discrete(3));
            }).find("flat float32 Box observations"),
            std::string::npos);
  EXPECT_NE(error_of([] {
              PairEncoder(Space::box({1}, 0, 1), Space::box({1}, -INFINITY, INFINITY));
            }).find("finite bounds"),
            std::string::npos);
}

TEST(GailRewardTest, LogitAndPositiveForms) {
  EXPECT_FLOAT_EQ(gail_reward(1.5f, GailReward::kLogit), 1.5f);
  EXPECT_FLOAT_EQ(gail_reward(-40.0f, GailReward::kLogit), -10.0f);
  // -log(1 - D) with D = sigmoid(z).
  for (float z : {-3.0f, 0.0f, 2.0f}) {
    const double d = 1.0 / (1.0 + std::exp(-double(z)));
    EXPECT_NEAR(gail_reward(z, GailReward::kPositive), -std::log(1.0 - d), 1e-5);
  }
  EXPECT_EQ(parse_gail_reward("positive"), GailReward::kPositive);
  EXPECT_NE(error_of([] { parse_gail_reward("exp"); }).find("'gail_reward'"), std::string::npos);
}

// Expert pairs around (+1, +1) with action 0, generator pairs around (-1, -1) with action 1 on
// the observation, overlapping a little (sd 0.7): a trained discriminator tells most apart on
// fresh samples, and its logits order them.
TEST(DiscriminatorTest, SeparatesTwoKnownDistributions) {
  PairEncoder encoder(Space::box({2}, -10, 10), Space::discrete(2));
  common::Rng rng(3);
  const auto draw = [&](bool expert, int count, std::vector<float>& obs, std::vector<float>& act) {
    obs.clear();
    act.clear();
    for (int n = 0; n < count; ++n) {
      for (int j = 0; j < 2; ++j) obs.push_back(float((expert ? 1 : -1) + 0.7 * rng.normal()));
      act.push_back(rng.uniform() < 0.7 ? (expert ? 0.0f : 1.0f) : (expert ? 1.0f : 0.0f));
    }
  };
  std::vector<float> obs, act;
  draw(true, 512, obs, act);
  encoder.fit(obs, 512);
  Discriminator disc(encoder.input_size(), {32, 32}, 1e-3f, 7);
  nn::Matrix x(encoder.input_size(), 128), expert_x, generator_x;
  DiscriminatorStats first, last;
  for (int step = 0; step < 300; ++step) {
    draw(true, 64, obs, act);
    encoder.encode_all(obs, act, 64, expert_x);
    draw(false, 64, obs, act);
    encoder.encode_all(obs, act, 64, generator_x);
    x << expert_x, generator_x;
    DiscriminatorStats stats;
    disc.train_step(x, 64, 0.0f, stats);
    if (step == 0) first = stats;
    last = stats;
  }
  EXPECT_LT(last.loss, 0.5 * first.loss);

  nn::Vector logits;
  int right = 0;
  for (bool expert : {true, false}) {
    draw(expert, 1000, obs, act);
    encoder.encode_all(obs, act, 1000, x);
    disc.logits(x, logits);
    for (int n = 0; n < 1000; ++n) right += expert ? logits[n] > 0 : logits[n] < 0;
  }
  EXPECT_GT(right, 1900);  // the Bayes classifier gets about 99 %
}

TEST(DiscriminatorTest, LabelSmoothingKeepsExpertLogitsFinite) {
  // Perfectly separable data: without smoothing the expert logits grow without bound; with
  // target 0.9 they settle near logit(0.9) = 2.2.
  PairEncoder encoder(Space::box({1}, -10, 10), Space::discrete(2));
  Discriminator disc(encoder.input_size(), {16}, 1e-2f, 1);
  nn::Matrix x(encoder.input_size(), 2);
  const float e[1] = {1}, g[1] = {-1}, a0[1] = {0}, a1[1] = {1};
  encoder.encode(e, a0, x.col(0).data());
  encoder.encode(g, a1, x.col(1).data());
  for (int step = 0; step < 3000; ++step) {
    DiscriminatorStats stats;
    disc.train_step(x, 1, 0.1f, stats);
  }
  nn::Vector logits;
  disc.logits(x, logits);
  EXPECT_NEAR(logits[0], std::log(0.9 / 0.1), 0.3);
  EXPECT_LT(logits[1], -3.0f);
}

}  // namespace
}  // namespace surgym::agents::gail
