#include "envs/tissue/policies.h"

#include <cmath>
#include <cstring>
#include <stdexcept>
#include <vector>

#include "common/rng.h"
#include "envs/tissue/tissue_env.h"

namespace surgym::envs::tissue {
namespace {

// Within this distance of the tumour's centre the EE has passed through the fat over it (the
// fat rests on the tumour), so it holds it: the retract env's expert, which does not observe the
// grasp, lifts.
constexpr double kHeldDistance = Layout::kTumourRadius + 0.002;
// Horizontal distance to the tumour at which the descent starts.
constexpr double kAboveTolerance = 0.001;

class Expert : public agents::Policy {
 public:
  Expert(Variant variant, std::uint64_t seed) : variant_(variant), rng_(seed) {}

  void reset(int slot) override {
    if (static_cast<std::size_t>(slot) < lifting_.size()) lifting_[slot] = false;
  }

  void act(const agents::ObservationBatch& obs, std::span<double> actions) override {
    if (lifting_.size() < static_cast<std::size_t>(obs.count)) lifting_.resize(obs.count, false);
    const int n = variant_ == Variant::kSafe ? 3 : 4;
    for (int i = 0; i < obs.count; ++i) act_slot(obs.slot(i).data(), i, &actions[n * i]);
  }

  std::string in_control() const override {
    return !lifting_.empty() && lifting_[0] ? "expert: lift" : "expert: approach";
  }

 private:
  void act_slot(const std::byte* data, int slot, double* action) {
    float o[11];
    std::memcpy(o, data, sizeof(float) * (variant_ == Variant::kSafe ? 8 : 11));
    // Positions back in metres (the observation normalises them to the workspace box).
    auto metres = [](const float* v, double* out) {
      for (int k = 0; k < 3; ++k)
        out[k] = Layout::kWorkLow[k] + v[k] * (Layout::kWorkHigh[k] - Layout::kWorkLow[k]);
    };
    double p[3], goal[3];
    if (variant_ == Variant::kSafe) {
      metres(o + 1, p);
      lifting_[slot] = o[0] > 0.5;
      metres(o + 4, goal);  // p_i: the tumour, then the target
    } else {
      metres(o, p);
      double q[3];
      metres(o + 3, q);
      const double d =
          std::sqrt(std::pow(p[0] - q[0], 2) + std::pow(p[1] - q[1], 2) + std::pow(p[2] - q[2], 2));
      if (d < kHeldDistance) lifting_[slot] = true;
      if (lifting_[slot])
        metres(o + 6, goal);
      else
        std::copy(q, q + 3, goal);
    }
    double to[3] = {goal[0], goal[1], goal[2]};
    // The approach: level at the start height until above the tumour, then down.
    if (!lifting_[slot] && std::hypot(goal[0] - p[0], goal[1] - p[1]) > kAboveTolerance)
      to[2] = p[2];
    for (int k = 0; k < 3; ++k) {
      const double delta = to[k] - p[k], half_step = 0.00026;
      action[k] = delta > half_step ? 2 : delta < -half_step ? 0 : 1;
      if (rng_.uniform(0, 1) < kExpertNoise) action[k] = std::floor(rng_.uniform(0, 3));
    }
    if (variant_ == Variant::kRetract) action[3] = 1;  // the jaw closed throughout
  }

  Variant variant_;
  common::Rng rng_;
  std::vector<bool> lifting_;
};

}  // namespace

std::unique_ptr<agents::Policy> make_expert_policy(Env& env, std::uint64_t seed) {
  const auto* tissue = dynamic_cast<const TissueEnv*>(&env.unwrapped());
  if (tissue == nullptr)
    throw std::invalid_argument(
        "policy 'expert' drives TissueRetract-v0 and TissueRetractSafe-v0 "
        "only, not " +
        env.spec().id);
  return std::make_unique<Expert>(tissue->variant(), seed);
}

}  // namespace surgym::envs::tissue
