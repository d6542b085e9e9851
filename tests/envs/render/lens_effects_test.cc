#include "envs/render/lens_effects.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <cstdlib>
#include <random>
#include <stdexcept>
#include <vector>

namespace surgym::render {
namespace {

using Image = std::vector<std::uint8_t>;

constexpr int kWidth = 128;
constexpr int kHeight = 96;

Image uniform(int width, int height, std::uint8_t value) {
  return Image(static_cast<size_t>(width) * height * 3, value);
}

std::uint8_t at(const Image& rgb, int x, int y, int c, int width = kWidth) {
  return rgb[(static_cast<size_t>(y) * width + x) * 3 + c];
}

Image apply_checked(const LensEffects& lens, const Image& in) {
  Image out(in.size() + 16, 77);  // guard bytes after the frame
  lens.apply(in.data(), out.data());
  for (size_t i = in.size(); i < out.size(); ++i) EXPECT_EQ(out[i], 77) << "wrote past the end";
  out.resize(in.size());
  return out;
}

// Intensity-weighted centre of channel c.
void centroid(const Image& rgb, int c, double& x, double& y) {
  double sum = 0, sum_x = 0, sum_y = 0;
  for (int py = 0; py < kHeight; ++py) {
    for (int px = 0; px < kWidth; ++px) {
      const double v = at(rgb, px, py, c);
      sum += v;
      sum_x += v * px;
      sum_y += v * py;
    }
  }
  ASSERT_GT(sum, 0);
  x = sum_x / sum;
  y = sum_y / sum;
}

// A white 5x5 square centred at (cx, cy) on black.
Image square_at(int cx, int cy) {
  Image rgb = uniform(kWidth, kHeight, 0);
  for (int y = cy - 2; y <= cy + 2; ++y) {
    for (int x = cx - 2; x <= cx + 2; ++x) {
      for (int c = 0; c < 3; ++c) rgb[(y * kWidth + x) * 3 + c] = 255;
    }
  }
  return rgb;
}

TEST(LensEffectsTest, KeepsTheImageSize) {
  LensEffects lens(kWidth, kHeight, LensParams{});
  EXPECT_EQ(lens.width(), kWidth);
  EXPECT_EQ(lens.height(), kHeight);
  apply_checked(lens, uniform(kWidth, kHeight, 100));
}

TEST(LensEffectsTest, NoDistortionNoVignetteIsTheIdentity) {
  LensEffects lens(kWidth, kHeight, LensParams{.barrel_k1 = 0, .vignette = 0, .chromatic = 0});
  Image in(kWidth * kHeight * 3);
  std::mt19937 random(7);
  for (auto& value : in) value = static_cast<std::uint8_t>(random() & 0xff);
  const Image out = apply_checked(lens, in);
  for (size_t i = 0; i < in.size(); ++i) {
    ASSERT_LE(std::abs(out[i] - in[i]), 1) << "byte " << i;
  }
}

TEST(LensEffectsTest, VignetteDarkensTheCornersByItsFraction) {
  LensEffects lens(kWidth, kHeight, LensParams{.barrel_k1 = 0, .vignette = 0.65});
  const Image out = apply_checked(lens, uniform(kWidth, kHeight, 200));
  for (int c = 0; c < 3; ++c) {
    EXPECT_NEAR(at(out, kWidth / 2, kHeight / 2, c), 200, 1);
    // Corners lose 65%: 200 -> 70.
    EXPECT_NEAR(at(out, 0, 0, c), 70, 2);
    EXPECT_NEAR(at(out, kWidth - 1, kHeight - 1, c), 70, 2);
  }
  // Falls off monotonically from the centre towards the top-left.
  for (int i = 1; i <= kHeight / 2; ++i) {
    const int x = kWidth / 2 - i, y = kHeight / 2 - i;
    EXPECT_LE(at(out, x, y, 0), at(out, x + 1, y + 1, 0));
  }
}

TEST(LensEffectsTest, BarrelDistortionPullsContentTowardsTheCentre) {
  LensEffects lens(kWidth, kHeight, LensParams{.barrel_k1 = 0.25, .vignette = 0});
  const int x0 = 116, y0 = kHeight / 2;
  double x = 0, y = 0;
  centroid(apply_checked(lens, square_at(x0, y0)), 1, x, y);
  // At 0.66 of the half-diagonal from the centre, the square lands at about 0.61: 4 px in.
  EXPECT_LT(x, x0 - 3);
  EXPECT_GT(x, kWidth / 2 + 40);
  EXPECT_NEAR(y, y0, 0.6);
  // The centre itself does not move.
  centroid(apply_checked(lens, square_at(kWidth / 2, kHeight / 2)), 1, x, y);
  EXPECT_NEAR(x, kWidth / 2, 0.6);
  EXPECT_NEAR(y, kHeight / 2, 0.6);
}

TEST(LensEffectsTest, BarrelDistortionBlacksOutTheCornersItSamplesOutsideTheFrame) {
  LensEffects lens(kWidth, kHeight, LensParams{.barrel_k1 = 0.25, .vignette = 0});
  const Image out = apply_checked(lens, uniform(kWidth, kHeight, 200));
  EXPECT_EQ(at(out, 0, 0, 0), 0);
  EXPECT_EQ(at(out, kWidth / 2, kHeight / 2, 0), 200);
}

TEST(LensEffectsTest, ChromaticAberrationPullsRedInMoreThanBlue) {
  LensEffects lens(kWidth, kHeight, LensParams{.barrel_k1 = 0, .vignette = 0, .chromatic = 0.04});
  const Image out = apply_checked(lens, square_at(116, kHeight / 2));
  double red_x = 0, green_x = 0, blue_x = 0, y = 0;
  centroid(out, 0, red_x, y);
  centroid(out, 1, green_x, y);
  centroid(out, 2, blue_x, y);
  EXPECT_LT(red_x, green_x - 0.5);
  EXPECT_LT(green_x, blue_x - 0.5);
  EXPECT_NEAR(green_x, 116, 0.2);  // green is the reference channel
}

TEST(LensEffectsTest, RejectsBadArguments) {
  EXPECT_THROW(LensEffects(0, 10, LensParams{}), std::invalid_argument);
  EXPECT_THROW(LensEffects(10, 10, LensParams{.vignette = 1.5}), std::invalid_argument);
}

}  // namespace
}  // namespace surgym::render
