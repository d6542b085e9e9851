// A trained policy for Python: the checkpoint's network as the NetworkPolicy `surgym eval`
// runs, so an action from Python is the one eval takes for the same observation.
#include <pybind11/stl.h>

#include <memory>
#include <stdexcept>
#include <string>

#include "agents/core/network_policy.h"
#include "agents/training/policy_checkpoint.h"
#include "envs/suite/suite.h"
#include "python/bindings/bindings.h"

namespace surgym::python {
namespace {

class PyPolicy {
 public:
  PyPolicy(const std::string& path, std::uint64_t seed) {
    py::gil_scoped_release release;
    info_ = agents::training::read_checkpoint(path);
    // The network's shape follows the env's spaces: make the env once to learn them.
    spec_ = envs::suite::registry().make(info_.env_id, info_.env_args)->spec();
    std::shared_ptr<const agents::nn::ActorCritic> net =
        agents::training::load_network(info_, spec_);
    recurrent_ = net->recurrent();
    greedy_ = std::make_unique<agents::NetworkPolicy>(net, spec_.action_space, false, seed);
    sampling_ = std::make_unique<agents::NetworkPolicy>(net, spec_.action_space, true, seed);
  }

  // `obs`: count x observation_bytes bytes, one packed observation per row.
  py::array_t<double> act(const py::array_t<std::uint8_t, py::array::c_style>& obs,
                          bool deterministic) {
    const std::size_t bytes = spec_.observation_space.byte_size();
    if (obs.ndim() != 2 || static_cast<std::size_t>(obs.shape(1)) != bytes)
      throw std::invalid_argument("act: observations must be packed as rows of " +
                                  std::to_string(bytes) + " bytes");
    const int count = static_cast<int>(obs.shape(0));
    last_count_ = count;
    const std::size_t a = spec_.action_space.size();
    py::array_t<double> actions({static_cast<py::ssize_t>(count), static_cast<py::ssize_t>(a)});
    double* out = actions.mutable_data();
    const auto* data = reinterpret_cast<const std::byte*>(obs.data());
    BusyGuard guard(busy_, "the policy");
    py::gil_scoped_release release;
    (deterministic ? *greedy_ : *sampling_)
        .act({data, bytes, count}, {out, static_cast<std::size_t>(count) * a});
    return actions;
  }

  // Clears the recurrent state of slot `slot` (-1: every slot) of both modes.
  void reset(int slot) {
    for (int i = slot < 0 ? 0 : slot; i < (slot < 0 ? last_count_ : slot + 1); ++i) {
      greedy_->reset(i);
      sampling_->reset(i);
    }
  }

  const agents::training::CheckpointInfo& info() const { return info_; }
  const envs::EnvSpec& spec() const { return spec_; }
  bool recurrent() const { return recurrent_; }

 private:
  agents::training::CheckpointInfo info_;
  envs::EnvSpec spec_;
  bool recurrent_ = false;
  int last_count_ = 1;  // the batch size of the last act
  std::unique_ptr<agents::NetworkPolicy> greedy_, sampling_;
  std::atomic<bool> busy_{false};
};

}  // namespace

void register_policy(py::module_& m) {
  py::class_<PyPolicy>(m, "Policy")
      .def(py::init<const std::string&, std::uint64_t>(), py::arg("path"), py::arg("seed"))
      .def("act", &PyPolicy::act, py::arg("obs"), py::arg("deterministic"))
      .def("reset", &PyPolicy::reset, py::arg("slot"))
      .def_property_readonly("env_id", [](const PyPolicy& p) { return p.info().env_id; })
      .def_property_readonly("env_args", [](const PyPolicy& p) { return p.info().env_args; })
      .def_property_readonly("params", [](const PyPolicy& p) { return p.info().params; })
      .def_property_readonly("global_step", [](const PyPolicy& p) { return p.info().global_step; })
      .def_property_readonly("recurrent", &PyPolicy::recurrent)
      .def_property_readonly("spec", [](const PyPolicy& p) { return describe_spec(p.spec()); });
}

}  // namespace surgym::python
