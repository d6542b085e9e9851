#include "envs/render/renderer.h"

#include <gtest/gtest.h>
#include <mujoco/mujoco.h>

#include <cstdint>
#include <cstring>
#include <memory>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "envs/core/mujoco_model.h"
#include "envs/render/render_error.h"

namespace surgym::render {
namespace {

// A red box 1 m in front of camera "front", a blue ball far away to its left, a floor, and
// camera "away" at the same spot looking the other way (at the empty floor and sky).
constexpr char kSceneXml[] = R"(
<mujoco>
  <worldbody>
    <light pos="0 0 4" dir="0 0 -1" directional="true"/>
    <geom name="floor" type="plane" size="20 20 2" rgba="0.4 0.4 0.4 1"/>
    <body name="box" pos="0 1 0.5">
      <freejoint/>
      <geom type="box" size="0.2 0.2 0.2" rgba="1 0 0 1"/>
    </body>
    <geom name="far_ball" type="sphere" pos="-2 6 0.5" size="0.4" rgba="0 0 1 1"/>
    <camera name="front" pos="0 0 0.5" xyaxes="1 0 0 0 0 1"/>
    <camera name="away" pos="0 0 0.5" xyaxes="-1 0 0 0 0 1"/>
  </worldbody>
</mujoco>
)";

constexpr int kSize = 64;

using envs::DataPtr;
using envs::ModelPtr;

DataPtr make_data(const mjModel* model) {
  DataPtr data = envs::make_data(model);
  mj_forward(model, data.get());
  return data;
}

using Image = std::vector<std::uint8_t>;

Image render(Renderer& renderer, mjData* data, int camera_id) {
  Image rgb(kSize * kSize * 3);
  renderer.render(data, camera_id, kSize, kSize, rgb.data());
  return rgb;
}

const std::uint8_t* pixel(const Image& rgb, int x, int y) { return &rgb[(y * kSize + x) * 3]; }

int differing_pixels(const Image& a, const Image& b) {
  int count = 0;
  for (int i = 0; i < kSize * kSize; ++i) {
    count += std::memcmp(&a[i * 3], &b[i * 3], 3) != 0;
  }
  return count;
}

class RendererTest : public ::testing::Test {
 protected:
  void SetUp() override {
    model_ = envs::load_model_string(kSceneXml, "scene.xml");
    data_ = make_data(model_.get());
  }
  RenderSettings settings() const {
    RenderSettings settings;
    settings.max_width = kSize;
    settings.max_height = kSize;
    return settings;
  }

  ModelPtr model_;
  DataPtr data_;
};

TEST_F(RendererTest, FrontCameraSeesTheRedBoxInTheCentre) {
  Renderer renderer(model_.get(), settings());
  const Image rgb = render(renderer, data_.get(), renderer.camera_id("front"));
  int lit = 0;
  for (std::uint8_t value : rgb) lit += value > 30;
  EXPECT_GT(lit, kSize * kSize / 2);
  const std::uint8_t* centre = pixel(rgb, kSize / 2, kSize / 2);
  EXPECT_GT(centre[0], 120);
  EXPECT_LT(centre[1], centre[0] / 2);
  EXPECT_LT(centre[2], centre[0] / 2);
}

TEST_F(RendererTest, RendersTheTopRowFirst) {
  // The camera is level, so the sky is above the horizon and the floor below.
  Renderer renderer(model_.get(), settings());
  const Image rgb = render(renderer, data_.get(), renderer.camera_id("away"));
  const std::uint8_t* top = pixel(rgb, kSize / 2, 1);
  const std::uint8_t* bottom = pixel(rgb, kSize / 2, kSize - 2);
  EXPECT_NE(std::memcmp(top, bottom, 3), 0);
  // MuJoCo's default sky is black and the floor is lit grey.
  EXPECT_LT(top[0] + top[1] + top[2], bottom[0] + bottom[1] + bottom[2]);
}

TEST_F(RendererTest, CameraLookingAwayGivesADifferentImage) {
  Renderer renderer(model_.get(), settings());
  const Image front = render(renderer, data_.get(), renderer.camera_id("front"));
  const Image away = render(renderer, data_.get(), renderer.camera_id("away"));
  EXPECT_GT(differing_pixels(front, away), kSize * kSize / 4);
  const std::uint8_t* centre = pixel(away, kSize / 2, kSize / 2);
  EXPECT_FALSE(centre[0] > 120 && centre[1] < 60 && centre[2] < 60) << "box seen behind";
}

TEST_F(RendererTest, RenderingIsRepeatableAndFollowsTheState) {
  Renderer renderer(model_.get(), settings());
  const int front = renderer.camera_id("front");
  const Image first = render(renderer, data_.get(), front);
  EXPECT_EQ(render(renderer, data_.get(), front), first);
  // Move the box (free joint: qpos = x y z quaternion) out of the view.
  data_->qpos[0] = 5;
  mj_forward(model_.get(), data_.get());
  EXPECT_GT(differing_pixels(render(renderer, data_.get(), front), first), kSize * kSize / 20);
}

TEST_F(RendererTest, FreeCameraAndCameraStructRender) {
  Renderer renderer(model_.get(), settings());
  const Image free_view = render(renderer, data_.get(), -1);
  int lit = 0;
  for (std::uint8_t value : free_view) lit += value > 30;
  EXPECT_GT(lit, 100);

  mjvCamera fixed;
  mjv_defaultCamera(&fixed);
  fixed.type = mjCAMERA_FIXED;
  fixed.fixedcamid = renderer.camera_id("front");
  Image from_struct(kSize * kSize * 3);
  renderer.render(data_.get(), fixed, kSize, kSize, from_struct.data());
  EXPECT_EQ(from_struct, render(renderer, data_.get(), fixed.fixedcamid));
}

TEST_F(RendererTest, SmallerFramesThanTheMaximum) {
  Renderer renderer(model_.get(), settings());
  std::vector<std::uint8_t> rgb(32 * 16 * 3 + 1, 7);
  renderer.render(data_.get(), renderer.camera_id("front"), 32, 16, rgb.data());
  EXPECT_EQ(rgb.back(), 7) << "wrote past width x height x 3";
  const std::uint8_t* centre = &rgb[(8 * 32 + 16) * 3];
  EXPECT_GT(centre[0], 120);
  EXPECT_LT(centre[1], centre[0] / 2);
}

TEST_F(RendererTest, CullingDropsFarGeomsAndTheirPixels) {
  Renderer renderer(model_.get(), settings());
  const int front = renderer.camera_id("front");
  const Image full = render(renderer, data_.get(), front);
  EXPECT_EQ(renderer.last_geom_count(), 3);  // floor, box, ball

  renderer.set_cull_distance(3);
  const Image culled = render(renderer, data_.get(), front);
  EXPECT_EQ(renderer.last_geom_count(), 2);  // the ball is 6.3 m away; the floor is a plane
  EXPECT_GT(differing_pixels(full, culled), 5);
  // The ball was the only blue thing in view.
  auto blue_pixels = [](const Image& rgb) {
    int count = 0;
    for (int i = 0; i < kSize * kSize; ++i) {
      count += rgb[i * 3 + 2] > 2 * rgb[i * 3] + 20 && rgb[i * 3 + 2] > 2 * rgb[i * 3 + 1] + 20;
    }
    return count;
  };
  EXPECT_GT(blue_pixels(full), 5);
  EXPECT_EQ(blue_pixels(culled), 0);

  renderer.set_cull_distance(100);
  EXPECT_EQ(render(renderer, data_.get(), front), full);
  EXPECT_EQ(renderer.last_geom_count(), 3);
}

TEST_F(RendererTest, RenderersSharingAThreadKeepTheirOwnBuffers) {
  // Both use this thread's context; each frame must go to the renderer's own framebuffer
  // (drawing into the other's would leave a stale image in its own).
  Renderer a(model_.get(), settings());
  const Image front = render(a, data_.get(), a.camera_id("front"));
  RenderSettings small = settings();
  small.max_width = small.max_height = 32;
  Renderer b(model_.get(), small);
  std::vector<std::uint8_t> other(32 * 32 * 3);
  b.render(data_.get(), b.camera_id("front"), 32, 32, other.data());
  const Image away = render(a, data_.get(), a.camera_id("away"));
  EXPECT_GT(differing_pixels(away, front), kSize * kSize / 4);
  b.render(data_.get(), b.camera_id("away"), 32, 32, other.data());
  EXPECT_EQ(render(a, data_.get(), a.camera_id("front")), front);
  const std::uint8_t* centre = &other[(16 * 32 + 16) * 3];
  EXPECT_FALSE(centre[0] > 120 && centre[1] < 60) << "b shows the box behind the camera";
}

TEST_F(RendererTest, TwoThreadsRenderIdenticalFrames) {
  // Two renderers of one model, each with its own data in the same state.
  DataPtr other = make_data(model_.get());
  Image frames[2];
  std::string errors[2];
  auto work = [&](int i, mjData* data) {
    try {
      Renderer renderer(model_.get(), settings());
      for (int repeat = 0; repeat < 5; ++repeat) frames[i] = render(renderer, data, 0);
    } catch (const std::exception& e) {
      errors[i] = e.what();
    }
  };
  std::thread a(work, 0, data_.get()), b(work, 1, other.get());
  a.join();
  b.join();
  EXPECT_EQ(errors[0], "");
  EXPECT_EQ(errors[1], "");
  ASSERT_EQ(frames[0].size(), kSize * kSize * 3u);
  EXPECT_EQ(frames[0], frames[1]);
}

TEST_F(RendererTest, UnknownCameraNameListsTheModelsCameras) {
  Renderer renderer(model_.get(), settings());
  EXPECT_EQ(renderer.camera_id("away"), 1);
  try {
    renderer.camera_id("side");
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()), "unknown camera 'side'; the model has: front, away");
  }
}

TEST_F(RendererTest, CameraIdOutOfRangeThrows) {
  Renderer renderer(model_.get(), settings());
  Image rgb(kSize * kSize * 3);
  EXPECT_THROW(renderer.render(data_.get(), 2, kSize, kSize, rgb.data()), std::invalid_argument);
  EXPECT_THROW(renderer.render(data_.get(), -2, kSize, kSize, rgb.data()), std::invalid_argument);
}

TEST_F(RendererTest, RenderingFromAnotherThreadThrows) {
  Renderer renderer(model_.get(), settings());
  render(renderer, data_.get(), 0);
  std::string error;
  std::thread other([&] {
    Image rgb(kSize * kSize * 3);
    try {
      renderer.render(data_.get(), 0, kSize, kSize, rgb.data());
    } catch (const RenderError& e) {
      error = e.what();
    }
  });
  other.join();
  EXPECT_NE(error.find("thread"), std::string::npos) << error;
  // The owner thread still renders.
  EXPECT_NO_THROW(render(renderer, data_.get(), 0));
}

TEST_F(RendererTest, OversizeFrameThrowsNamingTheSizes) {
  Renderer renderer(model_.get(), settings());
  Image rgb((kSize + 1) * kSize * 3);
  try {
    renderer.render(data_.get(), 0, kSize + 1, kSize, rgb.data());
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("65x64"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("64x64"), std::string::npos) << e.what();
  }
  EXPECT_THROW(renderer.render(data_.get(), 0, kSize, 0, rgb.data()), std::invalid_argument);
}

TEST_F(RendererTest, RaisesTheModelsOffscreenBuffer) {
  RenderSettings large = settings();
  large.max_width = 1000;
  large.max_height = 900;
  Renderer renderer(model_.get(), large);
  EXPECT_GE(model_->vis.global.offwidth, 1000);
  EXPECT_GE(model_->vis.global.offheight, 900);
  std::vector<std::uint8_t> rgb(1000 * 900 * 3);
  ASSERT_NO_THROW(renderer.render(data_.get(), 0, 1000, 900, rgb.data()));
  const std::uint8_t* centre = &rgb[(450 * 1000 + 500) * 3];
  EXPECT_GT(centre[0], 120);
  EXPECT_LT(centre[1], centre[0] / 2);
}

TEST_F(RendererTest, MultisamplesSetTheModelsOffscreenSamples) {
  RenderSettings four = settings();
  four.multisamples = 4;
  Renderer renderer(model_.get(), four);
  EXPECT_EQ(model_->vis.quality.offsamples, 4);
  const Image rgb = render(renderer, data_.get(), renderer.camera_id("front"));
  EXPECT_GT(pixel(rgb, kSize / 2, kSize / 2)[0], 120);
  RenderSettings bad = settings();
  bad.multisamples = 17;
  EXPECT_THROW(Renderer(model_.get(), bad), std::invalid_argument);
}

}  // namespace
}  // namespace surgym::render
