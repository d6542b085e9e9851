// The C++ VectorEnv for Python. Its batch buffers are exposed as numpy views made once, so a
// step copies no observation: the package hands the same read-only arrays back each step, and
// they hold the new values (Gymnasium's SAME_STEP autoreset is the core's own).
#include <pybind11/stl.h>

#include <chrono>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "envs/core/vector_env.h"
#include "envs/suite/suite.h"
#include "python/bindings/bindings.h"

namespace surgym::python {
namespace {

class PyVectorEnv {
 public:
  PyVectorEnv(const std::string& id, const py::dict& args, int num_envs, int num_threads) {
    const envs::EnvFactory factory = envs::suite::registry().factory(id, key_values(args));
    py::gil_scoped_release release;
    vec_ = std::make_unique<envs::VectorEnv>(factory, num_envs, num_threads);
    has_final_.resize(num_envs);
  }

  envs::VectorEnv& vec() const {
    if (closed_) throw std::runtime_error("the vector env is closed");
    return *vec_;
  }

  // `seeds`: none (the streams continue), one (env i gets seed + i) or one per env.
  void reset(const std::vector<std::uint64_t>& seeds) {
    envs::VectorEnv& v = vec();
    if (seeds.size() > 1 && seeds.size() != static_cast<std::size_t>(v.num_envs()))
      throw std::invalid_argument("reset: got " + std::to_string(seeds.size()) + " seeds for " +
                                  std::to_string(v.num_envs()) + " envs");
    BusyGuard guard(busy_, v.spec().id);
    py::gil_scoped_release release;
    if (seeds.size() > 1)
      // Each env's first episode gets its own seed; the ones autoreset after continue its stream.
      v.reset_planned([&seeds](int i, std::uint64_t episode) {
        return envs::VectorEnv::EpisodePlan{
            episode == 0 ? std::optional<std::uint64_t>(seeds[i]) : std::nullopt, 0};
      });
    else
      v.reset(seeds.empty() ? std::nullopt : std::optional<std::uint64_t>(seeds[0]));
    std::fill(has_final_.begin(), has_final_.end(), 0);
  }

  // Steps every env; true when an episode ended (has_final() says which).
  bool step(const DoubleArray& actions) {
    envs::VectorEnv& v = vec();
    const std::size_t a = v.spec().action_space.size();
    check_action_count(actions, v.num_envs(), a, v.spec().id);
    BusyGuard guard(busy_, v.spec().id);
    py::gil_scoped_release release;
    v.step({actions.data(), v.num_envs() * a});
    return collect_finals();
  }

  // The C++ baseline of the Python benchmark: `steps` steps in a loop here, action batch
  // t mod K of `actions` (K x num_envs x action size) at step t; returns the seconds taken.
  double time_steps(const DoubleArray& actions, long long steps) {
    envs::VectorEnv& v = vec();
    const std::size_t batch = v.num_envs() * v.spec().action_space.size();
    if (actions.size() == 0 || static_cast<std::size_t>(actions.size()) % batch != 0)
      throw std::invalid_argument("time_steps: actions must hold K x " + std::to_string(batch) +
                                  " values");
    const std::size_t k = static_cast<std::size_t>(actions.size()) / batch;
    BusyGuard guard(busy_, v.spec().id);
    py::gil_scoped_release release;
    const auto start = std::chrono::steady_clock::now();
    for (long long t = 0; t < steps; ++t) {
      v.step({actions.data() + static_cast<std::size_t>(t) % k * batch, batch});
      collect_finals();
    }
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }

  std::vector<std::uint8_t>& has_final() { return has_final_; }

  // Ends the vector env. The pool itself (its threads, envs and batch buffers) goes with this
  // object, once no numpy view of its buffers is left: a view kept past close() stays valid.
  void close() {
    BusyGuard guard(busy_, "the vector env");
    closed_ = true;
  }

 private:
  bool collect_finals() {
    bool any = false;
    for (int i = 0; i < vec_->num_envs(); ++i) {
      has_final_[i] = vec_->has_final(i);
      any = any || has_final_[i];
    }
    return any;
  }

  std::unique_ptr<envs::VectorEnv> vec_;
  std::vector<std::uint8_t> has_final_;
  bool closed_ = false;
  std::atomic<bool> busy_{false};
};

// A view of one of the vector env's buffers; `self` owns it.
template <class F>
auto view(F make) {
  return [make](py::object self) {
    PyVectorEnv& e = self.cast<PyVectorEnv&>();
    return make(e, e.vec(), self);
  };
}

}  // namespace

void register_vector_env(py::module_& m) {
  using V = envs::VectorEnv;
  py::class_<PyVectorEnv>(m, "VectorEnv")
      .def(py::init<const std::string&, const py::dict&, int, int>(), py::arg("id"),
           py::arg("args"), py::arg("num_envs"), py::arg("num_threads"))
      .def_property_readonly("spec",
                             [](const PyVectorEnv& e) { return describe_spec(e.vec().spec()); })
      .def_property_readonly("num_envs", [](const PyVectorEnv& e) { return e.vec().num_envs(); })
      .def_property_readonly("num_threads",
                             [](const PyVectorEnv& e) { return e.vec().num_threads(); })
      .def_property_readonly("obs_stride",
                             [](const PyVectorEnv& e) { return e.vec().obs_stride(); })
      .def("reset", &PyVectorEnv::reset, py::arg("seeds"))
      .def("step", &PyVectorEnv::step, py::arg("actions"),
           "steps all envs (GIL released); True when an episode ended")
      .def("time_steps", &PyVectorEnv::time_steps, py::arg("actions"), py::arg("steps"))
      // Views of the batch buffers, valid for the vector env's life; reset and step overwrite
      // them. Observation slot i starts at i * obs_stride bytes.
      .def_property_readonly("observations", view([](PyVectorEnv&, V& v, py::handle self) {
                               return byte_view(v.observations().data(), v.num_envs(),
                                                v.spec().observation_space.byte_size(),
                                                v.obs_stride(), self);
                             }))
      .def_property_readonly("final_observations", view([](PyVectorEnv&, V& v, py::handle self) {
                               // Slots are contiguous, as in observations.
                               return byte_view(v.final_observation(0).data(), v.num_envs(),
                                                v.spec().observation_space.byte_size(),
                                                v.obs_stride(), self);
                             }))
      .def_property_readonly("rewards", view([](PyVectorEnv&, V& v, py::handle self) {
                               return double_view(v.rewards().data(), 1, v.num_envs(), self);
                             }))
      .def_property_readonly("costs", view([](PyVectorEnv&, V& v, py::handle self) {
                               return double_view(v.costs().data(), 1, v.num_envs(), self);
                             }))
      .def_property_readonly("infos", view([](PyVectorEnv&, V& v, py::handle self) {
                               return double_view(v.infos().data(), v.num_envs(),
                                                  v.spec().info_fields.size(), self);
                             }))
      .def_property_readonly("final_infos", view([](PyVectorEnv&, V& v, py::handle self) {
                               return double_view(v.final_info(0).data(), v.num_envs(),
                                                  v.spec().info_fields.size(), self);
                             }))
      .def_property_readonly("terminated", view([](PyVectorEnv&, V& v, py::handle self) {
                               return bool_view(v.terminated().data(), v.num_envs(), self);
                             }))
      .def_property_readonly("truncated", view([](PyVectorEnv&, V& v, py::handle self) {
                               return bool_view(v.truncated().data(), v.num_envs(), self);
                             }))
      .def_property_readonly("has_final", view([](PyVectorEnv& e, V& v, py::handle self) {
                               return bool_view(e.has_final().data(), v.num_envs(), self);
                             }))
      .def("close", &PyVectorEnv::close);
}

}  // namespace surgym::python
