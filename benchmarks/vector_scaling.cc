// vector-scaling: VectorEnv throughput with 2 worker threads vs 1 on a physics-heavy model.
// Both vectors exist side by side and are timed in alternating rounds.
#include <cstdio>
#include <thread>
#include <vector>

#include "benchmarks/benchmarks.h"
#include "benchmarks/timing.h"
#include "envs/core/vector_env.h"
#include "envs/fixture/fixture_env.h"

namespace surgym::benchmarks {

nlohmann::json run_vector_scaling(const BenchOptions& options) {
  envs::Registry registry;
  envs::fixture::register_fixture_env(registry);
  const common::KeyValues args = {{"num_balls", "60"}, {"max_steps", "500"}};
  const auto factory = registry.factory("Fixture-v0", args);
  const int num_envs = 8;
  envs::VectorEnv one(factory, num_envs, 1), two(factory, num_envs, 2);
  one.reset(0);
  two.reset(0);

  const int steps = options.quick ? 5 : 100, rounds = options.quick ? 2 : 15;
  common::Rng rng(1);
  std::vector<double> actions(2 * num_envs * steps);
  for (double& a : actions) a = rng.uniform(-1, 1);
  auto round = [&](envs::VectorEnv& vec) {
    for (int t = 0; t < steps; ++t)
      vec.step(std::span(actions).subspan(2 * num_envs * t, 2 * num_envs));
  };
  round(one);
  round(two);
  std::vector<double> ratios;
  double t1 = 0, t2 = 0;
  for (int r = 0; r < rounds; ++r) {
    const double a = seconds([&] { round(one); }), b = seconds([&] { round(two); });
    t1 += a;
    t2 += b;
    ratios.push_back(a / b);
  }
  const double env_steps = static_cast<double>(rounds) * steps * num_envs;
  const double ratio = median(ratios);
  std::printf("%-8s %-8s %14s\n", "envs", "threads", "env steps/s");
  std::printf("%-8d %-8d %14.0f\n", num_envs, 1, env_steps / t1);
  std::printf("%-8d %-8d %14.0f\n", num_envs, 2, env_steps / t2);
  std::printf(
      "ratio T2/T1 = %.3f (median of %d interleaved rounds; %u hardware threads; "
      "target >= 1.8 on 2 cores)\n",
      ratio, rounds, std::thread::hardware_concurrency());
  return {{"name", "vector-scaling"},
          {"ratio", ratio},
          {"target", 1.8},
          {"env", "Fixture-v0"},
          {"env_args", args},
          {"num_envs", num_envs},
          {"steps_per_s_t1", env_steps / t1},
          {"steps_per_s_t2", env_steps / t2},
          {"hardware_threads", std::thread::hardware_concurrency()}};
}

}  // namespace surgym::benchmarks
