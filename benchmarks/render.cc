// render: frames/s of the headless renderer at 128x128 and 1024x1024, with and without the
// distance cull, on a scene with many geoms (the fixture with 1,500 far pillars).
#include <cstdio>
#include <vector>

#include "benchmarks/benchmarks.h"
#include "benchmarks/timing.h"
#include "envs/fixture/fixture_env.h"
#include "envs/render/egl_context.h"

namespace surgym::benchmarks {

nlohmann::json run_render(const BenchOptions& options) {
  envs::fixture::FixtureConfig config;
  config.num_pillars = 1500;
  envs::fixture::FixtureEnv env(config);
  std::vector<std::byte> obs(env.spec().observation_space.byte_size());
  std::vector<double> info(env.spec().info_fields.size());
  env.reset(0, obs, info);
  render::Renderer renderer(env.model(), {1024, 1024, 0});
  const int camera = renderer.camera_id("side");
  std::vector<std::uint8_t> rgb(1024 * 1024 * 3);
  const double cull_metres = 4.0;

  struct Row {
    int size;
    bool cull;
    double fps;
    int geoms;
  };
  std::vector<Row> rows;
  for (int size : {128, 1024}) {
    for (bool cull : {false, true}) {
      renderer.set_cull_distance(cull ? cull_metres : 0);
      const int frames = options.quick ? 2 : (size == 128 ? 200 : 30);
      renderer.render(env.data(), camera, size, size, rgb.data());  // warm-up
      const double t = seconds([&] {
        for (int f = 0; f < frames; ++f)
          renderer.render(env.data(), camera, size, size, rgb.data());
      });
      rows.push_back({size, cull, frames / t, renderer.last_geom_count()});
    }
  }
  const std::string gl = render::gl_description();
  std::printf("renderer: %s\n", gl.c_str());
  std::printf("%-10s %-8s %10s %8s\n", "size", "cull", "frames/s", "geoms");
  nlohmann::json table = nlohmann::json::array();
  for (const Row& r : rows) {
    std::printf("%4dx%-5d %-8s %10.1f %8d\n", r.size, r.size, r.cull ? "4 m" : "off", r.fps,
                r.geoms);
    table.push_back({{"size", r.size}, {"cull", r.cull}, {"fps", r.fps}, {"geoms", r.geoms}});
  }
  const double ratio = rows[1].fps / rows[0].fps;
  std::printf("ratio = culled / unculled frames/s at 128x128 = %.2f\n", ratio);
  return {{"name", "render"},
          {"ratio", ratio},
          {"ratio_meaning", "culled / unculled frames/s at 128x128"},
          {"gl", gl},
          {"cull_distance_m", cull_metres},
          {"rows", table}};
}

}  // namespace surgym::benchmarks
