# --- OCT scanning (thesis Ch 7): the scene and the camera detection ------------------------
# The colon section with its polyp, the endoscope and the probe as MJCF written here
# (oct_scene), and the lumen and polyp found in the endoscope camera's image (detection).
add_library(surgym_oct_scene STATIC oct_scene.cc detection.cc)
surgym_target(surgym_oct_scene)
# surgym_colon: the mucosa texture (colon_generator.h) and the lumen detector.
target_link_libraries(surgym_oct_scene PUBLIC surgym_colon surgym_render)

# Writes docs/envs/oct_scene.png (the camera view with its detections, and the overview).
add_executable(oct_scene_png oct_scene_png.cc)
surgym_target(oct_scene_png)
target_link_libraries(oct_scene_png PRIVATE surgym_oct_scene)
