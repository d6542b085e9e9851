# --- Simulated OCT: the scanner's B-scans and the tissue classifier ---------------------------
surgym_test(oct_scan_test SOURCES oct_scanner_test.cc tissue_classifier_test.cc
  LIBS surgym_oct_scan surgym_colon_model ${OpenCV_LIBS})
target_compile_definitions(oct_scan_test PRIVATE SURGYM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
