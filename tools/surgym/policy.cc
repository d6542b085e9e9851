#include "tools/surgym/policy.h"

#include <stdexcept>

namespace surgym::tools {
namespace {

// Uniform samples of the action space, from its own seeded stream.
class RandomPolicy : public Policy {
 public:
  RandomPolicy(envs::Space space, std::uint64_t seed) : space_(std::move(space)), rng_(seed) {}
  void act(std::span<const std::byte>, std::span<double> action) override {
    space_.sample(rng_, action);
  }

 private:
  envs::Space space_;
  envs::Rng rng_;
};

}  // namespace

std::unique_ptr<Policy> make_policy(const std::string& name, const envs::EnvSpec& spec,
                                    std::uint64_t seed) {
  if (name == "random") return std::make_unique<RandomPolicy>(spec.action_space, seed);
  throw std::invalid_argument("unknown policy '" + name + "'; available: random");
}

}  // namespace surgym::tools
