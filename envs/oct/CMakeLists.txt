# The OCT family (thesis Ch 7).
# surgym_oct_core: the endoscope and probe kinematics and the dense QP solver of the hierarchical
# controller; pure math on Eigen, no MuJoCo.
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
add_library(surgym_oct_core STATIC endoscope_kinematics.cc qp_solver.cc qp_bench.cc)
surgym_target(surgym_oct_core)
target_link_libraries(surgym_oct_core PUBLIC Eigen3::Eigen surgym_common)

# surgym_oct_scan: the side-looking rotating probe's radial B-scans and the tissue classifier.
add_library(surgym_oct_scan STATIC oct_scanner.cc tissue_classifier.cc)
surgym_target(surgym_oct_scan)
target_link_libraries(surgym_oct_scan PUBLIC surgym_envs_core)

# surgym_oct_scene: the colon section with its polyp, the endoscope and the probe as MJCF written here
# (oct_scene), and the lumen and polyp found in the endoscope camera's image (detection).
add_library(surgym_oct_scene STATIC oct_scene.cc detection.cc)
surgym_target(surgym_oct_scene)
# surgym_colon: the mucosa texture (colon_generator.h) and the lumen detector.
target_link_libraries(surgym_oct_scene PUBLIC surgym_colon surgym_render)

# Writes docs/envs/oct_scene.png (the camera view with its detections, and the overview).
add_executable(oct_scene_png oct_scene_png.cc)
surgym_target(oct_scene_png)
target_link_libraries(oct_scene_png PRIVATE surgym_oct_scene)

# The env OctScan-v0 and the hierarchical QP controller.
add_library(surgym_oct STATIC oct_env.cc hqp_controller.cc)
surgym_target(surgym_oct)
target_link_libraries(surgym_oct PUBLIC surgym_oct_core surgym_oct_scan surgym_oct_scene)

# The family's registration (envs/suite/family.h) and its scripted controller.
add_library(surgym_oct_family STATIC register.cc policies.cc overlays.cc)
surgym_target(surgym_oct_family)
target_link_libraries(surgym_oct_family PUBLIC surgym_oct surgym_agents_core)
