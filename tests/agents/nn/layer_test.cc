// The layers of agents/nn one by one: forward passes against direct reference implementations,
// backward passes against finite differences (parameters and inputs), shapes, initialisation
// and determinism; and the products they are built on.
#include "agents/nn/layer.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <memory>
#include <ostream>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "agents/nn/conv2d.h"
#include "agents/nn/gemm.h"
#include "agents/nn/lstm.h"
#include "tests/agents/nn/gradient_check.h"

namespace surgym::agents::nn {
namespace {

using Eigen::Index;
using testing::check_gradient;
using testing::GradientCheckOptions;
using testing::random_normal;
using testing::weighted_sum;

using MatrixD = Eigen::MatrixXd;

// Binds `layer` to zeroed arrays, initialises it and adds noise to every parameter (so that
// biases are not zero and weights not exactly orthogonal).
void set_up(Layer& layer, std::vector<float>& params, std::vector<float>& grads,
            std::uint64_t seed) {
  params.assign(layer.parameter_count(), 0.0f);
  grads.assign(layer.parameter_count(), 0.0f);
  layer.bind(params.data(), grads.data());
  common::Rng rng(seed);
  layer.initialize(rng);
  for (float& p : params) p += 0.1f * static_cast<float>(rng.normal());
}

// dL/dparams and dL/dx of L = sum(layer(x) .* R) against finite differences.
void check_layer_gradients(Layer& layer, Matrix x, const GradientCheckOptions& options = {}) {
  std::vector<float> params, grads;
  set_up(layer, params, grads, 7);
  common::Rng rng(8);
  Matrix y, scratch, dx;
  layer.forward(x, y, scratch);
  ASSERT_EQ(y.rows(), layer.output_size());
  ASSERT_EQ(y.cols(), x.cols());
  const Matrix r = random_normal(y.rows(), y.cols(), rng);
  layer.backward(x, y, r, scratch, &dx);
  ASSERT_EQ(dx.rows(), x.rows());
  ASSERT_EQ(dx.cols(), x.cols());
  Matrix probe, probe_scratch;
  auto loss = [&] {
    layer.forward(x, probe, probe_scratch);
    return weighted_sum(probe, r);
  };
  if (!params.empty()) {
    EXPECT_TRUE(check_gradient(layer.describe() + " parameters", params.data(), grads.data(),
                               params.size(), loss, options));
  }
  EXPECT_TRUE(check_gradient(layer.describe() + " input", x.data(), dx.data(),
                             static_cast<std::size_t>(x.size()), loss, options));
}

// Inputs at least `margin` away from 0, so that a ReLU's kink is never crossed by a probe.
Matrix away_from_zero(Index rows, Index cols, float margin, common::Rng& rng) {
  Matrix x = random_normal(rows, cols, rng);
  for (Index k = 0; k < x.size(); ++k) {
    float& v = x.data()[k];
    v += v < 0 ? -margin : margin;
  }
  return x;
}

// The gradients added by backward, and dx, for fixed x and dy.
struct Backward {
  std::vector<float> grads;
  Matrix dx;
};
Backward run_backward(Layer& layer, std::vector<float>& grads, const Matrix& x, const Matrix& dy,
                      bool want_dx) {
  Matrix y, scratch;
  layer.forward(x, y, scratch);
  Backward out;
  layer.backward(x, y, dy, scratch, want_dx ? &out.dx : nullptr);
  out.grads = grads;
  return out;
}

// ---------------------------------------------------------------------------------------------
// The checker itself.

TEST(GradientCheck, FailsOnAWrongGradient) {
  Linear layer(4, 3, 1.0f);
  std::vector<float> params, grads;
  set_up(layer, params, grads, 1);
  common::Rng rng(2);
  const Matrix x = random_normal(4, 2, rng), r = random_normal(3, 2, rng);
  Matrix y, scratch, dx;
  layer.forward(x, y, scratch);
  layer.backward(x, y, r, scratch, &dx);
  auto loss = [&] {
    layer.forward(x, y, scratch);
    return weighted_sum(y, r);
  };
  ASSERT_TRUE(check_gradient("linear", params.data(), grads.data(), params.size(), loss));
  grads[5] *= 1.05f;
  EXPECT_FALSE(check_gradient("linear", params.data(), grads.data(), params.size(), loss));
  std::vector<float> zeros(params.size(), 0.0f);
  EXPECT_FALSE(check_gradient("zeros", params.data(), zeros.data(), params.size(), loss));
}

// ---------------------------------------------------------------------------------------------
// gemm

TEST(Gemm, MatchesEigenForEveryTransposeAndStride) {
  common::Rng rng(3);
  const int sizes[][3] = {{1, 1, 1}, {3, 5, 7}, {24, 4, 16}, {37, 29, 65}, {130, 70, 300}};
  for (const auto& [m, n, k] : sizes) {
    for (int flags = 0; flags < 8; ++flags) {
      const bool ta = flags & 1, tb = flags & 2, accumulate = flags & 4;
      // Operands and result inside taller matrices: outer stride != rows.
      Matrix a_store = random_normal((ta ? k : m) + 3, ta ? m : k, rng);
      Matrix b_store = random_normal((tb ? n : k) + 2, tb ? k : n, rng);
      Matrix c_store = random_normal(m + 5, n, rng);
      const auto a = a_store.topRows(ta ? k : m);
      const auto b = b_store.topRows(tb ? n : k);
      MatrixD opa = a.cast<double>(), opb = b.cast<double>();
      if (ta) opa.transposeInPlace();
      if (tb) opb.transposeInPlace();
      MatrixD expected = opa * opb;
      if (accumulate) expected += c_store.topRows(m).cast<double>();
      const Matrix below = c_store.bottomRows(5);
      gemm(a, ta, b, tb, c_store.topRows(m), accumulate);
      const double error = (c_store.topRows(m).cast<double>() - expected).cwiseAbs().maxCoeff();
      EXPECT_LT(error, 1e-4 * std::sqrt(double(k)) * 4)
          << m << "x" << n << "x" << k << " flags " << flags;
      EXPECT_EQ(c_store.bottomRows(5), below) << "wrote outside the result";
    }
  }
}

TEST(Gemm, IsBitIdenticalToEigensProduct) {
  // Same kernel, same blocking: switching a layer to gemm() changes no result.
  fix_eigen_blocking();
  common::Rng rng(4);
  const Matrix a = random_normal(128, 700, rng), b = random_normal(700, 64, rng);
  Matrix expected(128, 64), c(128, 64);
  expected.noalias() = a * b;
  gemm(a, false, b, false, c, false);
  EXPECT_EQ(c, expected);
}

// ---------------------------------------------------------------------------------------------
// Linear, Relu, Tanh

TEST(Linear, DescribesAndShapes) {
  Linear layer(5, 3, 1.0f);
  EXPECT_EQ(layer.describe(), "linear(5,3)");
  EXPECT_EQ(layer.parameter_count(), 5u * 3u + 3u);
  std::vector<float> params, grads;
  set_up(layer, params, grads, 1);
  Matrix x = Matrix::Ones(5, 4), y, scratch;
  layer.forward(x, y, scratch);
  EXPECT_EQ(y.rows(), 3);
  EXPECT_EQ(y.cols(), 4);
}

TEST(Linear, GradientsMatchFiniteDifferences) {
  common::Rng rng(11);
  Linear layer(6, 4, 1.0f);
  check_layer_gradients(layer, random_normal(6, 3, rng));
  Linear single(3, 1, 1.0f);
  check_layer_gradients(single, random_normal(3, 1, rng));
}

TEST(Relu, GradientsMatchFiniteDifferences) {
  common::Rng rng(12);
  Relu layer(7);
  check_layer_gradients(layer, away_from_zero(7, 3, 0.05f, rng));
}

TEST(Tanh, GradientsMatchFiniteDifferences) {
  common::Rng rng(13);
  Tanh layer(7);
  check_layer_gradients(layer, random_normal(7, 3, rng));
}

// ---------------------------------------------------------------------------------------------
// Conv2d

struct ConvShape {
  int in_h, in_w, in_c, out_c, kernel, stride, batch;
};

std::string name_of(const ConvShape& s) {
  return std::to_string(s.in_h) + "x" + std::to_string(s.in_w) + "x" + std::to_string(s.in_c) +
         "_" + std::to_string(s.out_c) + "_k" + std::to_string(s.kernel) + "s" +
         std::to_string(s.stride) + "_b" + std::to_string(s.batch);
}

void PrintTo(const ConvShape& s, std::ostream* os) { *os << name_of(s); }

Conv2d make_conv(const ConvShape& s) {
  return Conv2d(s.in_h, s.in_w, s.in_c, s.out_c, s.kernel, s.stride, 1.0f);
}

// Entry (pixel (y, x), channel c) of HWC sample b.
Index hwc(int y, int x, int c, int width, int channels) {
  return (Index{y} * width + x) * channels + c;
}

// y = conv(x) by the definition, in double.
MatrixD reference_forward(const Conv2d& conv, const ConvShape& s, const Matrix& x) {
  MatrixD y(conv.output_size(), x.cols());
  const auto w = conv.weight();
  const auto b = conv.bias();
  for (Index n = 0; n < x.cols(); ++n)
    for (int oy = 0; oy < conv.out_h(); ++oy)
      for (int ox = 0; ox < conv.out_w(); ++ox)
        for (int o = 0; o < s.out_c; ++o) {
          double sum = b(o);
          for (int ky = 0; ky < s.kernel; ++ky)
            for (int kx = 0; kx < s.kernel; ++kx)
              for (int c = 0; c < s.in_c; ++c) {
                const Index tap = (Index{ky} * s.kernel + kx) * s.in_c + c;
                sum += double{w(o, tap)} *
                       x(hwc(oy * s.stride + ky, ox * s.stride + kx, c, s.in_w, s.in_c), n);
              }
          y(hwc(oy, ox, o, conv.out_w(), s.out_c), n) = sum;
        }
  return y;
}

// dW, db, dx of L = sum(conv(x) .* dy) by the definition, in double.
void reference_backward(const Conv2d& conv, const ConvShape& s, const Matrix& x, const Matrix& dy,
                        MatrixD& dw, Eigen::VectorXd& db, MatrixD& dx) {
  const auto w = conv.weight();
  dw = MatrixD::Zero(w.rows(), w.cols());
  db = Eigen::VectorXd::Zero(s.out_c);
  dx = MatrixD::Zero(x.rows(), x.cols());
  for (Index n = 0; n < x.cols(); ++n)
    for (int oy = 0; oy < conv.out_h(); ++oy)
      for (int ox = 0; ox < conv.out_w(); ++ox)
        for (int o = 0; o < s.out_c; ++o) {
          const double g = dy(hwc(oy, ox, o, conv.out_w(), s.out_c), n);
          db(o) += g;
          for (int ky = 0; ky < s.kernel; ++ky)
            for (int kx = 0; kx < s.kernel; ++kx)
              for (int c = 0; c < s.in_c; ++c) {
                const Index tap = (Index{ky} * s.kernel + kx) * s.in_c + c;
                const Index pixel = hwc(oy * s.stride + ky, ox * s.stride + kx, c, s.in_w, s.in_c);
                dw(o, tap) += g * x(pixel, n);
                dx(pixel, n) += g * w(o, tap);
              }
        }
}

class ConvShapes : public ::testing::TestWithParam<ConvShape> {};

TEST_P(ConvShapes, ForwardAndBackwardMatchTheDefinition) {
  const ConvShape s = GetParam();
  Conv2d conv = make_conv(s);
  std::vector<float> params, grads;
  set_up(conv, params, grads, 21);
  common::Rng rng(22);
  const Matrix x = random_normal(conv.input_size(), s.batch, rng);
  const Matrix dy = random_normal(conv.output_size(), s.batch, rng);
  Matrix y, scratch, dx;
  conv.forward(x, y, scratch);
  ASSERT_EQ(y.rows(), conv.output_size());
  ASSERT_EQ(y.cols(), s.batch);
  const MatrixD expected = reference_forward(conv, s, x);
  const double scale = std::sqrt(double(s.kernel * s.kernel * s.in_c));
  EXPECT_LT((y.cast<double>() - expected).cwiseAbs().maxCoeff(), 1e-5 * scale);

  conv.backward(x, y, dy, scratch, &dx);
  MatrixD dw, dx_expected;
  Eigen::VectorXd db;
  reference_backward(conv, s, x, dy, dw, db, dx_expected);
  const Index weights = dw.size();
  const Eigen::Map<const Matrix> got_dw(grads.data(), dw.rows(), dw.cols());
  const Eigen::Map<const Vector> got_db(grads.data() + weights, s.out_c);
  const double positions = double(conv.out_h()) * conv.out_w() * s.batch;
  EXPECT_LT((got_dw.cast<double>() - dw).cwiseAbs().maxCoeff(), 1e-5 * std::sqrt(positions) * 4);
  EXPECT_LT((got_db.cast<double>() - db).cwiseAbs().maxCoeff(), 1e-5 * std::sqrt(positions) * 4);
  ASSERT_EQ(dx.rows(), x.rows());
  EXPECT_LT((dx.cast<double>() - dx_expected).cwiseAbs().maxCoeff(), 1e-5 * scale);
}

const ConvShape kSmallShapes[] = {
    {6, 7, 1, 2, 3, 1, 2},     // single channel, stride 1
    {9, 9, 3, 4, 3, 2, 3},     // stride 2, overlapping patches
    {10, 8, 2, 3, 4, 2, 2},    // not square
    {12, 12, 3, 2, 4, 4, 2},   // stride = kernel: no overlap
    {11, 10, 3, 2, 3, 3, 2},   // stride leaves the last rows unused
    {5, 5, 2, 3, 5, 1, 3},     // 1x1 output
    {10, 10, 64, 2, 8, 1, 2},  // 4096-float patches: blocks of 16 positions, split across samples
};
// The image encoder's two layers: too large for finite differences.
const ConvShape kEncoderShapes[] = {{128, 128, 3, 16, 8, 4, 2}, {31, 31, 16, 32, 4, 2, 3}};

std::string shape_name(const ::testing::TestParamInfo<ConvShape>& shape) {
  return name_of(shape.param);
}

INSTANTIATE_TEST_SUITE_P(Small, ConvShapes, ::testing::ValuesIn(kSmallShapes), shape_name);
INSTANTIATE_TEST_SUITE_P(Encoder, ConvShapes, ::testing::ValuesIn(kEncoderShapes), shape_name);

class ConvFiniteDifferences : public ::testing::TestWithParam<ConvShape> {};

TEST_P(ConvFiniteDifferences, GradientsMatch) {
  const ConvShape s = GetParam();
  Conv2d conv = make_conv(s);
  common::Rng rng(23);
  // Linear in parameters and inputs alike: a large step costs no accuracy, and it shrinks the
  // effect of float rounding in the loss.
  // Large layers: a sample of the entries (13 shares no factor with the layout's strides).
  const std::size_t every = conv.parameter_count() > 1000 ? 13 : 1;
  check_layer_gradients(conv, random_normal(conv.input_size(), s.batch, rng),
                        GradientCheckOptions{.eps = 5e-2, .every = every});
}

INSTANTIATE_TEST_SUITE_P(Small, ConvFiniteDifferences, ::testing::ValuesIn(kSmallShapes),
                         shape_name);

TEST(Conv2d, DescribesAndShapes) {
  const Conv2d conv(128, 128, 3, 16, 8, 4, 1.0f);
  EXPECT_EQ(conv.describe(), "conv2d(128x128x3,16,k8s4)");
  EXPECT_EQ(conv.out_h(), 31);
  EXPECT_EQ(conv.out_w(), 31);
  EXPECT_EQ(conv.out_c(), 16);
  EXPECT_EQ(conv.input_size(), 128 * 128 * 3);
  EXPECT_EQ(conv.output_size(), 31 * 31 * 16);
  EXPECT_EQ(conv.parameter_count(), 16u * 8 * 8 * 3 + 16);
  const Conv2d second(31, 31, 16, 32, 4, 2, 1.0f);
  EXPECT_EQ(second.describe(), "conv2d(31x31x16,32,k4s2)");
  EXPECT_EQ(second.out_h(), 14);
  EXPECT_EQ(second.output_size(), 14 * 14 * 32);
  const Conv2d wide(9, 20, 2, 5, 3, 2, 1.0f);
  EXPECT_EQ(wide.out_h(), 4);
  EXPECT_EQ(wide.out_w(), 9);
  EXPECT_THROW(Conv2d(4, 8, 1, 2, 5, 1, 1.0f), std::invalid_argument);  // kernel taller
  EXPECT_THROW(Conv2d(8, 8, 1, 2, 3, 0, 1.0f), std::invalid_argument);
}

TEST(Conv2d, BackwardAddsToGradientsAndSkipsDxOnRequest) {
  const ConvShape s{9, 9, 3, 4, 3, 2, 3};
  Conv2d conv = make_conv(s);
  std::vector<float> params, grads;
  set_up(conv, params, grads, 31);
  common::Rng rng(32);
  const Matrix x = random_normal(conv.input_size(), s.batch, rng);
  const Matrix dy = random_normal(conv.output_size(), s.batch, rng);
  const Backward once = run_backward(conv, grads, x, dy, true);
  const Backward twice = run_backward(conv, grads, x, dy, false);
  for (std::size_t k = 0; k < grads.size(); ++k)
    EXPECT_FLOAT_EQ(twice.grads[k], 2 * once.grads[k]) << k;
  EXPECT_EQ(twice.dx.size(), 0);
}

TEST(Conv2d, InitialisesOrthogonalFiltersAndZeroBias) {
  Conv2d conv(12, 12, 3, 8, 4, 2, 1.5f);
  std::vector<float> params(conv.parameter_count(), 1.0f), grads(params.size());
  conv.bind(params.data(), grads.data());
  common::Rng rng(5);
  conv.initialize(rng);
  const MatrixD w = conv.weight().cast<double>();
  EXPECT_TRUE((w * w.transpose()).isApprox(1.5 * 1.5 * MatrixD::Identity(8, 8), 1e-5));
  EXPECT_TRUE(conv.bias().isZero());
}

// ---------------------------------------------------------------------------------------------
// Lstm

struct LstmCase {
  int input, hidden, steps, batch;
  std::vector<float> starts;  // steps * batch
};

// The test case of the gradient checks: sequence 0 starts an episode at step 2, sequence 1 at
// step 0 (h0 ignored), sequence 2 at steps 1 and 3.
LstmCase small_case() {
  LstmCase c{3, 4, 4, 3, {}};
  c.starts.assign(12, 0.0f);
  c.starts[2 * 3 + 0] = 1;
  c.starts[0 * 3 + 1] = 1;
  c.starts[1 * 3 + 2] = 1;
  c.starts[3 * 3 + 2] = 1;
  return c;
}

void set_up(Lstm& lstm, std::vector<float>& params, std::vector<float>& grads, std::uint64_t seed) {
  params.assign(lstm.parameter_count(), 0.0f);
  grads.assign(lstm.parameter_count(), 0.0f);
  lstm.bind(params.data(), grads.data());
  common::Rng rng(seed);
  lstm.initialize(rng);
  for (float& p : params) p += 0.2f * static_cast<float>(rng.normal());
}

double sigmoid(double a) { return 1 / (1 + std::exp(-a)); }

// hs by the definition, in double, one sequence at a time.
MatrixD reference_lstm(const Lstm& lstm, const LstmCase& c, const Matrix& xs, const Matrix& h0,
                       const Matrix& c0) {
  const int h = c.hidden;
  const MatrixD wx = lstm.weight_input().cast<double>();
  const MatrixD wh = lstm.weight_hidden().cast<double>();
  const Eigen::VectorXd b = lstm.bias().cast<double>();
  MatrixD hs(h, xs.cols());
  for (int n = 0; n < c.batch; ++n) {
    Eigen::VectorXd hidden = h0.col(n).cast<double>(), cell = c0.col(n).cast<double>();
    for (int t = 0; t < c.steps; ++t) {
      const int column = t * c.batch + n;
      if (c.starts[column] != 0) {
        hidden.setZero();
        cell.setZero();
      }
      const Eigen::VectorXd a = wx * xs.col(column).cast<double>() + wh * hidden + b;
      for (int k = 0; k < h; ++k) {
        const double i = sigmoid(a(k)), f = sigmoid(a(h + k)), g = std::tanh(a(2 * h + k)),
                     o = sigmoid(a(3 * h + k));
        cell(k) = f * cell(k) + i * g;
        hidden(k) = o * std::tanh(cell(k));
      }
      hs.col(column) = hidden;
    }
  }
  return hs;
}

TEST(Lstm, DescribesAndCountsParameters) {
  const Lstm lstm(10, 6);
  EXPECT_EQ(lstm.describe(), "lstm(10,6)");
  EXPECT_EQ(lstm.input_size(), 10);
  EXPECT_EQ(lstm.hidden_size(), 6);
  EXPECT_EQ(lstm.parameter_count(), 24u * 10 + 24u * 6 + 24);
  EXPECT_THROW(Lstm(0, 4), std::invalid_argument);
}

TEST(Lstm, InitialisesOrthogonalWeightsAndForgetBiasOne) {
  Lstm lstm(5, 3);
  std::vector<float> params(lstm.parameter_count(), 7.0f), grads(params.size());
  lstm.bind(params.data(), grads.data());
  common::Rng rng(6);
  lstm.initialize(rng);
  const MatrixD wx = lstm.weight_input().cast<double>(), wh = lstm.weight_hidden().cast<double>();
  EXPECT_TRUE((wx.transpose() * wx).isApprox(MatrixD::Identity(5, 5), 1e-5));
  EXPECT_TRUE((wh.transpose() * wh).isApprox(MatrixD::Identity(3, 3), 1e-5));
  Vector expected = Vector::Zero(12);
  expected.segment(3, 3).setOnes();
  EXPECT_EQ(Vector(lstm.bias()), expected);
}

TEST(Lstm, ForwardMatchesTheDefinition) {
  for (LstmCase c : {small_case(), LstmCase{20, 32, 5, 4, {}}}) {
    if (c.starts.empty()) {
      c.starts.assign(std::size_t(c.steps) * c.batch, 0.0f);
      c.starts[2 * c.batch + 1] = 1;
    }
    Lstm lstm(c.input, c.hidden);
    std::vector<float> params, grads;
    set_up(lstm, params, grads, 41);
    common::Rng rng(42);
    const Matrix xs = random_normal(c.input, c.steps * c.batch, rng);
    const Matrix h0 = random_normal(c.hidden, c.batch, rng, 0.5f);
    const Matrix c0 = random_normal(c.hidden, c.batch, rng, 0.5f);
    Matrix hs;
    Lstm::Workspace ws;
    lstm.forward(xs, c.starts, h0, c0, c.batch, hs, ws);
    ASSERT_EQ(hs.rows(), c.hidden);
    ASSERT_EQ(hs.cols(), c.steps * c.batch);
    const MatrixD expected = reference_lstm(lstm, c, xs, h0, c0);
    EXPECT_LT((hs.cast<double>() - expected).cwiseAbs().maxCoeff(), 1e-5) << lstm.describe();
    EXPECT_EQ(Lstm::last_h(ws), hs.rightCols(c.batch));
    EXPECT_EQ(Lstm::last_c(ws).rows(), c.hidden);
    EXPECT_EQ(Lstm::last_c(ws).cols(), c.batch);
  }
}

TEST(Lstm, LastStateContinuesTheSequence) {
  // Two segments run back to back with the carried state = one segment of both lengths. The
  // second reads its initial state from the workspace it runs on.
  LstmCase c{3, 5, 6, 2, std::vector<float>(12, 0.0f)};
  c.starts[3 * 2 + 1] = 1;
  Lstm lstm(c.input, c.hidden);
  std::vector<float> params, grads;
  set_up(lstm, params, grads, 43);
  common::Rng rng(44);
  const Matrix xs = random_normal(c.input, 12, rng);
  const Matrix h0 = random_normal(c.hidden, 2, rng), c0 = random_normal(c.hidden, 2, rng);
  Matrix whole, first, second;
  Lstm::Workspace ws, ws1;
  lstm.forward(xs, c.starts, h0, c0, 2, whole, ws);
  const std::span<const float> starts(c.starts);
  lstm.forward(xs.leftCols(6), starts.first(6), h0, c0, 2, first, ws1);
  lstm.forward(xs.rightCols(6), starts.last(6), Lstm::last_h(ws1), Lstm::last_c(ws1), 2, second,
               ws1);
  EXPECT_TRUE(whole.leftCols(6).isApprox(first, 1e-6f));
  EXPECT_TRUE(whole.rightCols(6).isApprox(second, 1e-6f));
  EXPECT_TRUE(Lstm::last_c(ws).isApprox(Lstm::last_c(ws1), 1e-6f));
}

TEST(Lstm, EpisodeStartsCutTheStateAndItsGradient) {
  const LstmCase c = small_case();
  Lstm lstm(c.input, c.hidden);
  std::vector<float> params, grads;
  set_up(lstm, params, grads, 45);
  common::Rng rng(46);
  Matrix xs = random_normal(c.input, c.steps * c.batch, rng);
  Matrix h0 = random_normal(c.hidden, c.batch, rng), c0 = random_normal(c.hidden, c.batch, rng);
  Matrix hs, changed;
  Lstm::Workspace ws;
  lstm.forward(xs, c.starts, h0, c0, c.batch, hs, ws);
  // Sequence 0 starts over at step 2: its earlier inputs no longer matter from there on.
  xs.col(0 * 3 + 0).array() += 1.0f;
  h0.col(1).array() += 1.0f;  // sequence 1 starts at step 0: h0 is never used
  c0.col(1).array() += 1.0f;
  lstm.forward(xs, c.starts, h0, c0, c.batch, changed, ws);
  EXPECT_NE(changed.col(1 * 3 + 0), hs.col(1 * 3 + 0));
  for (int t = 2; t < c.steps; ++t) EXPECT_EQ(changed.col(t * 3 + 0), hs.col(t * 3 + 0)) << t;
  for (int t = 0; t < c.steps; ++t) EXPECT_EQ(changed.col(t * 3 + 1), hs.col(t * 3 + 1)) << t;

  // And no gradient crosses the start: a loss on steps 2, 3 of sequence 0 only.
  Matrix dhs = Matrix::Zero(c.hidden, c.steps * c.batch), dxs;
  dhs.col(2 * 3 + 0).setOnes();
  dhs.col(3 * 3 + 0).setOnes();
  lstm.backward(dhs, ws, &dxs);
  EXPECT_TRUE(dxs.col(0 * 3 + 0).isZero(0));
  EXPECT_TRUE(dxs.col(1 * 3 + 0).isZero(0));
  EXPECT_FALSE(dxs.col(2 * 3 + 0).isZero(0));
  EXPECT_TRUE(dxs.col(2 * 3 + 1).isZero(0));
}

TEST(Lstm, GradientsMatchFiniteDifferencesThroughTime) {
  const LstmCase c = small_case();
  Lstm lstm(c.input, c.hidden);
  std::vector<float> params, grads;
  set_up(lstm, params, grads, 47);
  common::Rng rng(48);
  Matrix xs = random_normal(c.input, c.steps * c.batch, rng);
  const Matrix h0 = random_normal(c.hidden, c.batch, rng, 0.5f);
  const Matrix c0 = random_normal(c.hidden, c.batch, rng, 0.5f);
  Matrix hs, dxs;
  Lstm::Workspace ws;
  lstm.forward(xs, c.starts, h0, c0, c.batch, hs, ws);
  const Matrix r = random_normal(hs.rows(), hs.cols(), rng);
  lstm.backward(r, ws, &dxs);
  ASSERT_EQ(dxs.rows(), c.input);
  ASSERT_EQ(dxs.cols(), c.steps * c.batch);
  Matrix probe;
  Lstm::Workspace probe_ws;
  auto loss = [&] {
    lstm.forward(xs, c.starts, h0, c0, c.batch, probe, probe_ws);
    return weighted_sum(probe, r);
  };
  EXPECT_TRUE(check_gradient("lstm parameters", params.data(), grads.data(), params.size(), loss));
  EXPECT_TRUE(check_gradient("lstm input", xs.data(), dxs.data(), std::size_t(xs.size()), loss));
}

TEST(Lstm, BackwardAddsToGradientsAndSkipsDxOnRequest) {
  const LstmCase c = small_case();
  Lstm lstm(c.input, c.hidden);
  std::vector<float> params, grads;
  set_up(lstm, params, grads, 49);
  common::Rng rng(50);
  const Matrix xs = random_normal(c.input, c.steps * c.batch, rng);
  const Matrix h0 = Matrix::Zero(c.hidden, c.batch), c0 = h0;
  const Matrix dhs = random_normal(c.hidden, c.steps * c.batch, rng);
  Matrix hs, dxs;
  Lstm::Workspace ws;
  lstm.forward(xs, c.starts, h0, c0, c.batch, hs, ws);
  lstm.backward(dhs, ws, &dxs);
  const std::vector<float> once = grads;
  lstm.backward(dhs, ws, nullptr);  // the workspace survives a backward pass
  for (std::size_t k = 0; k < grads.size(); ++k) EXPECT_FLOAT_EQ(grads[k], 2 * once[k]) << k;
}

// ---------------------------------------------------------------------------------------------
// Initialisation and determinism

TEST(OrthogonalInit, GivesOrthonormalRowsOrColumnsTimesGain) {
  const int shapes[][2] = {{8, 5}, {5, 8}, {6, 6}, {1, 4}, {4, 1}};
  for (const auto& [out, in] : shapes) {
    std::vector<float> w(std::size_t(out) * in);
    common::Rng rng(61);
    orthogonal_init(w.data(), out, in, 1.7f, rng);
    const MatrixD m = Eigen::Map<const Matrix>(w.data(), out, in).cast<double>();
    const MatrixD gram = out >= in ? MatrixD(m.transpose() * m) : MatrixD(m * m.transpose());
    const int n = std::min(out, in);
    EXPECT_TRUE(gram.isApprox(1.7 * 1.7 * MatrixD::Identity(n, n), 1e-5)) << out << "x" << in;
  }
}

// The parameters `initialize` writes with the given seed.
template <class Net>
std::vector<float> initial_params(Net& net, std::uint64_t seed) {
  std::vector<float> params(net.parameter_count(), 0.0f), grads(params.size());
  net.bind(params.data(), grads.data());
  common::Rng rng(seed);
  net.initialize(rng);
  return params;
}

TEST(Initialisation, IsDeterministicInTheSeed) {
  Linear linear(9, 4, 1.0f);
  Conv2d conv(10, 10, 3, 4, 3, 2, 1.0f);
  Lstm lstm(6, 5);
  EXPECT_EQ(initial_params(linear, 3), initial_params(linear, 3));
  EXPECT_NE(initial_params(linear, 3), initial_params(linear, 4));
  EXPECT_EQ(initial_params(conv, 3), initial_params(conv, 3));
  EXPECT_NE(initial_params(conv, 3), initial_params(conv, 4));
  EXPECT_EQ(initial_params(lstm, 3), initial_params(lstm, 3));
  EXPECT_NE(initial_params(lstm, 3), initial_params(lstm, 4));
}

}  // namespace
}  // namespace surgym::agents::nn
