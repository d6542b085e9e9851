# The OCT family's tests, named oct.<Suite>.<Test> so that `ctest -R oct` selects them.
surgym_test(oct_kinematics_test SOURCES endoscope_kinematics_test.cc LIBS surgym_oct_core
            PREFIX "oct.")
# Debian's Ipopt is the QP test's oracle only: nothing else links it.
pkg_check_modules(IPOPT REQUIRED IMPORTED_TARGET ipopt)
surgym_test(oct_qp_test SOURCES qp_solver_test.cc qp_ipopt_test.cc
            LIBS surgym_oct_core PkgConfig::IPOPT PREFIX "oct.")
# Own binaries: they replace the global operator new to count allocations.
surgym_test(oct_alloc_test SOURCES no_allocation_test.cc LIBS surgym_oct_core PREFIX "oct.")
surgym_test(oct_no_allocation_test SOURCES oct_no_allocation_test.cc LIBS surgym_oct_scan
            PREFIX "oct.")

# The scanner's B-scans and the tissue classifier; the speed test scans a committed colon preset.
surgym_test(oct_scan_test SOURCES oct_scanner_test.cc tissue_classifier_test.cc
            LIBS surgym_oct_scan ${OpenCV_LIBS} PREFIX "oct.")
target_compile_definitions(oct_scan_test PRIVATE SURGYM_MODELS_DIR="${PROJECT_SOURCE_DIR}/models")

# The scene and the camera detection; the detection tests render the endoscope camera (EGL)
# across the lighting range.
surgym_test(oct_scene_test SOURCES oct_scene_test.cc detection_test.cc LIBS surgym_oct_scene
            PREFIX "oct.")

# The env and its HQP controller (renders the endoscope camera; 2,450 controller steps). Release
# only, to keep CI's ASan pass within its time: the sanitizers still run the scene, scanner,
# classifier, kinematics and QP tests above, which hold the family's buffers.
surgym_test(oct_env_test SOURCES oct_env_test.cc LIBS surgym_oct_family PREFIX "oct."
            LABELS release-only)
