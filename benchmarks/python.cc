// python: the Python API's vector env against the C++ VectorEnv it wraps. The measurement is
// benchmarks/python_bench.py, run with Debian's python3 on this build's module (build/python):
// both loops live in that one process, interleaved, so the ratio is Python steps/s over C++
// steps/s on the same machine at the same moment.
#include <cstdio>
#include <memory>
#include <stdexcept>
#include <string>

#include "benchmarks/benchmarks.h"

namespace surgym::benchmarks {
namespace {

#if !defined(SURGYM_BENCHMARKS_DIR) || !defined(SURGYM_PYTHON_DIR) || !defined(SURGYM_PYTHON)
#error "SURGYM_BENCHMARKS_DIR, SURGYM_PYTHON_DIR and SURGYM_PYTHON must be defined"
#endif

// make_vec's steps/s must be at least this fraction of the C++ loop's (issue 48).
constexpr double kTarget = 0.9;

// Runs `command`; returns its last line of output; throws naming it when it fails.
std::string last_line_of(const std::string& command) {
  std::unique_ptr<FILE, int (*)(FILE*)> pipe(popen(command.c_str(), "r"), pclose);
  if (!pipe) throw std::runtime_error("python: cannot run " + command);
  std::string out, line;
  char buffer[4096];
  while (std::fgets(buffer, sizeof buffer, pipe.get())) {
    line += buffer;
    if (!line.empty() && line.back() == '\n') {
      out = line;
      line.clear();
    }
  }
  if (!line.empty()) out = line;
  if (pclose(pipe.release()) != 0)
    throw std::runtime_error("python: " + command + " failed (its error is above)");
  return out;
}

}  // namespace

nlohmann::json run_python(const BenchOptions& options) {
  const std::string command = std::string("PYTHONPATH='") + SURGYM_PYTHON_DIR + "' " +
                              SURGYM_PYTHON + " '" + SURGYM_BENCHMARKS_DIR + "/python_bench.py'" +
                              (options.quick ? " --quick" : "");
  nlohmann::json result;
  try {
    result = nlohmann::json::parse(last_line_of(command));
  } catch (const nlohmann::json::exception& e) {
    throw std::runtime_error(std::string("python: python_bench.py printed no JSON result: ") +
                             e.what());
  }
  std::printf("%-18s %-14s %4s %7s %14s %14s %7s %13s   %s\n", "env", "args", "envs", "threads",
              "python st/s", "c++ st/s", "ratio", "round range", "target");
  for (const auto& c : result["cases"]) {
    std::string args;
    for (const auto& [key, value] : c["env_args"].items())
      args += (args.empty() ? "" : ",") + key + "=" + value.get<std::string>();
    std::printf("%-18s %-14s %4d %7d %14.0f %14.0f %7.3f   %.3f-%.3f   >= %.1f\n",
                c["env"].get<std::string>().c_str(), args.empty() ? "-" : args.c_str(),
                c["num_envs"].get<int>(), c["threads"].get<int>(),
                c["python_steps_per_s"].get<double>(), c["cpp_steps_per_s"].get<double>(),
                c["ratio"].get<double>(), c["ratio_min"].get<double>(),
                c["ratio_max"].get<double>(), kTarget);
  }
  std::printf(
      "ratio = make_vec steps/s from Python / the same VectorEnv stepped in C++, the median of "
      "%d interleaved rounds' ratios%s\n",
      result["cases"][0]["rounds"].get<int>(),
      options.quick ? "; --quick: a smoke run, not a measurement" : "");
  result["target"] = kTarget;
  return result;
}

}  // namespace surgym::benchmarks
