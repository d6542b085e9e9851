# --- Simulated OCT: the side-looking rotating probe's radial B-scans and the tissue classifier ---
add_library(surgym_oct_scan STATIC oct_scanner.cc tissue_classifier.cc)
surgym_target(surgym_oct_scan)
target_link_libraries(surgym_oct_scan PUBLIC surgym_envs_core)
