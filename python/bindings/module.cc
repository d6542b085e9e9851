// surgym._surgym: the registry, the env checker and the shared conversions; envs, vector envs
// and policies are registered by their own files.
#include <pybind11/stl.h>

#include <stdexcept>
#include <string>
#include <vector>

#include "agents/nn/checkpoint.h"
#include "envs/core/env_checker.h"
#include "envs/suite/suite.h"
#include "python/bindings/bindings.h"

namespace surgym::python {

py::dict describe_space(const envs::Space& space) {
  py::dict d;
  switch (space.kind()) {
    case envs::Space::Kind::kBox: {
      d["kind"] = "box";
      d["shape"] = py::tuple(py::cast(space.shape()));
      const std::size_t n = space.size();
      // One shared bound is stored once: expand it, as Gymnasium's Box does.
      auto bounds = [n](const std::vector<double>& v) {
        py::array_t<double> a(static_cast<py::ssize_t>(n));
        for (std::size_t i = 0; i < n; ++i) a.mutable_at(i) = v.size() == 1 ? v[0] : v[i];
        return a;
      };
      d["low"] = bounds(space.low());
      d["high"] = bounds(space.high());
      d["dtype"] = envs::dtype_name(space.dtype());
      break;
    }
    case envs::Space::Kind::kDiscrete:
      d["kind"] = "discrete";
      d["n"] = space.nvec()[0];
      break;
    case envs::Space::Kind::kMultiDiscrete:
      d["kind"] = "multi_discrete";
      d["nvec"] = space.nvec();
      break;
    case envs::Space::Kind::kDict: {
      d["kind"] = "dict";
      py::list entries;
      for (const auto& [name, entry] : space.entries())
        entries.append(py::make_tuple(name, describe_space(entry), space.entry_offset(name)));
      d["entries"] = entries;
      break;
    }
  }
  return d;
}

py::dict describe_spec(const envs::EnvSpec& spec) {
  py::dict d;
  d["id"] = spec.id;
  d["observation_space"] = describe_space(spec.observation_space);
  d["action_space"] = describe_space(spec.action_space);
  d["info_fields"] = spec.info_fields;
  d["episode_metrics"] = spec.episode_metrics;
  d["max_episode_steps"] = spec.max_episode_steps;
  d["fps"] = spec.fps;
  d["cameras"] = spec.cameras;
  d["observation_bytes"] = spec.observation_space.byte_size();
  d["action_size"] = spec.action_space.size();
  return d;
}

common::KeyValues key_values(const py::dict& args) {
  common::KeyValues out;
  for (const auto& [key, value] : args) out[py::str(key)] = py::str(value);
  return out;
}

py::array byte_view(const std::byte* data, std::size_t rows, std::size_t row_bytes,
                    std::size_t stride, py::handle owner) {
  return py::array(py::dtype::of<std::uint8_t>(),
                   {static_cast<py::ssize_t>(rows), static_cast<py::ssize_t>(row_bytes)},
                   {static_cast<py::ssize_t>(stride), py::ssize_t{1}},
                   reinterpret_cast<const std::uint8_t*>(data), owner);
}

py::array double_view(const double* data, std::size_t rows, std::size_t cols, py::handle owner) {
  return py::array(
      py::dtype::of<double>(), {static_cast<py::ssize_t>(rows), static_cast<py::ssize_t>(cols)},
      {static_cast<py::ssize_t>(cols * sizeof(double)), static_cast<py::ssize_t>(sizeof(double))},
      data, owner);
}

py::array bool_view(const std::uint8_t* data, std::size_t count, py::handle owner) {
  // The core's flags are bytes holding 0 or 1: numpy's bool has that layout.
  return py::array(py::dtype("bool"), {static_cast<py::ssize_t>(count)},
                   {static_cast<py::ssize_t>(1)}, data, owner);
}

void check_action_count(const DoubleArray& actions, std::size_t count, std::size_t size,
                        const std::string& what) {
  if (static_cast<std::size_t>(actions.size()) != count * size)
    throw std::invalid_argument(what + ": got " + std::to_string(actions.size()) +
                                " action values, needs " + std::to_string(count) + " x " +
                                std::to_string(size));
}

BusyGuard::BusyGuard(std::atomic<bool>& busy, const std::string& what) : busy_(busy) {
  if (busy_.exchange(true))
    throw std::runtime_error(what + " is in use by another thread (one thread per env)");
}

namespace {

py::list check_env(const std::string& id, const py::dict& args, std::uint64_t seed, int steps,
                   int max_episode_budget) {
  const auto factory = envs::suite::registry().factory(id, key_values(args));
  envs::CheckOptions options;
  options.seed = seed;
  options.trajectory_steps = steps;
  options.max_steps_to_episode_end = max_episode_budget;
  std::vector<envs::CheckResult> results;
  {
    py::gil_scoped_release release;
    results = envs::check_env(factory, options);
  }
  py::list out;
  for (const auto& r : results) out.append(py::make_tuple(r.name, r.passed, r.detail));
  return out;
}

py::list env_arguments(const std::string& id) {
  py::list out;
  for (const auto& f : envs::suite::registry().entry(id).arguments())
    out.append(py::make_tuple(f.name, f.default_value, f.allowed, f.doc));
  return out;
}

}  // namespace

}  // namespace surgym::python

PYBIND11_MODULE(_surgym, m) {
  namespace py = pybind11;
  using namespace surgym;
  m.doc() = "surgym's C++ core (private: use the surgym package)";
  py::register_exception<agents::nn::CheckpointError>(m, "CheckpointError", PyExc_ValueError);
  m.def("env_ids", [] { return envs::suite::registry().ids(); });
  m.def("env_summary",
        [](const std::string& id) { return envs::suite::registry().entry(id).summary; });
  m.def("env_arguments", &python::env_arguments,
        "(name, default, allowed, doc) of each argument of env `id`");
  m.def("quick_check_args",
        [](const std::string& id) { return envs::suite::registry().entry(id).quick_check_args; });
  m.def("check_env", &python::check_env, py::arg("id"), py::arg("args"), py::arg("seed"),
        py::arg("steps"), py::arg("max_episode_budget"),
        "runs the env checker; (name, passed, detail) per check");
  python::register_env(m);
  python::register_vector_env(m);
  python::register_policy(m);
}
