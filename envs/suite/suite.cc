#include "envs/suite/suite.h"

#include <map>
#include <stdexcept>
#include <utility>

#include "common/rng.h"
#include "envs/colon/register.h"
#include "envs/core/space.h"
#include "envs/fixture/register.h"
#include "envs/oct/register.h"
#include "envs/panda/register.h"
#include "envs/tissue/register.h"

namespace surgym::envs::suite {
namespace {

// Uniform samples of the action space, one per slot, from the policy's own seeded stream.
class RandomPolicy : public agents::Policy {
 public:
  RandomPolicy(Space space, std::uint64_t seed) : space_(std::move(space)), rng_(seed) {}
  void act(const agents::ObservationBatch& obs, std::span<double> actions) override {
    const std::size_t n = space_.size();
    for (int i = 0; i < obs.count; ++i)
      space_.sample(rng_, actions.subspan(static_cast<std::size_t>(i) * n, n));
  }
  std::string in_control() const override { return "random"; }

 private:
  Space space_;
  common::Rng rng_;
};

// "a colon env", "a colon or tissue env": the families that have what `has` asks for.
template <class Has>
std::string families_with(Has has) {
  std::vector<std::string> names;
  for (const auto& f : families())
    if (has(f)) names.push_back(f.name);
  std::string text;
  for (std::size_t i = 0; i < names.size(); ++i)
    text += (i == 0 ? "" : i + 1 == names.size() ? " or " : ", ") + names[i];
  return "a " + text + " env";
}

// Env id -> index in families(): which family registered it.
const std::map<std::string, std::size_t>& family_index() {
  static const std::map<std::string, std::size_t> index = [] {
    std::map<std::string, std::size_t> m;
    for (std::size_t f = 0; f < families().size(); ++f) {
      Registry own;
      families()[f].register_envs(own);
      for (const auto& id : own.ids()) m.emplace(id, f);
    }
    return m;
  }();
  return index;
}

}  // namespace

const std::vector<Family>& families() {
  // THE list of env families: adding one is one line here.
  static const std::vector<Family> list = {
      fixture::family(), colon::family(), panda::family(), tissue::family(), oct::family(),
  };
  return list;
}

Registry& registry() {
  static Registry& registry = []() -> Registry& {
    Registry& r = Registry::global();
    for (const auto& f : families()) f.register_envs(r);
    return r;
  }();
  return registry;
}

const Family* family_of(const std::string& id) {
  const auto at = family_index().find(id);
  return at == family_index().end() ? nullptr : &families()[at->second];
}

const Family* family_of(Env& env) {
  const Family* f = family_of(env.spec().id);
  return f != nullptr ? f : family_of(env.unwrapped().spec().id);
}

std::string policy_names() {
  std::string names = "random";
  for (const auto& f : families())
    for (const auto& p : f.policies) names += ", " + p.name;
  return names;
}

std::unique_ptr<agents::Policy> supervise(std::unique_ptr<agents::Policy> policy, Env& env) {
  const Family* f = family_of(env);
  if (f == nullptr || !f->supervise)
    throw std::invalid_argument("supervision needs " +
                                families_with([](const Family& g) { return bool(g.supervise); }) +
                                " (" + env.spec().id + " is not one)");
  return f->supervise(std::move(policy), env);
}

std::unique_ptr<agents::Policy> make_policy(const std::string& name, Env& env, std::uint64_t seed,
                                            bool supervised) {
  // The env's own family first: two families may both offer, e.g., an "oracle". Another
  // family's policy of that name then says which envs it drives.
  const NamedPolicy* named = nullptr;
  auto find_in = [&](const Family& f) {
    for (const auto& p : f.policies)
      if (named == nullptr && p.name == name) named = &p;
  };
  if (const Family* own = family_of(env)) find_in(*own);
  for (const auto& f : families()) find_in(f);
  std::unique_ptr<agents::Policy> policy;
  if (name == "random")
    policy = std::make_unique<RandomPolicy>(env.spec().action_space, seed);
  else if (named != nullptr)
    policy = named->make(env, seed);
  else
    throw std::invalid_argument("unknown policy '" + name + "'; available: " + policy_names());
  return supervised ? supervise(std::move(policy), env) : std::move(policy);
}

std::unique_ptr<VideoOverlay> make_overlay(Env& env) {
  const Family* f = family_of(env);
  return f != nullptr && f->overlay ? f->overlay(env) : nullptr;
}

std::unique_ptr<TrajectoryPlot> make_trajectory_plot(Env& env) {
  const Family* f = family_of(env);
  if (f == nullptr || !f->trajectory_plot)
    throw std::invalid_argument("--trajectory-plot needs " + families_with([](const Family& g) {
                                  return bool(g.trajectory_plot);
                                }) +
                                " (" + env.spec().id + " is not one)");
  return f->trajectory_plot(env);
}

std::string property_file(const std::string& id) {
  const Family* f = family_of(id);
  if (f == nullptr) return "";
  const auto at = f->property_files.find(id);
  return at == f->property_files.end() ? "" : at->second;
}

std::vector<std::string> envs_with_property_files() {
  std::vector<std::string> ids;
  for (const auto& f : families())
    for (const auto& [id, path] : f.property_files) ids.push_back(id);
  return ids;
}

}  // namespace surgym::envs::suite
