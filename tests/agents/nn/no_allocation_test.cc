// Forward and backward passes allocate nothing once their buffers have their sizes. Eigen
// allocates through std::malloc (not operator new), so this binary replaces malloc and its
// relatives with counting wrappers around glibc's own; libstdc++'s operator new lands here too.
// AddressSanitizer replaces malloc itself: CMake leaves this test out of sanitizer builds.
#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstddef>
#include <cstdlib>
#include <filesystem>
#include <span>
#include <vector>

#include "agents/a3c/a3c.h"
#include "agents/bc/bc_learner.h"
#include "agents/demos/record.h"
#include "agents/nn/conv2d.h"
#include "agents/nn/gemm.h"
#include "agents/nn/layer.h"
#include "agents/nn/lstm.h"
#include "agents/ppo/ppo.h"
#include "common/rng.h"
#include "tests/agents/toy_env.h"

extern "C" {
void* __libc_malloc(std::size_t size);
void* __libc_calloc(std::size_t count, std::size_t size);
void* __libc_realloc(void* pointer, std::size_t size);
void* __libc_memalign(std::size_t alignment, std::size_t size);
void __libc_free(void* pointer);
}

namespace {
std::atomic<std::size_t> allocations{0};
}  // namespace

extern "C" {
void* malloc(std::size_t size) noexcept {
  allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_malloc(size);
}
void* calloc(std::size_t count, std::size_t size) noexcept {
  allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_calloc(count, size);
}
void* realloc(void* pointer, std::size_t size) noexcept {
  allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_realloc(pointer, size);
}
void* memalign(std::size_t alignment, std::size_t size) noexcept {
  allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_memalign(alignment, size);
}
void* aligned_alloc(std::size_t alignment, std::size_t size) noexcept {
  allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_memalign(alignment, size);
}
int posix_memalign(void** out, std::size_t alignment, std::size_t size) noexcept {
  allocations.fetch_add(1, std::memory_order_relaxed);
  if (alignment % sizeof(void*) != 0 || (alignment & (alignment - 1)) != 0) return EINVAL;
  void* pointer = __libc_memalign(alignment, size);
  if (!pointer) return ENOMEM;
  *out = pointer;
  return 0;
}
void free(void* pointer) noexcept { __libc_free(pointer); }
}

namespace surgym::agents::nn {
namespace {

// Allocations made by f() the second time it runs (the first sizes every buffer).
template <class F>
std::size_t allocations_after_warm_up(F&& f) {
  f();
  const std::size_t before = allocations.load();
  f();
  return allocations.load() - before;
}

Matrix filled(Eigen::Index rows, Eigen::Index cols, std::uint64_t seed) {
  common::Rng rng(seed);
  Matrix m(rows, cols);
  for (Eigen::Index k = 0; k < m.size(); ++k) m.data()[k] = static_cast<float>(rng.normal());
  return m;
}

// Forward and backward (with dx) of `layer` at `batch`, run twice.
std::size_t layer_allocations(Layer& layer, int batch) {
  std::vector<float> params(layer.parameter_count()), grads(params.size());
  layer.bind(params.data(), grads.data());
  common::Rng rng(1);
  layer.initialize(rng);
  const Matrix x = filled(layer.input_size(), batch, 2);
  const Matrix dy = filled(layer.output_size(), batch, 3);
  Matrix y, scratch, dx;
  return allocations_after_warm_up([&] {
    layer.forward(x, y, scratch);
    layer.backward(x, y, dy, scratch, &dx);
    layer.backward(x, y, dy, scratch, nullptr);
  });
}

TEST(NoAllocation, TheCounterSeesAllocations) {
  const std::size_t before = allocations.load();
  void* p = std::malloc(64);
  EXPECT_GT(allocations.load(), before);
  std::free(p);
  const std::size_t eigen_before = allocations.load();
  {
    Matrix m(100, 100);
    m.setZero();
    EXPECT_EQ(m(1, 1), 0.0f);
  }
  EXPECT_GT(allocations.load(), eigen_before);
  const std::size_t product_before = allocations.load();
  // Eigen's own product packs large operands into malloc'd buffers: what gemm() avoids.
  const Matrix a = filled(512, 512, 4), b = filled(512, 512, 5);
  Matrix c(512, 512);
  const std::size_t built = allocations.load();
  c.noalias() = a * b;
  EXPECT_GT(allocations.load(), built);
  EXPECT_GT(built, product_before);
}

TEST(NoAllocation, Gemm) {
  const Matrix a = filled(512, 512, 4), b = filled(512, 300, 5);
  Matrix c(512, 300), d(512, 512);
  EXPECT_EQ(allocations_after_warm_up([&] {
              gemm(a, false, b, false, c, false);
              gemm(a, true, b, false, c, true);
              gemm(c, false, b, true, d, false);
              gemm(c, true, c, false, d.topLeftCorner(300, 300), true);
            }),
            0u);
}

TEST(NoAllocation, LinearAtSmallSizes) {
  // Small enough for Eigen's product to pack on the stack (see below).
  Linear layer(64, 32, 1.0f);
  EXPECT_EQ(layer_allocations(layer, 16), 0u);
}

// Eigen's own product mallocs its packing buffers above 128 KiB; Linear runs on gemm().
TEST(NoAllocation, LinearAtEncoderSize) {
  Linear layer(14 * 14 * 32, 128, 1.0f);
  EXPECT_EQ(layer_allocations(layer, 64), 0u);
}

TEST(NoAllocation, ReluAndTanh) {
  Relu relu(1000);
  Tanh tanh(1000);
  EXPECT_EQ(layer_allocations(relu, 32), 0u);
  EXPECT_EQ(layer_allocations(tanh, 32), 0u);
}

TEST(NoAllocation, Conv2dAtEncoderSizes) {
  Conv2d first(128, 128, 3, 16, 8, 4, 1.0f);
  Conv2d second(31, 31, 16, 32, 4, 2, 1.0f);
  EXPECT_EQ(layer_allocations(first, 8), 0u);
  EXPECT_EQ(layer_allocations(second, 8), 0u);
}

TEST(NoAllocation, Conv2dScratchIsTheSameForEveryBatch) {
  Conv2d conv(31, 31, 16, 32, 4, 2, 1.0f);
  std::vector<float> params(conv.parameter_count()), grads(params.size());
  conv.bind(params.data(), grads.data());
  common::Rng rng(1);
  conv.initialize(rng);
  const Matrix x = filled(conv.input_size(), 8, 2);
  Matrix y, scratch;
  conv.forward(x, y, scratch);
  const Matrix one = x.leftCols(1);
  Matrix y_one;
  conv.forward(one, y_one, scratch);  // sizes y_one
  const std::size_t before = allocations.load();
  conv.forward(x, y, scratch);
  conv.forward(one, y_one, scratch);
  EXPECT_EQ(allocations.load() - before, 0u);
}

TEST(NoAllocation, Lstm) {
  const int input = 128, hidden = 128, steps = 8, batch = 16;
  Lstm lstm(input, hidden);
  std::vector<float> params(lstm.parameter_count()), grads(params.size());
  lstm.bind(params.data(), grads.data());
  common::Rng rng(1);
  lstm.initialize(rng);
  const Matrix xs = filled(input, steps * batch, 2);
  const Matrix dhs = filled(hidden, steps * batch, 3);
  const Matrix h0 = filled(hidden, batch, 4), c0 = filled(hidden, batch, 5);
  std::vector<float> starts(steps * batch, 0.0f);
  starts[3 * batch + 2] = 1.0f;
  Matrix hs, dxs;
  Lstm::Workspace ws;
  EXPECT_EQ(allocations_after_warm_up([&] {
              lstm.forward(xs, starts, h0, c0, batch, hs, ws);
              lstm.backward(dhs, ws, &dxs);
              lstm.backward(dhs, ws, nullptr);
            }),
            0u);
}

// A whole PPO / L-PPO iteration (rollout with env steps, GAE, minibatch updates) of an MLP and
// of a recurrent policy on Target-v0, after a warm-up iteration.
TEST(NoAllocation, PpoCollectAndUpdate) {
  for (const int lstm : {0, 8}) {
    ppo::Config p;
    p.algo = "lppo";
    p.num_envs = 4;
    p.num_steps = 32;
    p.minibatch_size = 32;
    p.bptt = 8;
    p.lstm = lstm;
    p.total_steps = 4 * 32 * 10;
    envs::VectorEnv vector(testing::toy_registry().factory("Target-v0", {{"cost", "1"}}), 4);
    ppo::Ppo algo(p, vector.spec(), 1);
    algo.start(vector);
    EXPECT_EQ(allocations_after_warm_up([&] {
                algo.collect(vector);
                algo.update();
              }),
              0u)
        << "lstm " << lstm;
  }
}

// The same with the reward critic on the policy's inputs and the cost critic in a body of its
// own (reward_critic_state = false): Target-v0's target taken as critic-only state (the spec's
// observation as Dict(position, critic_state), the same buffer).
TEST(NoAllocation, PpoCollectAndUpdateWithSplitCritics) {
  ppo::Config p;
  p.algo = "lppo";
  p.num_envs = 4;
  p.num_steps = 32;
  p.minibatch_size = 32;
  p.total_steps = 4 * 32 * 10;
  p.reward_critic_state = false;
  envs::VectorEnv vector(testing::toy_registry().factory("Target-v0", {{"cost", "1"}}), 4);
  envs::EnvSpec spec = vector.spec();
  spec.observation_space =
      envs::Space::dict({{"position", envs::Space::box({1}, -10, 10)},
                         {ActorCritic::kCriticState, envs::Space::box({1}, -10, 10)}});
  ppo::Ppo algo(p, spec, 1);
  ASSERT_NE(algo.network().architecture().find("cost_critic="), std::string::npos);
  algo.start(vector);
  EXPECT_EQ(allocations_after_warm_up([&] {
              algo.collect(vector);
              algo.update();
            }),
            0u);
}

// A whole A3C collect (every worker's segments: env steps, back-propagation, the shared Adam
// step) of a recurrent and an MLP network on Target-v0, one worker thread.
TEST(NoAllocation, A3cCollectAndUpdate) {
  for (const int lstm : {0, 8}) {
    a3c::Config c;
    c.num_envs = 2;
    c.num_steps = 16;
    c.hidden = "16";
    c.lstm = lstm;
    envs::VectorEnv vector(testing::toy_registry().factory("Target-v0", {}), 2);
    a3c::A3c algo(c, vector.spec(), 1);
    algo.start(vector);
    EXPECT_EQ(allocations_after_warm_up([&] {
                algo.collect(vector);
                algo.update();
              }),
              0u)
        << "lstm " << lstm;
  }
}

}  // namespace
}  // namespace surgym::agents::nn

namespace surgym::agents::bc {
namespace {

// An epoch of behavioural cloning from a file (train minibatches, the validation pass with its
// smaller last batch), MLP and LSTM, after a warm-up epoch.
TEST(NoAllocation, BcLearnerUpdate) {
  const auto dir =
      std::filesystem::temp_directory_path() / ("surgym_no_alloc_bc_" + std::to_string(getpid()));
  std::filesystem::create_directories(dir);
  const auto env = testing::toy_registry().make("Target-v0", {});
  demos::DemoSet set = demos::demo_header(*env);
  class Right : public Policy {
    void act(const ObservationBatch&, std::span<double> action) override { action[0] = 2; }
    std::string in_control() const override { return "right"; }
  } right;
  demos::record_demos(*env, right, {.episodes = 40, .seed = 0},
                      [&](int, const demos::DemoEpisode& e) { set.episodes.push_back(e); });
  demos::write_demos(dir / "right.h5", set);
  for (const int lstm : {0, 8}) {
    LearnerConfig c;
    c.demos = (dir / "right.h5").string();
    c.minibatch_size = 24;
    c.bptt = 4;
    c.lstm = lstm;
    c.validation_fraction = 0.3;
    c.patience = 0;
    BcLearner learner(c, env->spec(), 1);
    EXPECT_EQ(nn::allocations_after_warm_up([&] { learner.update(); }), 0u) << "lstm " << lstm;
  }
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace surgym::agents::bc
