// panda: PandaPickAndPlace-v0 steps/s on one core without rendering, against the raw physics of
// the same states: the env's episodes (the scripted pick and place, replayed from recorded
// actions) and a bare mj_step loop on the same model that starts each episode from the env's
// reset state and replays the env's joint and finger controls, interleaved round by round. The
// difference is what the env adds per step: the IK, the observation, the bookkeeping.
#include <algorithm>
#include <cstdio>
#include <cstring>
#include <vector>

#include "benchmarks/benchmarks.h"
#include "benchmarks/recorded_actions.h"
#include "benchmarks/timing.h"
#include "envs/panda/panda_env.h"
#include "envs/panda/policies.h"

namespace surgym::benchmarks {
namespace {

// The state an episode starts from, as the raw loop needs it.
struct StartState {
  std::vector<double> qpos, qvel, act, ctrl, mocap_pos, mocap_quat, warmstart;
};

StartState capture(const mjModel* m, const mjData* d) {
  auto copy = [](const double* p, int n) { return std::vector<double>(p, p + n); };
  return {copy(d->qpos, m->nq),
          copy(d->qvel, m->nv),
          copy(d->act, m->na),
          copy(d->ctrl, m->nu),
          copy(d->mocap_pos, 3 * m->nmocap),
          copy(d->mocap_quat, 4 * m->nmocap),
          copy(d->qacc_warmstart, m->nv)};
}

void restore(const mjModel* m, mjData* d, const StartState& s) {
  mj_resetData(m, d);
  std::copy(s.qpos.begin(), s.qpos.end(), d->qpos);
  std::copy(s.qvel.begin(), s.qvel.end(), d->qvel);
  std::copy(s.act.begin(), s.act.end(), d->act);
  std::copy(s.ctrl.begin(), s.ctrl.end(), d->ctrl);
  std::copy(s.mocap_pos.begin(), s.mocap_pos.end(), d->mocap_pos);
  std::copy(s.mocap_quat.begin(), s.mocap_quat.end(), d->mocap_quat);
  std::copy(s.warmstart.begin(), s.warmstart.end(), d->qacc_warmstart);
  mj_forward(m, d);
}

}  // namespace

nlohmann::json run_panda(const BenchOptions& options) {
  const int rounds = options.quick ? 2 : 10, episodes = options.quick ? 2 : 20;
  envs::panda::PandaPickAndPlaceEnv env{envs::panda::PandaPickAndPlaceConfig{}};
  const int frame_skip = env.config().frame_skip;
  std::vector<std::byte> obs(env.spec().observation_space.byte_size());
  std::vector<double> info(env.spec().info_fields.size());
  const mjModel* m = env.arm().model();
  const mjData* d = env.arm().data();
  const int nu = m->nu, robot_dofs = m->nv - 6;  // the object's free joint is the last

  // The episodes' actions (the scripted pick and place), recorded before any timing.
  const auto policy = envs::panda::make_scripted_policy(env, 0);
  const auto actions = record_actions(env, *policy, episodes);

  // The env's rounds record what the raw loop replays: each episode's start and the controls.
  std::vector<StartState> starts(episodes);
  std::vector<std::vector<double>> controls(episodes);
  for (int e = 0; e < episodes; ++e) controls[e].resize(actions[e].size() / 4 * nu);
  long steps = 0;
  for (const auto& a : actions) steps += static_cast<long>(a.size() / 4);
  auto env_round = [&](bool record) {
    for (int e = 0; e < episodes; ++e) {
      env.reset(static_cast<std::uint64_t>(e), obs, info);
      if (record) starts[e] = capture(m, d);
      const std::size_t n = actions[e].size() / 4;
      for (std::size_t t = 0; t < n; ++t) {
        env.step(std::span(actions[e]).subspan(4 * t, 4), obs, info);
        if (record) std::copy_n(d->ctrl, nu, controls[e].begin() + t * nu);
      }
    }
  };
  envs::panda::PandaArm raw_arm("block");
  const mjModel* rm = raw_arm.model();
  mjData* rd = raw_arm.data();
  double physics_s = 0;
  auto raw_round = [&] {
    for (int e = 0; e < episodes; ++e) {
      restore(rm, rd, starts[e]);
      const std::size_t n = controls[e].size() / nu;
      physics_s += seconds([&] {
        for (std::size_t t = 0; t < n; ++t) {
          std::copy_n(controls[e].begin() + t * nu, nu, rd->ctrl);
          // The env's physics step: gravity compensation of the robot's joints, then mj_step.
          for (int k = 0; k < frame_skip; ++k) {
            std::memcpy(rd->qfrc_applied, rd->qfrc_bias, sizeof(double) * robot_dofs);
            mj_step(rm, rd);
          }
        }
      });
    }
  };
  env_round(true);  // warm-up, and the starts and controls to replay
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
  std::printf("%-22s %10s %10s %12s %10s %8s\n", "env", "steps/s", "raw st/s", "physics ms",
              "rest ms", "ratio");
  std::printf("%-22s %10.0f %10.0f %12.4f %10.4f %8.3f\n", "PandaPickAndPlace-v0", steps_per_s,
              n / physics_s, physics_ms, env_ms - physics_ms, ratio);
  std::printf(
      "one core, no rendering, %d episodes of the scripted pick and place (%ld steps) per round; "
      "ratio = raw mj_step time / env time (resets included); targets: ratio >= 0.9, >= 2,000 "
      "steps/s\n",
      episodes, steps);
  return {{"name", "panda"},
          {"ratio", ratio},
          {"steps_per_s", steps_per_s},
          {"raw_steps_per_s", n / physics_s},
          {"physics_ms", physics_ms},
          {"rest_ms", env_ms - physics_ms},
          {"steps_per_round", steps}};
}

}  // namespace surgym::benchmarks
