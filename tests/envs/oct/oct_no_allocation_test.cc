// A B-scan, its analysis, the contact measure and the Cartesian view must not touch the heap:
// every operator new in this binary is counted.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "envs/oct/tissue_classifier.h"
#include "tests/envs/oct/oct_scene.h"

namespace {
std::atomic<long> allocations{0};
void* counted_malloc(std::size_t size) {
  allocations.fetch_add(1, std::memory_order_relaxed);
  return std::malloc(size ? size : 1);
}
}  // namespace

// The replaced new/delete pair is malloc/free; GCC cannot see that the replacements match.
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
void* operator new(std::size_t size) {
  if (void* p = counted_malloc(size)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size) { return operator new(size); }
void* operator new(std::size_t size, const std::nothrow_t&) noexcept {
  return counted_malloc(size);
}
void* operator new[](std::size_t size, const std::nothrow_t&) noexcept {
  return counted_malloc(size);
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { std::free(p); }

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
    const long before = allocations.load();
    double sink = 0;
    for (int i = 0; i < 5; ++i) {
      scanner.scan(scene.data.get(), testing::origin_probe(), b);
      sink += classifier.analyse(b.image).band_share;
      sink += classifier.contact().distance;
      view.render(b.image, cartesian);
    }
    EXPECT_EQ(allocations.load() - before, 0);
    EXPECT_GT(sink, 0);  // the calls did their work
  }
}

}  // namespace
}  // namespace surgym::envs::oct
