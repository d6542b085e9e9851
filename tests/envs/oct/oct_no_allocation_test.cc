// A B-scan, its analysis, the contact measure and the Cartesian view must not touch the heap:
// every operator new in this binary is counted.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "envs/oct/tissue_classifier.h"
#include "tests/counting_new.h"
#include "tests/envs/oct/oct_scene.h"

namespace surgym::envs::oct {
namespace {

TEST(OctNoAllocation, ScanAnalyseContactAndView) {
  for (const RayMethod method : {RayMethod::kCulled, RayMethod::kMjRay}) {
    testing::Scene scene(testing::polyp_scene(4e-3, 3e-3, 2.2e-3));
    OctScannerConfig config;
    config.ray_method = method;
    OctScanner scanner(scene.model.get(), config, TissueMap(scene.model.get()), 1);
    BScan b = scanner.make_bscan();
    TissueClassifier classifier(config);
    CartesianView view(config, 128);
    std::vector<std::uint8_t> cartesian(128 * 128);
    const long before = surgym::testing::allocations();
    double sink = 0;
    for (int i = 0; i < 5; ++i) {
      scanner.scan(scene.data.get(), testing::origin_probe(), b);
      sink += classifier.analyse(b.image).band_share;
      sink += classifier.contact().distance;
      view.render(b.image, cartesian);
    }
    EXPECT_EQ(surgym::testing::allocations() - before, 0);
    EXPECT_GT(sink, 0);  // the calls did their work
  }
}

}  // namespace
}  // namespace surgym::envs::oct
