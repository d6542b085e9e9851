// OctScan-v0's video overlay (`surgym video`): on the endoscope camera, the detected lumen
// (green) and polyp (yellow) and the image centre; on the B-scan, the OCT's distance and contact,
// the scene's phase, the assessed B-scans and pullbacks, and the classification once made.
#pragma once

#include <memory>

#include "envs/core/env.h"
#include "envs/suite/family.h"

namespace surgym::envs::oct {

// Throws std::invalid_argument when `env` is not OctScan-v0.
std::unique_ptr<suite::VideoOverlay> make_video_overlay(Env& env);

}  // namespace surgym::envs::oct
