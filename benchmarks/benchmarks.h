// End-to-end benchmarks run by `surgym bench NAME`. Each prints a table and returns a JSON
// object {"name": ..., "ratio": ..., ...}: ratio compares against a baseline measured in the
// same process, interleaved with the measured code, so machine noise affects both alike.
#pragma once

#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace surgym::benchmarks {

struct BenchOptions {
  bool quick = false;  // a few rounds only: a smoke run, not a measurement
};

struct Benchmark {
  std::string name;
  std::string summary;
  std::function<nlohmann::json(const BenchOptions&)> run;
};

const std::vector<Benchmark>& all_benchmarks();
// Throws std::invalid_argument listing the benchmark names.
const Benchmark& find_benchmark(const std::string& name);

}  // namespace surgym::benchmarks
