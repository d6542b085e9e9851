#include "agents/nn/tensor.h"

#include <Eigen/Core>

namespace surgym::agents::nn {

void fix_eigen_blocking() {
  // Typical x86 sizes (32 KiB L1d, 1 MiB L2, 32 MiB L3); any fixed choice gives determinism.
  Eigen::setCpuCacheSizes(32 * 1024, 1024 * 1024, 32 * 1024 * 1024);
}

}  // namespace surgym::agents::nn
