# Formal verification of ReLU MLP policies: bounds on input boxes, optimised slopes, ReLU and
# input splits, PGD attacks, property files.
add_library(surgym_verify relu_network.cc property.cc verifier.cc crown.cc)
surgym_target(surgym_verify)
target_link_libraries(surgym_verify PUBLIC surgym_nn nlohmann_json::nlohmann_json)
