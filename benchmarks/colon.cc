// colon: steps/s of ColonNav-v0 and ColonNavSafe-v0 on one core, with a per-step breakdown
// (physics, render, lumen detection, the rest of the env). Baseline: the same model's raw
// physics + tip render, driven the same way, timed in rounds interleaved with the env's.
#include <algorithm>
#include <cstdio>
#include <vector>

#include "benchmarks/benchmarks.h"
#include "benchmarks/timing.h"
#include "envs/colon/baselines.h"
#include "envs/colon/colon_generator.h"
#include "envs/colon/colon_nav_env.h"
#include "envs/colon/colon_nav_safe_env.h"

namespace surgym::benchmarks {
namespace {

struct ColonRow {
  std::string env;
  double steps_per_s, ratio, physics_ms, render_ms, detect_ms, rest_ms;
};

template <class EnvT, class Config>
ColonRow measure(const std::string& id, Config config, int rounds, int steps) {
  config.start_noise = 0;  // every round starts from the same state, the raw twin's too
  EnvT env(config);
  std::vector<std::byte> obs(env.spec().observation_space.byte_size());
  std::vector<double> info(env.spec().info_fields.size()), action(env.spec().action_space.size());

  // The raw twin: the same model file, timestep and camera, replaying the env's drive target
  // step by step, so it renders the same views and simulates the same contacts.
  envs::colon::ColonPhysics raw(env.physics().path());
  raw.set_timestep(config.control_dt / config.substeps);
  envs::colon::TipCamera camera(raw.model(), config.image_size, config.image_size, config.lens,
                                config.cull_distance);
  envs::colon::LumenDetector detector(config.image_size, config.image_size);
  std::vector<std::uint8_t> rgb(static_cast<std::size_t>(config.image_size) * config.image_size *
                                3);
  const int mocap =
      raw.model()->body_mocapid[mj_name2id(raw.model(), mjOBJ_BODY, "capsule_target")];
  std::vector<double> targets(7 * static_cast<std::size_t>(steps));
  const double no_angles[3] = {0, 0, 0};

  auto env_round = [&] {
    env.reset(1, obs, info);
    const mjData* d = env.physics().data();
    for (int t = 0; t < steps; ++t) {
      env.encode(envs::colon::centerline_oracle(env, {}), action);
      env.step(action, obs, info);
      if (env.episode_over()) env.reset(std::nullopt, obs, info);
      std::copy_n(d->mocap_pos + 3 * mocap, 3, targets.begin() + 7 * t);
      std::copy_n(d->mocap_quat + 4 * mocap, 4, targets.begin() + 7 * t + 3);
    }
  };
  double physics_s = 0, render_s = 0, detect_s = 0;
  auto raw_round = [&] {
    raw.reset(envs::colon::kCapsuleStartS, no_angles);
    mjData* d = raw.data();
    for (int t = 0; t < steps; ++t) {
      physics_s += seconds([&] {
        std::copy_n(targets.begin() + 7 * t, 3, d->mocap_pos + 3 * mocap);
        std::copy_n(targets.begin() + 7 * t + 3, 4, d->mocap_quat + 4 * mocap);
        for (int k = 0; k < config.substeps; ++k) mj_step(raw.model(), d);
        mj_kinematics(raw.model(), d);
      });
      render_s += seconds([&] { camera.capture(d, rgb.data()); });
      detect_s += seconds([&] { detector.detect(rgb.data()); });
    }
  };
  env_round();  // warm-up, and the first targets to replay
  raw_round();
  physics_s = render_s = detect_s = 0;
  double env_total = 0;
  std::vector<double> ratios;
  for (int r = 0; r < rounds; ++r) {
    const double env_time = seconds(env_round);
    const double p0 = physics_s, r0 = render_s;
    raw_round();
    // Raw = physics + render of the same states (detection is part of the env's work).
    ratios.push_back((physics_s - p0 + render_s - r0) / env_time);
    env_total += env_time;
  }
  const double n = static_cast<double>(rounds) * steps;
  const double env_ms = 1e3 * env_total / n;
  const double physics_ms = 1e3 * physics_s / n, render_ms = 1e3 * render_s / n,
               detect_ms = 1e3 * detect_s / n;
  return {id,
          n / env_total,
          median(ratios),
          physics_ms,
          render_ms,
          detect_ms,
          env_ms - physics_ms - render_ms - detect_ms};
}

}  // namespace

nlohmann::json run_colon(const BenchOptions& options) {
  const int rounds = options.quick ? 2 : 10, steps = options.quick ? 10 : 200;
  const ColonRow rows[] = {
      measure<envs::colon::ColonNavEnv>("ColonNav-v0", envs::colon::ColonNavConfig{}, rounds,
                                        steps),
      measure<envs::colon::ColonNavSafeEnv>("ColonNavSafe-v0", envs::colon::ColonNavSafeConfig{},
                                            rounds, steps)};
  std::printf("%-18s %10s %8s %10s %10s %10s %10s\n", "env", "steps/s", "ratio", "physics ms",
              "render ms", "detect ms", "rest ms");
  nlohmann::json table = nlohmann::json::array();
  for (const auto& r : rows) {
    std::printf("%-18s %10.0f %8.3f %10.3f %10.3f %10.3f %10.3f\n", r.env.c_str(), r.steps_per_s,
                r.ratio, r.physics_ms, r.render_ms, r.detect_ms, r.rest_ms);
    table.push_back({{"name", r.env},
                     {"steps_per_s", r.steps_per_s},
                     {"ratio", r.ratio},
                     {"physics_ms", r.physics_ms},
                     {"render_ms", r.render_ms},
                     {"detect_ms", r.detect_ms},
                     {"rest_ms", r.rest_ms}});
  }
  std::printf(
      "one core, colon C0, oracle steering; ratio = raw (physics + render) / env time; "
      "targets: ColonNav-v0 >= 300 steps/s, ColonNavSafe-v0 >= 500, ratio >= 0.90\n");
  return {{"name", "colon"}, {"ratio", std::min(rows[0].ratio, rows[1].ratio)}, {"rows", table}};
}

}  // namespace surgym::benchmarks
