#include "benchmarks/benchmarks.h"

#include <stdexcept>

namespace surgym::benchmarks {

nlohmann::json run_env_overhead(const BenchOptions& options);
nlohmann::json run_vector_scaling(const BenchOptions& options);
nlohmann::json run_render(const BenchOptions& options);
nlohmann::json run_colon(const BenchOptions& options);
nlohmann::json run_panda(const BenchOptions& options);
nlohmann::json run_tissue(const BenchOptions& options);
nlohmann::json run_oct(const BenchOptions& options);
nlohmann::json run_learner(const BenchOptions& options);
nlohmann::json run_verify(const BenchOptions& options);
nlohmann::json run_sweep_overhead(const BenchOptions& options);
nlohmann::json run_python(const BenchOptions& options);

const std::vector<Benchmark>& all_benchmarks() {
  static const std::vector<Benchmark> benchmarks = {
      {"env-overhead", "env steps/s vs a raw mj_step loop on the same model (ratio = raw/env time)",
       run_env_overhead},
      {"vector-scaling", "VectorEnv steps/s with 2 threads vs 1 (ratio = T2/T1)",
       run_vector_scaling},
      {"render", "frames/s at 128 and 1024 px, with and without distance culling", run_render},
      {"colon", "ColonNav-v0 / ColonNavSafe-v0 steps/s per core with a per-step breakdown",
       run_colon},
      {"panda",
       "PandaPickAndPlace-v0 steps/s per core vs the raw mj_step loop of the same states (ratio = "
       "raw/env time)",
       run_panda},
      {"tissue",
       "TissueRetract-v0 steps/s per core vs the raw mj_step loop of the same states (ratio = "
       "raw/env time); the tumour-exposure render + mask",
       run_tissue},
      {"oct",
       "OctScan-v0: one B-scan, culled ray casts vs one mj_ray per A-line (ratio = mj_ray/culled "
       "time); its analysis, one HQP solve, the env's steps/s at 128 px",
       run_oct},
      {"learner",
       "PPO update, CNN encoder fwd+bwd and DDPG update vs PyTorch CPU, one thread each "
       "(ratio = torch/ours); HER sampling",
       run_learner},
      {"verify",
       "formal verification of trained ColonNavSafe-v0 policies' four properties, interval, "
       "symbolic and alpha-crown bounds (ratio = interval boxes / symbolic boxes)",
       run_verify},
      {"sweep",
       "sweep runner overhead: tiny runs, 2 at a time (ratio = sum of run times / (2 x wall))",
       run_sweep_overhead},
      {"python",
       "surgym.make_vec(ENV, 8) stepped from Python vs the same VectorEnv stepped in C++, "
       "ColonNavSafe-v0 and Fixture-v0 with 8 balls (ratio = Python steps/s / C++ steps/s)",
       run_python},
  };
  return benchmarks;
}

const Benchmark& find_benchmark(const std::string& name) {
  std::string known;
  for (const auto& b : all_benchmarks()) {
    if (b.name == name) return b;
    known += (known.empty() ? "" : ", ") + b.name;
  }
  throw std::invalid_argument("unknown benchmark '" + name + "'; available: " + known);
}

}  // namespace surgym::benchmarks
