#include "envs/oct/policies.h"

#include <algorithm>
#include <stdexcept>

#include "envs/oct/hqp_controller.h"
#include "envs/oct/oct_env.h"

namespace surgym::envs::oct {
namespace {

class HqpPolicy : public agents::Policy {
 public:
  explicit HqpPolicy(OctScanEnv& env) : env_(env), controller_(env.kinematics()) {}

  void reset(int) override { controller_.reset(); }
  void act(const agents::ObservationBatch& obs, std::span<double> actions) override {
    if (obs.count != 1)
      throw std::invalid_argument("hqp: acts on its own OctScan-v0 env, one slot, not " +
                                  std::to_string(obs.count));
    HqpInputs in;
    in.q_e = env_.q_e();
    in.q_r = env_.q_r();
    const auto& d = env_.detections();
    in.lumen_found = d.lumen.found;
    in.lumen_x = d.lumen.x;
    in.lumen_y = d.lumen.y;
    in.polyp_found = d.polyp.found;
    in.polyp_x = d.polyp.x;
    in.polyp_y = d.polyp.y;
    in.probe_visible = env_.probe_visible();
    in.probe_x = env_.probe_image()[0];
    in.probe_y = env_.probe_image()[1];
    const auto& c = env_.contact();
    in.tissue_seen = c.tissue_seen;
    in.oct_distance = c.distance;
    in.contact_share = c.contact_share;
    in.contact_direction = c.direction;
    in.assessed = env_.classified();
    const auto& qdot = controller_.step(in);
    const auto& speed = env_.kinematics().max_speed();
    for (int k = 0; k < kDofs; ++k) actions[k] = std::clamp(qdot[k] / speed[k], -1.0, 1.0);
  }
  std::string in_control() const override {
    return std::string("hqp ") + subtask_name(controller_.subtask());
  }

 private:
  OctScanEnv& env_;
  HqpController controller_;
};

}  // namespace

std::unique_ptr<agents::Policy> make_hqp_policy(Env& env, std::uint64_t) {
  auto* oct = dynamic_cast<OctScanEnv*>(&env.unwrapped());
  if (oct == nullptr)
    throw std::invalid_argument("policy 'hqp' drives OctScan-v0, not " + env.spec().id);
  return std::make_unique<HqpPolicy>(*oct);
}

}  // namespace surgym::envs::oct
