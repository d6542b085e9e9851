find_package(Eigen3 3.4 REQUIRED NO_MODULE)

add_library(surgym_nn tensor.cc layer.cc sequential.cc distributions.cc optimizer.cc normalizer.cc
  checkpoint.cc checkpoint_sections.cc actor_critic.cc gemm.cc conv2d.cc lstm.cc network_params.cc
  nnet_export.cc)
surgym_target(surgym_nn)
target_link_libraries(surgym_nn PUBLIC Eigen3::Eigen surgym_common surgym_envs_core nlohmann_json::nlohmann_json)
