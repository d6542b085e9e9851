// Shared pieces of the Python module surgym._surgym: what each part registers, and the
// conversions between the C++ core's types and Python's.
//
// The module is private: the pure-Python package (python/surgym) gives it Gymnasium's API.
// Observations cross as raw bytes in the core's layout (envs/core/space.h); the package reads
// them through numpy views, so nothing is copied here.
#pragma once

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <atomic>
#include <cstddef>
#include <string>

#include "common/config.h"
#include "envs/core/env.h"
#include "envs/core/space.h"

namespace surgym::python {

namespace py = pybind11;

void register_env(py::module_& m);
void register_vector_env(py::module_& m);
void register_policy(py::module_& m);

// The space as plain Python data: {"kind": "box", "shape", "low", "high", "dtype"},
// {"kind": "discrete", "n"}, {"kind": "multi_discrete", "nvec"} or {"kind": "dict",
// "entries": [(name, space, byte offset), ...]}.
py::dict describe_space(const envs::Space& space);
// The spec as a dict: id, observation_space, action_space, info_fields, episode_metrics,
// max_episode_steps, fps, cameras, observation_bytes.
py::dict describe_spec(const envs::EnvSpec& spec);

// Python's env arguments (str -> str; the package formats the values).
common::KeyValues key_values(const py::dict& args);

// A view of `count` bytes at `data` owned by `owner` (which the view keeps alive); rows of
// `row_bytes` bytes, `stride` apart.
py::array byte_view(const std::byte* data, std::size_t rows, std::size_t row_bytes,
                    std::size_t stride, py::handle owner);
// A view of rows x cols doubles (or bytes, as numpy booleans) at `data`, owned by `owner`.
py::array double_view(const double* data, std::size_t rows, std::size_t cols, py::handle owner);
py::array bool_view(const std::uint8_t* data, std::size_t count, py::handle owner);

// `actions` as `count` x `size` contiguous doubles; throws std::invalid_argument naming what
// was expected when the element count differs.
using DoubleArray = py::array_t<double, py::array::c_style | py::array::forcecast>;
void check_action_count(const DoubleArray& actions, std::size_t count, std::size_t size,
                        const std::string& what);

// Marks an object busy for the duration of a call that runs with the GIL released: a second
// Python thread calling into the same env gets an error, not a data race.
class BusyGuard {
 public:
  BusyGuard(std::atomic<bool>& busy, const std::string& what);
  ~BusyGuard() { busy_.store(false); }
  BusyGuard(const BusyGuard&) = delete;
  BusyGuard& operator=(const BusyGuard&) = delete;

 private:
  std::atomic<bool>& busy_;
};

}  // namespace surgym::python
