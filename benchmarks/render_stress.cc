// Stress test for concurrent rendering: T threads, each drawing the tip camera of two colon
// models (as two envs on one VectorEnv worker do) at random poses along the centerline. It
// exists to measure how often the GL driver crashes (see the README's Rendering section):
// it prints progress and exits 0 when every frame was drawn.
//
//   build/bin/render_stress [FRAMES_PER_THREAD=500000] [THREADS=2] [COLON=S0]
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>
#include <thread>
#include <vector>

#include "common/rng.h"
#include "envs/colon/colon_physics.h"
#include "envs/render/renderer.h"

namespace {

using surgym::envs::colon::ColonPhysics;

void draw(int thread, long frames, const std::string& colon) {
  constexpr int kModels = 2, kSize = 64;
  std::vector<std::unique_ptr<ColonPhysics>> physics;
  std::vector<std::unique_ptr<surgym::render::Renderer>> renderers;
  for (int i = 0; i < kModels; ++i) {
    physics.push_back(
        std::make_unique<ColonPhysics>(surgym::envs::colon::resolve_colon_model(colon)));
    renderers.push_back(std::make_unique<surgym::render::Renderer>(
        physics.back()->model(), surgym::render::RenderSettings{kSize, kSize, 0.2}));
  }
  const int camera = renderers[0]->camera_id("tip");
  surgym::common::Rng rng(static_cast<std::uint64_t>(thread) + 1);
  std::vector<std::uint8_t> rgb(kSize * kSize * 3);
  for (long f = 0; f < frames; ++f) {
    const int i = static_cast<int>(f % kModels);
    ColonPhysics& p = *physics[i];
    const double angles[3] = {rng.uniform(-0.6, 0.6), rng.uniform(-0.6, 0.6), 0};
    p.reset(rng.uniform(0, p.centerline().length()), angles);
    renderers[i]->render(p.data(), camera, kSize, kSize, rgb.data());
    if (thread == 0 && (f + 1) % 50000 == 0)
      std::printf("thread 0: %ld frames\n", f + 1), std::fflush(stdout);
  }
}

}  // namespace

int main(int argc, char** argv) {
  const long frames = argc > 1 ? std::atol(argv[1]) : 500000;
  const int threads = argc > 2 ? std::atoi(argv[2]) : 2;
  const std::string colon = argc > 3 ? argv[3] : "S0";
  if (frames < 1 || threads < 1) {
    std::fprintf(stderr, "usage: render_stress [FRAMES_PER_THREAD >= 1] [THREADS >= 1] [COLON]\n");
    return 2;
  }
  std::vector<std::string> errors(threads);
  std::vector<std::thread> workers;
  for (int t = 0; t < threads; ++t)
    workers.emplace_back([&, t] {
      try {
        draw(t, frames, colon);
      } catch (const std::exception& e) {
        errors[t] = e.what();
      }
    });
  for (auto& w : workers) w.join();
  for (const auto& e : errors)
    if (!e.empty()) {
      std::fprintf(stderr, "render_stress: error: %s\n", e.c_str());
      return 1;
    }
  std::printf("render_stress: %ld frames on %d threads, no crash\n", frames * threads, threads);
  return 0;
}
