# --- Simulated OCT: the scanner's B-scans and the tissue classifier ---------------------------
surgym_test(oct_scan_test SOURCES oct_scanner_test.cc tissue_classifier_test.cc
  LIBS surgym_oct_scan ${OpenCV_LIBS})
# The speed test scans a committed colon preset.
target_compile_definitions(oct_scan_test PRIVATE SURGYM_MODELS_DIR="${PROJECT_SOURCE_DIR}/models")
# Its own binary: it replaces the global operator new to count allocations.
surgym_test(oct_no_allocation_test SOURCES oct_no_allocation_test.cc LIBS surgym_oct_scan)
