// colon-gen: make a colon model (MJCF + meshes + texture + centerline) from a spec, a preset or
// a random patient.
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>

#include "envs/colon/colon_generator.h"
#include "envs/colon/colon_physics.h"
#include "tools/surgym/commands.h"

namespace surgym::tools {
namespace {

struct ColonGenArgs {
  std::string spec, preset, out;
  std::optional<std::uint64_t> random_seed;
};

void run_colon_gen(const ColonGenArgs& a) {
  const int sources = !a.spec.empty() + !a.preset.empty() + a.random_seed.has_value();
  if (sources != 1)
    throw std::invalid_argument("colon-gen needs exactly one of --spec, --preset, --random-seed");
  envs::colon::ColonSpec spec;
  std::string source;
  if (a.random_seed) {
    spec = envs::colon::random_colon_spec(*a.random_seed);
    source = "random patient " + std::to_string(*a.random_seed);
  } else {
    source =
        a.spec.empty() ? envs::colon::models_dir() + "/colon/specs/" + a.preset + ".json" : a.spec;
    spec = envs::colon::load_colon_spec(source);
  }
  envs::colon::GeneratedColon made;
  try {
    made = envs::colon::generate_colon(spec, a.out);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(source + ": " + e.what());  // a spec that makes no colon
  }
  std::printf("%s: centerline %.3f m, %d acute bends (> 90 deg), %d wall rings %.1f mm apart\n",
              made.name.c_str(), made.length, made.acute_bends, made.num_rings,
              1000 * made.ring_spacing);
  std::printf("wrote %s\n", made.mjcf_path.c_str());
}

}  // namespace

void add_colon_gen(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "colon-gen",
      "make a colon model: MJCF, wall meshes, mucosa texture, centerline.csv, spec.json");
  cmd->footer(
      "Exactly one of --spec, --preset, --random-seed. The same input gives byte-identical "
      "files.\nThe presets' specs are models/colon/specs/{C0..C3,S0}.json; regenerate a committed "
      "preset with\n  surgym colon-gen --preset C2 --out models/colon/C2\n"
      "Spec format: see envs/colon/colon_spec.h (load_colon_spec).");
  auto a = std::make_shared<ColonGenArgs>();
  auto* spec = cmd->add_option("--spec", a->spec, "colon spec (JSON)")->type_name("FILE.json");
  auto* preset = cmd->add_option("--preset", a->preset, "a preset's spec from models/colon/specs/")
                     ->check(CLI::IsMember({"C0", "C1", "C2", "C3", "S0"}));
  auto* seed = cmd->add_option("--random-seed", a->random_seed,
                               "a random patient (perturbed average colon) from this seed");
  spec->excludes(preset)->excludes(seed);
  preset->excludes(seed);
  cmd->add_option("--out", a->out, "output folder (created; colon.xml goes there)")->required();
  cmd->callback([a] { run_colon_gen(*a); });
}

}  // namespace surgym::tools
