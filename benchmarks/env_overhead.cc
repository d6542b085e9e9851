// env-overhead: what the env layer costs on top of the physics (and rendering) it wraps.
// Baseline: a raw loop of mj_step (plus the raw render call for the pixel env) on the same
// model, with the same controls, interleaved round by round with the env loop.
#include <cstdio>
#include <vector>

#include "benchmarks/benchmarks.h"
#include "benchmarks/timing.h"
#include "envs/core/mujoco_model.h"
#include "envs/fixture/fixture_env.h"

namespace surgym::benchmarks {
namespace {

struct Row {
  std::string variant;
  double raw_steps_per_s, env_steps_per_s, ratio;
};

Row measure(const std::string& variant, const envs::fixture::FixtureConfig& config, int rounds,
            int steps_per_round) {
  const bool pixels = config.obs == "pixels";
  envs::fixture::FixtureEnv env(config);
  std::vector<std::byte> obs(env.spec().observation_space.byte_size());
  std::vector<double> info(env.spec().info_fields.size());
  env.reset(1, obs, info);

  auto raw_model = envs::load_model_string(envs::fixture::fixture_mjcf(config), "fixture.xml");
  auto raw_data = envs::make_data(raw_model.get());
  render::Renderer raw_renderer(raw_model.get(),
                                {config.image_size, config.image_size, config.cull_distance});
  const int camera = raw_renderer.camera_id("top");
  std::vector<std::uint8_t> raw_pixels(config.image_size * config.image_size * 3);

  // The same pseudo-random controls for both loops, generated before timing.
  common::Rng rng(3);
  std::vector<double> actions(2 * steps_per_round);
  for (double& a : actions) a = rng.uniform(-1, 1);

  auto raw_round = [&] {
    for (int t = 0; t < steps_per_round; ++t) {
      raw_data->ctrl[0] = actions[2 * t];
      raw_data->ctrl[1] = actions[2 * t + 1];
      for (int k = 0; k < config.frame_skip; ++k) mj_step(raw_model.get(), raw_data.get());
      if (pixels)
        raw_renderer.render(raw_data.get(), camera, config.image_size, config.image_size,
                            raw_pixels.data());
    }
  };
  auto env_round = [&] {
    for (int t = 0; t < steps_per_round; ++t) {
      env.step(std::span(actions).subspan(2 * t, 2), obs, info);
      if (env.episode_over()) env.reset(std::nullopt, obs, info);
    }
  };
  raw_round();  // warm-up: caches, GL contexts
  env_round();
  std::vector<double> ratios;
  double raw_total = 0, env_total = 0;
  for (int r = 0; r < rounds; ++r) {
    const double raw = seconds(raw_round), stepped = seconds(env_round);
    raw_total += raw;
    env_total += stepped;
    ratios.push_back(raw / stepped);
  }
  const double steps = static_cast<double>(rounds) * steps_per_round;
  return {variant, steps / raw_total, steps / env_total, median(ratios)};
}

}  // namespace

nlohmann::json run_env_overhead(const BenchOptions& options) {
  envs::fixture::FixtureConfig bare;
  bare.max_steps = 1'000'000;  // no time-limit resets inside the timed loop
  envs::fixture::FixtureConfig state = bare;
  state.num_balls = 8;
  envs::fixture::FixtureConfig pixels = state;
  pixels.obs = "pixels";
  pixels.image_size = 128;
  const int rounds = options.quick ? 3 : 30;

  // The bare arena is the harshest case: the least physics for the env layer to hide behind.
  const Row rows[] = {
      measure("Fixture-v0 state bare", bare, rounds, options.quick ? 200 : 20000),
      measure("Fixture-v0 state 8 balls", state, rounds, options.quick ? 200 : 4000),
      measure("Fixture-v0 pixels 128", pixels, rounds, options.quick ? 10 : 150)};
  std::printf("%-24s %14s %14s %8s\n", "env", "raw steps/s", "env steps/s", "ratio");
  nlohmann::json variants = nlohmann::json::array();
  for (const Row& r : rows) {
    std::printf("%-24s %14.0f %14.0f %8.3f\n", r.variant.c_str(), r.raw_steps_per_s,
                r.env_steps_per_s, r.ratio);
    variants.push_back({{"env", r.variant},
                        {"raw_steps_per_s", r.raw_steps_per_s},
                        {"env_steps_per_s", r.env_steps_per_s},
                        {"ratio", r.ratio}});
  }
  std::printf(
      "ratio = raw time / env time, median over %d interleaved rounds; target >= 0.95 "
      "for the non-rendering env\n",
      rounds);
  return {{"name", "env-overhead"},
          {"ratio", rows[0].ratio},
          {"target", 0.95},
          {"rounds", rounds},
          {"variants", variants}};
}

}  // namespace surgym::benchmarks
