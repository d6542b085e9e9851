// oct: OctScan-v0's parts on one core. One 256-A-line B-scan from a probe beside the polyp, by
// the scanner's culled ray casting against its baseline, one mj_ray per A-line over all tissue
// geoms, interleaved round by round (ratio = mj_ray time / culled time); the B-scan's analysis;
// one hierarchical-QP-sized solve; and the env's steps/s with the camera at 128 px under the HQP
// controller.
#include <cstdio>
#include <vector>

#include "benchmarks/benchmarks.h"
#include "benchmarks/timing.h"
#include "envs/oct/oct_env.h"
#include "envs/oct/policies.h"
#include "envs/oct/qp_bench.h"

namespace surgym::benchmarks {

nlohmann::json run_oct(const BenchOptions& options) {
  using namespace envs::oct;
  const int rounds = options.quick ? 2 : 10, scans = options.quick ? 5 : 100;
  const int steps = options.quick ? 100 : 2400;
  OctScanConfig config;
  config.max_steps = steps + 10;
  OctScanEnv env(config);
  std::vector<std::byte> obs(env.spec().observation_space.byte_size());
  std::vector<double> info(env.spec().info_fields.size());
  std::vector<double> action(kDofs);

  // The env's steps/s under the controller (seed 0: its probe reaches the polyp by ~2,400).
  env.reset(0, obs, info);
  auto hqp = make_hqp_policy(env, 0);
  hqp->reset(0);
  const double env_s = seconds([&] {
    for (int t = 0; t < steps; ++t) {
      hqp->act_one(obs, action);
      env.step(action, obs, info);
    }
  });
  const double steps_per_s = steps / env_s;

  // B-scans of the polyp from beside it: the probe 2.5 mm off the wall at the polyp's arc length
  // and angle, along the lumen; culled ray casts against mj_ray.
  BScan scan = env.scanner().make_bscan();
  const SectionSpec& section = env.scene().spec();
  const PolypSpec& polyp = env.scene().polyp();
  const auto wall = wall_point(section, polyp.s, polyp.angle);
  const auto normal = wall_normal(section, polyp.s, polyp.angle);
  double along[9];
  mju_quat2Mat(along, section_frame(section, polyp.s).quat.data());
  ProbePose pose;
  for (int k = 0; k < 3; ++k) {
    pose.centre[k] = wall[k] + 0.0025 * normal[k];
    pose.axis[k] = along[3 * k + 2];  // the section frame's z: the lumen's direction
    pose.reference[k] = -normal[k];
  }
  std::vector<double> culled_ms, mjray_ms, ratios;
  OctScannerConfig reference = env.scanner().config();
  reference.ray_method = RayMethod::kMjRay;
  OctScanner baseline(env.scene().model(), reference, env.scanner().tissue());
  for (int r = 0; r < rounds; ++r) {
    const double a = seconds([&] {
      for (int k = 0; k < scans; ++k) env.scanner().scan(env.scene().data(), pose, scan);
    });
    const double b = seconds([&] {
      for (int k = 0; k < scans; ++k) baseline.scan(env.scene().data(), pose, scan);
    });
    culled_ms.push_back(1e3 * a / scans);
    mjray_ms.push_back(1e3 * b / scans);
    ratios.push_back(b / a);
  }
  TissueClassifier classifier(env.scanner().config());
  env.scanner().scan(env.scene().data(), pose, scan);
  const double analyse_ms = 1e3 * seconds([&] {
                              for (int k = 0; k < scans; ++k) classifier.analyse(scan.image);
                            }) /
                            scans;
  int hits = 0;
  for (double d : scan.wall_distance) hits += d != kNoHit;

  const QpBenchResult qp = bench_qp(options.quick ? 20 : 200, options.quick ? 2 : 20, 1);

  std::printf("%-26s %10s %10s %8s %12s %10s %12s\n", "env", "B-scan ms", "mj_ray ms", "ratio",
              "analyse ms", "QP us", "env steps/s");
  std::printf("%-26s %10.3f %10.3f %8.2f %12.3f %10.2f %12.0f\n", "OctScan-v0", median(culled_ms),
              median(mjray_ms), median(ratios), analyse_ms, qp.median_us, steps_per_s);
  std::printf(
      "one core; B-scan: 256 A-lines beside the polyp, 2.5 mm off the wall (%d A-lines in range), "
      "the median over %d rounds of %d scans; ratio = mj_ray / culled; QP: 7 variables, %d "
      "problems x %d passes; env: %d HQP steps with the camera at 128 px; targets: B-scan <= 2 "
      "ms, QP <= 20 us, >= 200 steps/s\n",
      hits, rounds, scans, qp.problems, qp.passes, steps);
  return {{"name", "oct"},
          {"ratio", median(ratios)},
          {"bscan_ms", median(culled_ms)},
          {"mj_ray_bscan_ms", median(mjray_ms)},
          {"analyse_ms", analyse_ms},
          {"qp_us", qp.median_us},
          {"qp_not_optimal", qp.not_optimal},
          {"steps_per_s", steps_per_s},
          {"alines_in_range", hits}};
}

}  // namespace surgym::benchmarks
