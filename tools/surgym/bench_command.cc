// bench: run a named benchmark, print its table, optionally write its JSON.
#include <cstdio>
#include <fstream>
#include <memory>

#include "benchmarks/benchmarks.h"
#include "tools/surgym/commands.h"

namespace surgym::tools {

void add_bench(CLI::App& app) {
  std::string names;
  for (const auto& b : benchmarks::all_benchmarks()) names += "\n  " + b.name + ": " + b.summary;
  auto* cmd = app.add_subcommand("bench", "run a benchmark; available:" + names);
  struct Args {
    std::string name, json;
    benchmarks::BenchOptions options;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("name", a->name, "benchmark name, or 'all'")->required();
  cmd->add_option("--json", a->json, "write the result as JSON to this file");
  cmd->add_flag("--quick", a->options.quick, "a few rounds only (a smoke run, not a measurement)");
  cmd->callback([a] {
    std::vector<const benchmarks::Benchmark*> selected;
    if (a->name == "all")
      for (const auto& b : benchmarks::all_benchmarks()) selected.push_back(&b);
    else
      selected.push_back(&benchmarks::find_benchmark(a->name));
    nlohmann::json results = nlohmann::json::array();
    for (const auto* b : selected) {
      std::printf("== %s: %s\n", b->name.c_str(), b->summary.c_str());
      results.push_back(b->run(a->options));
    }
    if (!a->json.empty()) {
      std::ofstream out(a->json);
      if (!out) throw std::runtime_error("cannot write '" + a->json + "'");
      out << (results.size() == 1 ? results[0] : results).dump(2) << "\n";
      std::printf("wrote %s\n", a->json.c_str());
    }
  });
}

}  // namespace surgym::tools
