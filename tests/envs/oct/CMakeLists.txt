# --- OCT scanning: the scene and the camera detection ---------------------------------------
# The detection tests render the endoscope camera (EGL) across the lighting range.
surgym_test(oct_scene_test SOURCES oct_scene_test.cc detection_test.cc LIBS surgym_oct_scene)
