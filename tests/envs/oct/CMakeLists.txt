# --- OCT scanning: the scene and the camera detection ---------------------------------------
# The detection tests render the endoscope camera (EGL) across the lighting range. The tests are
# named oct_scene.<suite>.<test> (ctest -R oct).
add_executable(oct_scene_test oct_scene_test.cc detection_test.cc)
surgym_target(oct_scene_test)
target_link_libraries(oct_scene_test PRIVATE surgym_oct_scene GTest::gtest GTest::gtest_main)
gtest_discover_tests(oct_scene_test DISCOVERY_TIMEOUT 60 TEST_PREFIX "oct_scene.")
