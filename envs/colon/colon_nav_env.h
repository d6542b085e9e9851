// ColonNav-v0: deep visuomotor navigation of a capsule endoscope from the rectum to the caecum
// (thesis Ch 5). The policy sees the tip camera's RGB image; it turns the tip, and the tip
// advances at a constant speed only while the lumen is detected in the image.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "common/config.h"
#include "envs/colon/colon_env.h"
#include "envs/core/registry.h"

namespace surgym::envs::colon {

struct ColonNavConfig {
  std::string colon = "C0";  // preset C0..C3 or S0, or a path to a generated colon.xml
  int image_size = 128;      // observation side (pixels)
  bool lens = true;          // vignetting + barrel distortion on the tip camera
  int max_steps = 10000;     // truncation
  double control_dt = 0.05;  // simulated seconds per step
  int substeps = 5;          // physics steps per env step (timestep = control_dt / substeps)
  double speed = 0.01;       // v_end: insertion speed while the lumen is seen (m/s)
  double turn = 0.03;        // alpha: rotation per step and axis (rad)
  double perforation_fraction = 0.6;  // wall displacement / local diameter that perforates
  double abort_fraction = 0.9;        // ... that ends the episode (heavy perforation)
  double start_noise = 0.05;          // random initial yaw/pitch/roll, uniform +- (rad)
  // Renderer distance cull (m), 0 = off. Walls farther than 0.2 m are unlit: culling them
  // changed the 128 px tip image by < 0.01 gray levels on average along C0 (measured).
  double cull_distance = 0.2;
  double fov = 0;  // tip camera's vertical field of view (deg); 0 = the model's (100)

  static const common::ConfigSchema<ColonNavConfig>& schema();
};

class ColonNavEnv : public ColonEnv {
 public:
  explicit ColonNavEnv(const ColonNavConfig& config);
  void encode(Steer steer, std::span<double> action) const override;
  // The capsule advances only while it sees the lumen: aiming 2-3 cm ahead, the dark region
  // leaves the view in C2's bends and the oracle stops there; 4 cm keeps it in view.
  double oracle_lookahead() const override { return 0.04; }

 protected:
  void do_reset(const Options& options, std::span<std::byte> obs, std::span<double> info) override;
  StepResult do_step(std::span<const double> action, std::span<std::byte> obs,
                     std::span<double> info) override;

 private:
  void write_info(std::span<double> info, bool perforation_event, bool ended, bool success);

  ColonNavConfig config_;
  // Episode bookkeeping for the metrics of Table 5.1.
  struct Episode {
    int steps = 0, first_motion = -1, perforations = 0, detected_steps = 0, jerk_samples = 0;
    bool perforating = false;
    double path = 0, ld_sum = 0, jerk_sq_sum = 0;
    double history[3][3] = {};  // the last tip positions, newest first
  } episode_;
};

// Adds ColonNav-v0 to a registry.
void register_colon_nav(Registry& registry);

}  // namespace surgym::envs::colon
