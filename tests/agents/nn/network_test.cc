// The parts of agents/nn above the layers: action distributions (gradients, sampling), the
// whole actor-critic network's backward pass (MLP, CNN, LSTM) against finite differences, Adam,
// gradient clipping, the observation normaliser and the checkpoint container.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "agents/nn/actor_critic.h"
#include "agents/nn/checkpoint.h"
#include "agents/nn/distributions.h"
#include "agents/nn/nnet_export.h"
#include "agents/nn/optimizer.h"
#include "tests/error_of.h"

namespace surgym::agents::nn {
namespace {

using testing::error_of;

// A fixed pseudo-random matrix in [-scale, scale].
Matrix random_matrix(Eigen::Index rows, Eigen::Index cols, std::uint64_t seed, float scale = 1) {
  common::Rng rng(seed);
  Matrix m(rows, cols);
  for (Eigen::Index j = 0; j < cols; ++j)
    for (Eigen::Index i = 0; i < rows; ++i)
      m(i, j) = static_cast<float>(rng.uniform(-scale, scale));
  return m;
}

// L = sum_b (w_logp[b] logp_b + w_ent[b] H_b): dL/dout from backward() against central
// differences of L, and (for the Gaussian) dL/dlog_std.
void check_distribution(ActionDistribution& dist, std::vector<float> actions, int batch) {
  std::vector<float> params(dist.parameter_count(), 0.1f), grads(dist.parameter_count(), 0.0f);
  dist.bind(params.data(), grads.data());
  Matrix out = random_matrix(dist.input_size(), batch, 5);
  Vector w_logp = random_matrix(batch, 1, 6), w_ent = random_matrix(batch, 1, 7);
  Vector logp, entropy;
  auto loss = [&] {
    dist.evaluate(out, actions, logp, entropy);
    return double(w_logp.dot(logp) + w_ent.dot(entropy));
  };
  loss();
  Matrix dout;
  dist.backward(out, actions, w_logp, w_ent, dout);
  const float h = 1e-2f;
  for (int i = 0; i < out.rows(); ++i)
    for (int b = 0; b < batch; ++b) {
      const float saved = out(i, b);
      out(i, b) = saved + h;
      const double up = loss();
      out(i, b) = saved - h;
      const double down = loss();
      out(i, b) = saved;
      EXPECT_NEAR((up - down) / (2 * h), dout(i, b), 2e-3) << dist.describe() << " out " << i;
    }
  for (std::size_t k = 0; k < params.size(); ++k) {
    const float saved = params[k];
    params[k] = saved + h;
    const double up = loss();
    params[k] = saved - h;
    const double down = loss();
    params[k] = saved;
    EXPECT_NEAR((up - down) / (2 * h), grads[k], 2e-3) << dist.describe() << " param " << k;
  }
}

TEST(Distributions, GradientsMatchFiniteDifferences) {
  auto categorical = make_distribution(envs::Space::discrete(4));
  check_distribution(*categorical, {0, 3, 2}, 3);
  auto multi = make_distribution(envs::Space::multi_discrete({3, 2, 4}));
  check_distribution(*multi, {0, 1, 3, 2, 0, 1}, 2);
  auto gaussian = make_distribution(envs::Space::box({2}, -1, 1));
  check_distribution(*gaussian, {0.3f, -0.5f, 1.2f, 0.1f, -0.7f, 0.0f}, 3);
}

TEST(Distributions, SamplesFollowTheProbabilities) {
  auto dist = make_distribution(envs::Space::discrete(3));
  Matrix logits(3, 1);
  logits << std::log(0.2f), std::log(0.5f), std::log(0.3f);
  common::Rng rng(1);
  int counts[3] = {0, 0, 0};
  std::vector<float> action(1);
  const int n = 20000;
  for (int k = 0; k < n; ++k) {
    dist->sample(logits, rng, action);
    ++counts[static_cast<int>(action[0])];
  }
  EXPECT_NEAR(counts[0] / double(n), 0.2, 0.015);
  EXPECT_NEAR(counts[1] / double(n), 0.5, 0.015);
  EXPECT_NEAR(counts[2] / double(n), 0.3, 0.015);
  dist->mode(logits, action);
  EXPECT_EQ(action[0], 1);
}

// The network's analytic gradient of L = sum(R_dist .* dist_out) + sum(R_v .* values) against
// central differences on a sample of its parameters.
void check_network(ActorCritic& net, const Matrix& x, int batch, std::vector<float> starts) {
  net.initialize(3);
  const int H = net.lstm_size();
  Matrix h0 = random_matrix(std::max(H, 0), batch, 8, 0.5f), c0 = random_matrix(H, batch, 9, 0.5f);
  ActorCritic::Workspace ws;
  net.forward(x, batch, starts, &h0, &c0, ws);
  const Matrix r_dist = random_matrix(ws.dist_out->rows(), ws.dist_out->cols(), 10);
  const Matrix r_val = random_matrix(ws.values->rows(), ws.values->cols(), 11);
  auto loss = [&] {
    net.forward(x, batch, starts, &h0, &c0, ws);
    return double(r_dist.cwiseProduct(*ws.dist_out).sum() + r_val.cwiseProduct(*ws.values).sum());
  };
  loss();
  ws.d_dist = r_dist;
  ws.d_values = r_val;
  net.zero_grads();
  net.backward(ws);
  const std::vector<float> analytic(net.grads().begin(), net.grads().end());
  const std::size_t n = net.params().size();
  const std::size_t stride = std::max<std::size_t>(1, n / 400);
  const float h = 3e-3f;
  int checked = 0;
  double largest = 0;
  for (std::size_t k = 0; k < n; k += stride) {
    float& p = net.params()[k];
    const float saved = p;
    p = saved + h;
    const double up = loss();
    p = saved - h;
    const double down = loss();
    p = saved;
    const double numeric = (up - down) / (2 * h);
    EXPECT_NEAR(numeric, analytic[k], 2e-2 + 2e-2 * std::abs(numeric))
        << net.architecture() << " parameter " << k;
    ++checked;
    largest = std::max(largest, std::abs(numeric));
  }
  EXPECT_GT(checked, 50);
  EXPECT_GT(largest, 0.1) << "gradients too small for the check to mean anything";
}

TEST(ActorCritic, MlpGradientsMatchFiniteDifferences) {
  NetworkConfig config;
  config.hidden = {8, 6};
  config.activation = "tanh";
  ActorCritic net(envs::Space::box({5}, -1, 1), envs::Space::discrete(3), config, 2);
  check_network(net, random_matrix(5, 4, 1), 4, {});
}

TEST(ActorCritic, LstmGradientsMatchFiniteDifferencesThroughTime) {
  NetworkConfig config;
  config.hidden = {8};
  config.activation = "tanh";
  config.lstm = 5;
  ActorCritic net(envs::Space::box({4}, -1, 1), envs::Space::box({2}, -1, 1), config, 1);
  // 3 steps x 2 sequences; sequence 1 starts an episode at step 1.
  check_network(net, random_matrix(4, 6, 2), 2, {0, 0, 0, 1, 0, 0});
}

TEST(ActorCritic, CnnGradientsMatchFiniteDifferences) {
  NetworkConfig config;
  config.cnn_dense = 8;
  ActorCritic net(envs::Space::box({24, 24, 3}, 0, 255, envs::DType::kUInt8),
                  envs::Space::multi_discrete({3, 3}), config, 1);
  EXPECT_NE(net.architecture().find("conv2d"), std::string::npos);
  check_network(net, random_matrix(24 * 24 * 3, 2, 3, 1.0f).cwiseAbs(), 2, {});
}

// A Dict observation whose last `critic` inputs are the critics' alone (the critic_state entry).
envs::Space with_critic_state(int actor, int critic, double low = -1, double high = 1) {
  return envs::Space::dict({{"cells", envs::Space::box({actor}, low, high)},
                            {ActorCritic::kCriticState, envs::Space::box({critic}, low, high)}});
}

// Forward passes of a 5-input `net`, freshly initialised, on two batches that differ only in
// their last two (critic-only) entries: into a and b.
void forward_with_critic_only_inputs_moved(ActorCritic& net, ActorCritic::Workspace& a,
                                           ActorCritic::Workspace& b) {
  net.initialize(3);
  Matrix x = random_matrix(5, 2, 7), moved = x;
  moved.bottomRows(2) += random_matrix(2, 2, 8);
  net.forward(x, 2, {}, nullptr, nullptr, a);
  net.forward(moved, 2, {}, nullptr, nullptr, b);
}

TEST(ActorCritic, CriticOnlyInputsReachTheCriticsAndNotTheActor) {
  NetworkConfig config;
  config.hidden = {8, 6};
  config.activation = "tanh";
  // 5 inputs: the last two are the critics' alone.
  ActorCritic net(with_critic_state(3, 2), envs::Space::discrete(3), config, 2);
  EXPECT_EQ(net.actor_input_size(), 3);
  EXPECT_NE(net.architecture().find("actor_inputs=3 actor=[linear(3,8)"), std::string::npos)
      << net.architecture();
  check_network(net, random_matrix(5, 4, 1), 4, {});

  ActorCritic::Workspace a, b;
  forward_with_critic_only_inputs_moved(net, a, b);
  EXPECT_EQ(*a.dist_out, *b.dist_out) << "the actor read a critic-only input";
  EXPECT_GT((*a.values - *b.values).cwiseAbs().maxCoeff(), 1e-4) << "the critics ignore them";

  NetworkConfig recurrent = config;
  recurrent.lstm = 4;
  EXPECT_NE(error_of([&] {
              ActorCritic(with_critic_state(3, 2), envs::Space::discrete(3), recurrent, 1);
            }).find("separate MLP bodies"),
            std::string::npos);
  // The actor's inputs are the entries before critic_state: it must come last, after some.
  const auto reordered =
      envs::Space::dict({{ActorCritic::kCriticState, envs::Space::box({2}, -1, 1)},
                         {"cells", envs::Space::box({3}, -1, 1)}});
  EXPECT_EQ(error_of([&] { ActorCritic(reordered, envs::Space::discrete(3), config, 1); }),
            "observation entry 'critic_state' must be the Dict's last entry: the actor reads the "
            "entries before it");
  const auto alone = envs::Space::dict({{ActorCritic::kCriticState, envs::Space::box({2}, -1, 1)}});
  EXPECT_NE(error_of([&] {
              ActorCritic(alone, envs::Space::discrete(3), config, 1);
            }).find("leaves the actor no inputs besides critic_state"),
            std::string::npos);
}

TEST(ActorCritic, RewardCriticOnThePolicysInputsLeavesTheStateToTheCostCritic) {
  NetworkConfig config;
  config.hidden = {8, 6};
  config.activation = "tanh";
  config.reward_critic_state = false;
  ActorCritic net(with_critic_state(3, 2), envs::Space::discrete(3), config, 2);
  EXPECT_EQ(net.reward_critic_input_size(), 3);
  const std::string arch = net.architecture();
  EXPECT_NE(arch.find("reward_critic_inputs=3"), std::string::npos) << arch;
  EXPECT_NE(arch.find("critic=[linear(3,8)"), std::string::npos) << arch;
  EXPECT_NE(arch.find("cost_critic=[linear(5,8)"), std::string::npos) << arch;
  check_network(net, random_matrix(5, 4, 1), 4, {});

  ActorCritic::Workspace a, b;
  forward_with_critic_only_inputs_moved(net, a, b);
  ASSERT_EQ(a.values->rows(), 2);
  EXPECT_EQ(*a.dist_out, *b.dist_out) << "the actor read a critic-only input";
  EXPECT_EQ(a.values->row(0), b.values->row(0)) << "the reward critic read a critic-only input";
  EXPECT_GT((a.values->row(1) - b.values->row(1)).cwiseAbs().maxCoeff(), 1e-4)
      << "the cost critic ignores them";

  // Without a cost head there is no second body: the one critic reads the policy's inputs.
  ActorCritic single(with_critic_state(3, 2), envs::Space::discrete(3), config, 1);
  EXPECT_EQ(single.architecture().find("cost_critic"), std::string::npos);
  NetworkConfig plain = config;
  plain.reward_critic_state = true;
  ActorCritic shared(with_critic_state(3, 2), envs::Space::discrete(3), plain, 1);
  EXPECT_LT(single.params().size(), shared.params().size());
}

// A Dict of float Boxes is read as its entries concatenated in the Dict's order, wherever the
// 8-byte alignment of the buffer leaves gaps between them; the normaliser sees the same vector.
TEST(ActorCritic, DictEntriesAreConcatenatedInTheirOrder) {
  const auto space = envs::Space::dict({{"observation", envs::Space::box({3}, -9, 9)},
                                        {"achieved_goal", envs::Space::box({2}, -9, 9)},
                                        {"desired_goal", envs::Space::box({1}, -9, 9)}});
  ASSERT_EQ(space.entry_offset("achieved_goal"), 16u) << "a gap after observation's 12 bytes";
  ActorCritic net(space, envs::Space::discrete(2), {}, 1);
  ASSERT_EQ(net.input_size(), 6);
  EXPECT_EQ(net.actor_input_size(), 6);
  EXPECT_EQ(net.architecture().rfind("obs=" + space.describe() + " action=", 0), 0u)
      << net.architecture();

  // Two observations, values 10 * b + input index; the padding holds garbage.
  constexpr int kBatch = 2;
  const std::size_t bytes = space.byte_size();
  std::vector<std::byte> obs(kBatch * bytes, std::byte{0x7f});
  const std::pair<const char*, int> entries[] = {
      {"observation", 0}, {"achieved_goal", 3}, {"desired_goal", 5}};
  for (int b = 0; b < kBatch; ++b)
    for (const auto& [name, first] : entries)
      for (int i = 0; i < static_cast<int>(space.entry(name)->size()); ++i) {
        const float v = static_cast<float>(10 * b + first + i);
        std::memcpy(obs.data() + b * bytes + space.entry_offset(name) + i * sizeof v, &v, sizeof v);
      }
  Matrix expected(6, kBatch);
  for (int b = 0; b < kBatch; ++b)
    for (int i = 0; i < 6; ++i) expected(i, b) = static_cast<float>(10 * b + i);

  net.update_normalizer(obs.data(), bytes, kBatch);
  RunningNormalizer reference(6);
  reference.update(expected);
  EXPECT_EQ(net.normalizer()->mean(), reference.mean());
  EXPECT_EQ(net.normalizer()->var(), reference.var());
  std::vector<std::byte> stored(kBatch * net.stored_obs_bytes());
  net.store(obs.data(), bytes, kBatch, stored.data());
  Matrix x, normalised;
  net.decode(stored.data(), kBatch, x);
  reference.apply(expected, normalised);
  EXPECT_EQ(x, normalised);

  NetworkConfig raw;
  raw.normalize = false;
  ActorCritic plain(space, envs::Space::discrete(2), raw, 1);
  std::vector<std::byte> plain_stored(kBatch * plain.stored_obs_bytes());
  plain.store(obs.data(), bytes, kBatch, plain_stored.data());
  plain.decode(plain_stored.data(), kBatch, x);
  EXPECT_EQ(x, expected);
}

TEST(ActorCritic, DictImageAndDiscreteEntriesAreRefusedByName) {
  const auto image =
      envs::Space::dict({{"pixels", envs::Space::box({24, 24, 3}, 0, 255, envs::DType::kUInt8)},
                         {"state", envs::Space::box({2}, -1, 1)}});
  EXPECT_EQ(error_of([&] { ActorCritic(image, envs::Space::discrete(2), {}, 1); }),
            "observation entry 'pixels' Box(0.0, 255.0, (24,24,3), uint8) is not supported: Dict "
            "observations take float32 Box entries (no images or discrete entries yet)");
  const auto discrete = envs::Space::dict({{"mode", envs::Space::discrete(3)}});
  EXPECT_NE(error_of([&] {
              ActorCritic(discrete, envs::Space::discrete(2), {}, 1);
            }).find("entry 'mode' Discrete(3) is not supported"),
            std::string::npos);
}

// Checkpoints written before Dict observations stored ColonNavSafe-v0's Dict(cells,
// critic_state) as the Box of all 26 inputs: that architecture text still fits, nothing else.
TEST(ActorCritic, ADictAcceptsTheArchitectureTextOfItsConcatenatedBox) {
  NetworkConfig config;
  config.reward_critic_state = false;
  const ActorCritic net(with_critic_state(16, 10, 0, 1), envs::Space::discrete(5), config, 2);
  const std::string arch = net.architecture();
  const std::string dict_text = with_critic_state(16, 10, 0, 1).describe();
  ASSERT_EQ(arch.rfind("obs=" + dict_text + " ", 0), 0u) << arch;
  const std::string legacy =
      "obs=Box(0.0, 1.0, (26,), float32)" + arch.substr(4 + dict_text.size());
  EXPECT_NE(legacy.find(" actor_inputs=16 reward_critic_inputs=16 actor=[linear(16,64)"),
            std::string::npos)
      << legacy;
  EXPECT_TRUE(net.accepts_architecture(arch));
  EXPECT_TRUE(net.accepts_architecture(legacy));
  EXPECT_FALSE(net.accepts_architecture("obs=Box(0.0, 1.0, (27,), float32)" +
                                        arch.substr(4 + dict_text.size())));
  EXPECT_FALSE(net.accepts_architecture(""));
  // A Box network accepts its own text only.
  const ActorCritic box(envs::Space::box({26}, 0, 1), envs::Space::discrete(5), {}, 2);
  EXPECT_TRUE(box.accepts_architecture(box.architecture()));
  EXPECT_FALSE(box.accepts_architecture(legacy));
}

TEST(ActorCritic, UnsupportedSpacesAreNamed) {
  const std::string error =
      error_of([] { ActorCritic(envs::Space::discrete(4), envs::Space::discrete(2), {}, 1); });
  EXPECT_NE(error.find("Discrete(4)"), std::string::npos) << error;
  NetworkConfig cnn;
  cnn.encoder = "cnn";
  EXPECT_NE(error_of([&] {
              ActorCritic(envs::Space::box({3}, -1, 1), envs::Space::discrete(2), cnn, 1);
            }).find("needs an image"),
            std::string::npos);
}

TEST(Adam, FirstStepMovesEachParameterByTheLearningRate) {
  Adam adam(2, {0.1f, 0.9f, 0.999f, 1e-8f});
  std::vector<float> p = {1, 1}, g = {0.5f, -3.0f};
  adam.step(p, g);
  EXPECT_NEAR(p[0], 0.9f, 1e-5);  // bias-corrected m / sqrt(v) = sign(g)
  EXPECT_NEAR(p[1], 1.1f, 1e-5);
}

TEST(ClipGradNorm, ScalesToTheMaximumNorm) {
  std::vector<float> g = {3, 4};
  EXPECT_FLOAT_EQ(clip_grad_norm(g, 1.0f), 5.0f);
  EXPECT_NEAR(std::hypot(g[0], g[1]), 1.0, 1e-5);
  std::vector<float> small = {0.3f, 0.4f};
  clip_grad_norm(small, 1.0f);
  EXPECT_FLOAT_EQ(small[0], 0.3f);
}

TEST(RunningNormalizer, MatchesTheBatchStatistics) {
  RunningNormalizer norm(2);
  const Matrix a = random_matrix(2, 50, 1, 3), b = random_matrix(2, 70, 2, 3);
  norm.update(a);
  norm.update(b);
  Matrix all(2, 120);
  all << a, b;
  for (int i = 0; i < 2; ++i) {
    const double mean = all.row(i).cast<double>().mean();
    const double var = (all.row(i).cast<double>().array() - mean).square().mean();
    EXPECT_NEAR(norm.mean()[i], mean, 1e-6);
    EXPECT_NEAR(norm.var()[i], var, 1e-4);
  }
  Matrix out;
  norm.apply(all, out);
  EXPECT_NEAR(out.row(0).mean(), 0, 1e-3);
}

TEST(Checkpoint, RoundTripsAndRejectsDamage) {
  Checkpoint ck;
  ck.header = {{"kind", "test"}, {"n", 3}};
  const std::vector<float> f = {1.5f, -2.0f};
  const std::vector<double> d = {3.25};
  const std::vector<std::uint64_t> w = {7, 9};
  ck.put("f", f);
  ck.put("d", d);
  ck.put("w", w);
  const auto bytes = ck.serialize();
  const Checkpoint back = Checkpoint::parse(bytes, "mem");
  EXPECT_EQ(back.header["n"], 3);
  EXPECT_EQ(back.floats("f", 2), f);
  EXPECT_EQ(back.doubles("d"), d);
  EXPECT_EQ(back.words("w", 2), w);
  EXPECT_NE(error_of([&] { back.floats("f", 3); }).find("holds 2 values, expected 3"),
            std::string::npos);
  EXPECT_NE(error_of([&] { back.floats("absent"); }).find("no section 'absent'"),
            std::string::npos);
  for (std::size_t cut : {std::size_t{0}, std::size_t{5}, bytes.size() / 2, bytes.size() - 1}) {
    const std::string error =
        error_of([&] { Checkpoint::parse(std::span(bytes).first(cut), "m"); });
    EXPECT_FALSE(error.empty()) << "cut at " << cut;
  }
  auto damaged = bytes;
  damaged[bytes.size() - 12] ^= std::byte{1};
  EXPECT_NE(error_of([&] { Checkpoint::parse(damaged, "m"); }).find("checksum"), std::string::npos);
  // Saved atomically: no temporary file stays behind.
  const auto path =
      std::filesystem::temp_directory_path() / ("surgym_ck_" + std::to_string(getpid()) + ".ckpt");
  ck.save(path);
  EXPECT_TRUE(std::filesystem::exists(path));
  EXPECT_FALSE(std::filesystem::exists(path.string() + ".tmp"));
  EXPECT_EQ(Checkpoint::load(path).floats("f"), f);
  std::filesystem::remove(path);
}

// Reads the numbers of a .nnet text (skipping // comments) and evaluates it the way
// Reluplex-style tools do: clip, normalise, ReLU hidden layers, linear output.
std::vector<double> eval_nnet(const std::string& text, const std::vector<double>& x) {
  std::istringstream in(text);
  std::vector<double> v;
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("//", 0) == 0) continue;
    std::istringstream cells(line);
    for (std::string cell; std::getline(cells, cell, ',');)
      if (!cell.empty()) v.push_back(std::stod(cell));
  }
  std::size_t k = 0;
  const int layers = int(v[k++]), inputs = int(v[k++]);
  k += 2;  // outputs, max layer size
  std::vector<int> sizes;
  for (int i = 0; i <= layers; ++i) sizes.push_back(int(v[k++]));
  ++k;  // unused flag
  std::vector<double> a(inputs);
  const std::size_t mins = k, maxs = k + inputs, means = k + 2 * inputs,
                    ranges = k + 3 * inputs + 1;
  for (int i = 0; i < inputs; ++i)
    a[i] = (std::clamp(x[i], v[mins + i], v[maxs + i]) - v[means + i]) / v[ranges + i];
  k = ranges + inputs + 1;
  for (int l = 0; l < layers; ++l) {
    std::vector<double> next(sizes[l + 1], 0.0);
    for (int r = 0; r < sizes[l + 1]; ++r)
      for (int c = 0; c < sizes[l]; ++c) next[r] += v[k++] * a[c];
    for (int r = 0; r < sizes[l + 1]; ++r) {
      next[r] += v[k++];
      if (l + 1 < layers) next[r] = std::max(0.0, next[r]);
    }
    a = next;
  }
  EXPECT_EQ(k, v.size()) << "the .nnet has numbers left over";
  return a;
}

TEST(NnetExport, EvaluatesLikeTheNetworkWithItsNormaliser) {
  NetworkConfig config;
  config.hidden = {7, 5};
  ActorCritic net(envs::Space::box({4}, -5, 5), envs::Space::discrete(3), config, 2);
  net.initialize(4);
  for (float& p : net.params()) p *= 20;  // beyond the small head init: logits that differ
  net.normalizer()->update(random_matrix(4, 30, 12, 3));
  // The network's forward on raw inputs: through its normaliser.
  const auto forward_raw = [](ActorCritic& n, const Matrix& raw, ActorCritic::Workspace& w) {
    Matrix normalised;
    n.normalizer()->apply(raw, normalised);
    n.forward(normalised, static_cast<int>(raw.cols()), {}, nullptr, nullptr, w);
  };
  const std::string text = to_nnet(net, "test");
  const Matrix x = random_matrix(4, 6, 13, 4);
  ActorCritic::Workspace ws;
  forward_raw(net, x, ws);
  for (int b = 0; b < 6; ++b) {
    std::vector<double> input(4);
    for (int i = 0; i < 4; ++i) input[i] = x(i, b);
    const auto out = eval_nnet(text, input);
    ASSERT_EQ(out.size(), 3u);
    for (int j = 0; j < 3; ++j)
      EXPECT_NEAR(out[j], (*ws.dist_out)(j, b), 1e-3 * (1 + std::abs(out[j])));
  }
  // With critic-only inputs the export is the actor's: only its inputs.
  ActorCritic actor_part(with_critic_state(2, 2, -5, 5), envs::Space::discrete(3), config, 2);
  actor_part.initialize(5);
  const std::string part_text = to_nnet(actor_part, "test");
  const Matrix x4 = random_matrix(4, 1, 14, 4);
  ActorCritic::Workspace part_ws;
  forward_raw(actor_part, x4, part_ws);
  std::istringstream lines(part_text);
  std::string header;
  while (std::getline(lines, header) && header.rfind("//", 0) == 0) {
  }
  ASSERT_EQ(header, "3,2,3,7,") << "layers, inputs, outputs, widest layer";
  const auto logits = eval_nnet(part_text, {x4(0, 0), x4(1, 0)});
  ASSERT_EQ(logits.size(), 3u);
  for (int j = 0; j < 3; ++j)
    EXPECT_NEAR(logits[j], (*part_ws.dist_out)(j, 0), 1e-3 * (1 + std::abs(logits[j])));
  NetworkConfig tanh = config;
  tanh.activation = "tanh";
  ActorCritic smooth(envs::Space::box({4}, -5, 5), envs::Space::discrete(3), tanh, 1);
  EXPECT_NE(error_of([&] { to_nnet(smooth, ""); }).find("ReLU hidden layers"), std::string::npos);
}

}  // namespace
}  // namespace surgym::agents::nn
