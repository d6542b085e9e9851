// tissue: TissueRetract-v0 steps/s on one core without rendering, against the raw physics of the
// same states: the env's episodes (the scripted expert's, replayed from recorded actions) and a
// bare mj_step loop on the same scene that starts each episode from the settled state and
// replays the env's mocap poses (the PSM, the grasp anchor) and grasps, interleaved round by
// round. The difference is what the env adds per step: the IK, the grasp test, the observation,
// the bookkeeping and the episode's final tumour-exposure render. Then the TE render + mask alone.
#include <algorithm>
#include <cstdio>
#include <vector>

#include "benchmarks/benchmarks.h"
#include "benchmarks/recorded_actions.h"
#include "benchmarks/timing.h"
#include "envs/tissue/policies.h"
#include "envs/tissue/tissue_env.h"

namespace surgym::benchmarks {

nlohmann::json run_tissue(const BenchOptions& options) {
  const int rounds = options.quick ? 2 : 10, episodes = options.quick ? 2 : 10;
  const envs::tissue::TissueRetractConfig config;
  envs::tissue::TissueRetractEnv env(config);
  std::vector<std::byte> obs(env.spec().observation_space.byte_size());
  std::vector<double> info(env.spec().info_fields.size());
  const mjModel* m = env.sim().model();
  const mjData* d = env.sim().data();

  // The episodes' actions (the expert's), recorded before any timing.
  const auto policy = envs::tissue::make_expert_policy(env, 0);
  const auto actions = record_actions(env, *policy, episodes);
  long steps = 0;
  for (const auto& a : actions) steps += static_cast<long>(a.size() / 4);

  // What the raw loop replays per step: the mocap poses and the active grasp (-1: none), with
  // its anchor.
  struct Frame {
    std::vector<double> mocap;
    int grasp = -1;
    double anchor[6] = {};
  };
  std::vector<std::vector<Frame>> frames(episodes);
  auto env_round = [&](bool record) {
    for (int e = 0; e < episodes; ++e) {
      env.reset(static_cast<std::uint64_t>(e), obs, info);
      const std::size_t n = actions[e].size() / 4;
      for (std::size_t t = 0; t < n; ++t) {
        env.step(std::span(actions[e]).subspan(4 * t, 4), obs, info);
        if (!record) continue;
        Frame f;
        f.mocap.assign(d->mocap_pos, d->mocap_pos + 3 * m->nmocap);
        f.mocap.insert(f.mocap.end(), d->mocap_quat, d->mocap_quat + 4 * m->nmocap);
        for (int q = 0; q < m->neq; ++q)
          if (m->eq_active[q]) {
            f.grasp = q;
            std::copy_n(m->eq_data + mjNEQDATA * q, 6, f.anchor);
          }
        frames[e].push_back(std::move(f));
      }
    }
  };
  envs::tissue::TissueSim raw(envs::tissue::SceneConfig{config, false});
  mjModel* rm = raw.model();
  mjData* rd = raw.data();
  double physics_s = 0;
  auto raw_round = [&] {
    for (int e = 0; e < episodes; ++e) {
      raw.reset();
      physics_s += seconds([&] {
        int active = -1;
        for (const Frame& f : frames[e]) {
          std::copy_n(f.mocap.begin(), 3 * rm->nmocap, rd->mocap_pos);
          std::copy_n(f.mocap.begin() + 3 * rm->nmocap, 4 * rm->nmocap, rd->mocap_quat);
          if (f.grasp != active) {
            if (active >= 0) rm->eq_active[active] = 0;
            if (f.grasp >= 0) {
              rm->eq_active[f.grasp] = 1;
              std::copy_n(f.anchor, 6, rm->eq_data + mjNEQDATA * f.grasp);
            }
            active = f.grasp;
          }
          for (int k = 0; k < config.frame_skip; ++k) mj_step(rm, rd);
        }
        if (active >= 0) rm->eq_active[active] = 0;
      });
    }
  };
  env_round(true);  // warm-up, and the frames to replay
  raw_round();
  physics_s = 0;
  double env_total = 0;
  std::vector<double> ratios;
  for (int r = 0; r < rounds; ++r) {
    const double env_time = seconds([&] { env_round(false); });
    const double p0 = physics_s;
    raw_round();
    ratios.push_back((physics_s - p0) / env_time);
    env_total += env_time;
  }
  const double n = static_cast<double>(rounds) * static_cast<double>(steps);
  const double env_ms = 1e3 * env_total / n, physics_ms = 1e3 * physics_s / n;
  const double ratio = median(ratios), steps_per_s = n / env_total;

  // The TE render + mask at the default size, on the settled state.
  env.reset(0, obs, info);
  env.tumour_exposure();  // the reference render and the GL context
  const int renders = options.quick ? 5 : 100;
  std::vector<double> te_ms;
  for (int k = 0; k < renders; ++k) te_ms.push_back(1e3 * seconds([&] { env.tumour_exposure(); }));
  const double te = median(te_ms);

  std::printf("%-18s %10s %10s %12s %10s %8s %10s\n", "env", "steps/s", "raw st/s", "physics ms",
              "rest ms", "ratio", "TE ms");
  std::printf("%-18s %10.0f %10.0f %12.4f %10.4f %8.3f %10.3f\n", "TissueRetract-v0", steps_per_s,
              n / physics_s, physics_ms, env_ms - physics_ms, ratio, te);
  std::printf(
      "one core, no rendering but each episode's final TE, %d episodes of the expert (%ld steps) "
      "per round; ratio = raw mj_step time / env time (resets included); TE: the median of %d "
      "renders + masks at %d px; targets: >= 500 steps/s, ratio >= 0.9, TE <= 5 ms\n",
      episodes, steps, renders, config.te_size);
  return {{"name", "tissue"},
          {"ratio", ratio},
          {"steps_per_s", steps_per_s},
          {"raw_steps_per_s", n / physics_s},
          {"physics_ms", physics_ms},
          {"rest_ms", env_ms - physics_ms},
          {"te_ms", te},
          {"te_size", config.te_size},
          {"steps_per_round", steps}};
}

}  // namespace surgym::benchmarks
