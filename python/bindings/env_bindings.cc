// One env for Python: the core env with its own observation and info buffers, which the
// package reads through numpy views and copies out per step (a single env's observation is the
// caller's to keep, as Gymnasium users expect).
#include <pybind11/stl.h>

#include <algorithm>
#include <cstring>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "envs/suite/suite.h"
#include "python/bindings/bindings.h"

namespace surgym::python {
namespace {

class PyEnv {
 public:
  PyEnv(const std::string& id, const py::dict& args) {
    const common::KeyValues kv = key_values(args);
    py::gil_scoped_release release;  // a colon env builds its model for a while
    env_ = envs::suite::registry().make(id, kv);
    obs_.resize(env_->spec().observation_space.byte_size());
    info_.resize(env_->spec().info_fields.size());
    action_.resize(env_->spec().action_space.size());
  }

  const envs::EnvSpec& spec() const { return env().spec(); }

  void reset(std::optional<std::uint64_t> seed, const py::dict& options) {
    const envs::Options opts = key_values(options);
    BusyGuard guard(busy_, spec().id);
    py::gil_scoped_release release;
    env().reset(seed, opts, obs_, info_);
  }

  py::tuple step(const DoubleArray& action) {
    check_action_count(action, 1, action_.size(), spec().id);
    envs::StepResult r;
    {
      BusyGuard guard(busy_, spec().id);
      py::gil_scoped_release release;
      r = env().step({action.data(), action_.size()}, obs_, info_);
    }
    return py::make_tuple(r.reward, r.cost, r.terminated, r.truncated);
  }

  py::array render(const std::string& camera, int width, int height) {
    if (width < 1 || height < 1)
      throw std::invalid_argument("render: width and height must be >= 1, got " +
                                  std::to_string(width) + " x " + std::to_string(height));
    py::array_t<std::uint8_t> rgb({height, width, 3});
    std::uint8_t* data = rgb.mutable_data();
    BusyGuard guard(busy_, spec().id);
    py::gil_scoped_release release;
    env().render(camera, width, height, data);
    return rgb;
  }

  // Rewards of `count` transitions from their goals (each goal_size() doubles) and info rows.
  py::array_t<double> compute_reward(const DoubleArray& achieved, const DoubleArray& desired,
                                     const DoubleArray& info) const {
    const std::size_t g = env().goal_size();
    if (g == 0) throw std::logic_error(spec().id + " is not a goal env (no compute_reward)");
    const std::size_t count = static_cast<std::size_t>(achieved.size()) / g;
    check_action_count(desired, count, g, spec().id + " compute_reward: desired_goal");
    check_action_count(info, count, info_.size(), spec().id + " compute_reward: info");
    py::array_t<double> rewards(static_cast<py::ssize_t>(count));
    env().compute_reward({achieved.data(), count * g}, {desired.data(), count * g},
                         {info.data(), count * info_.size()}, {rewards.mutable_data(), count});
    return rewards;
  }

  bool is_goal_env() const { return env().is_goal_env(); }
  bool episode_over() const { return env().episode_over(); }
  int elapsed_steps() const { return env().elapsed_steps(); }
  std::vector<std::byte>& obs() { return obs_; }
  std::vector<double>& info() { return info_; }

  void close() {
    BusyGuard guard(busy_, spec().id);
    py::gil_scoped_release release;
    env_.reset();
  }

 private:
  envs::Env& env() const {
    if (!env_) throw std::runtime_error("the env is closed");
    return *env_;
  }

  std::unique_ptr<envs::Env> env_;
  std::vector<std::byte> obs_;
  std::vector<double> info_, action_;
  std::atomic<bool> busy_{false};
};

// The same env stepped by C++ alone, the reference the Python API's tests compare with: reset
// with `seed`, then one step per row of `actions`, each ended episode followed by an unseeded
// reset. Returns the observation bytes (steps x bytes, after each step), rewards, costs,
// terminated, truncated and info rows.
py::tuple rollout(const std::string& id, const py::dict& args, std::uint64_t seed,
                  const DoubleArray& actions) {
  auto env = envs::suite::registry().make(id, key_values(args));
  const envs::EnvSpec& spec = env->spec();
  const std::size_t a = spec.action_space.size(), bytes = spec.observation_space.byte_size(),
                    fields = spec.info_fields.size();
  const std::size_t steps = static_cast<std::size_t>(actions.size()) / a;
  check_action_count(actions, steps, a, id + " rollout");
  py::array_t<std::uint8_t> obs({steps, bytes});
  py::array_t<double> rewards(steps), costs(steps), infos({steps, fields});
  py::array_t<bool> terminated(steps), truncated(steps);
  std::vector<std::byte> o(bytes);
  std::vector<double> info(fields);
  // Raw pointers taken with the GIL held; the loop below runs without it.
  std::uint8_t* obs_out = obs.mutable_data();
  double *reward_out = rewards.mutable_data(), *cost_out = costs.mutable_data(),
         *info_out = infos.mutable_data();
  bool *terminated_out = terminated.mutable_data(), *truncated_out = truncated.mutable_data();
  {
    py::gil_scoped_release release;
    env->reset(seed, o, info);
    for (std::size_t t = 0; t < steps; ++t) {
      if (env->episode_over()) env->reset(std::nullopt, o, info);
      const envs::StepResult r = env->step({actions.data() + t * a, a}, o, info);
      std::memcpy(obs_out + t * bytes, o.data(), bytes);
      std::copy(info.begin(), info.end(), info_out + t * fields);
      reward_out[t] = r.reward;
      cost_out[t] = r.cost;
      terminated_out[t] = r.terminated;
      truncated_out[t] = r.truncated;
    }
  }
  return py::make_tuple(obs, rewards, costs, terminated, truncated, infos);
}

}  // namespace

void register_env(py::module_& m) {
  m.def("rollout", &rollout, py::arg("id"), py::arg("args"), py::arg("seed"), py::arg("actions"));
  py::class_<PyEnv>(m, "Env")
      .def(py::init<const std::string&, const py::dict&>(), py::arg("id"), py::arg("args"))
      .def_property_readonly("spec", [](const PyEnv& e) { return describe_spec(e.spec()); })
      .def("reset", &PyEnv::reset, py::arg("seed"), py::arg("options"))
      .def("step", &PyEnv::step, py::arg("action"),
           "(reward, cost, terminated, truncated); obs and info are in the buffers")
      .def("render", &PyEnv::render, py::arg("camera"), py::arg("width"), py::arg("height"))
      .def("compute_reward", &PyEnv::compute_reward, py::arg("achieved_goal"),
           py::arg("desired_goal"), py::arg("info"))
      .def_property_readonly("is_goal_env", &PyEnv::is_goal_env)
      .def_property_readonly("episode_over", &PyEnv::episode_over)
      .def_property_readonly("elapsed_steps", &PyEnv::elapsed_steps)
      // Views of the env's buffers, valid for the env's life, overwritten by reset and step.
      .def_property_readonly("obs_buffer",
                             [](py::object self) {
                               auto& e = self.cast<PyEnv&>();
                               return byte_view(e.obs().data(), 1, e.obs().size(), e.obs().size(),
                                                self);
                             })
      .def_property_readonly("info_buffer",
                             [](py::object self) {
                               auto& e = self.cast<PyEnv&>();
                               return double_view(e.info().data(), 1, e.info().size(), self);
                             })
      .def("close", &PyEnv::close);
}

}  // namespace surgym::python
