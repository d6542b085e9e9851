// learner: the C++ learning library against PyTorch (CPU, one thread each) on the same work.
//   mlp: one agents::ppo::Ppo::update() of the vector-observation network (Box(16) -> Discrete(5),
//        actor and critic MLPs 16-64-64, relu): batch 2048, minibatch 64, 4 epochs = 128
//        minibatch steps of clipped surrogate + clipped value loss + entropy, per-minibatch
//        advantage normalisation, gradient-norm clip 0.5, Adam.
//   cnn: forward + backward (parameter gradients, no input gradient) of the image encoder
//        ActorCritic builds for 128x128x3: conv 8x8/4 (16), relu, conv 4x4/2 (32), relu,
//        dense 128, relu; batch 64.
//   ddpg: one agents::ddpg::DdpgHer::train_batch(): a HER batch of 256 from the replay, the
//        targets from the target actor and critic, the actor's and the critic's gradient steps
//        (3 x 256 relu MLPs, 25 goal-env inputs, 4 actions, Adam). Also the HER sampling of a
//        batch of 256 alone (ours only; target <= 0.2 ms).
// The baseline is benchmarks/learner_torch.py, one warm Debian python3 process that answers
// timing requests over a socket, so rounds interleave (ours, torch, ours, ...) and start-up and
// imports are never timed. ratio = PyTorch time / ours, median over the rounds.
#include <spawn.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "agents/ddpg/ddpg.h"
#include "agents/nn/actor_critic.h"
#include "agents/nn/conv2d.h"
#include "agents/nn/sequential.h"
#include "agents/ppo/ppo.h"
#include "benchmarks/benchmarks.h"
#include "benchmarks/timing.h"
#include "envs/core/vector_env.h"

extern char** environ;

namespace surgym::benchmarks {
namespace {

#ifndef SURGYM_BENCHMARKS_DIR
#error "SURGYM_BENCHMARKS_DIR must name the benchmarks source directory"
#endif
const std::string kDir = SURGYM_BENCHMARKS_DIR;
const char* const kPython = "/usr/bin/python3";
// Debian's python3-torch uses the system libblas.so.3, by default the unoptimised reference
// BLAS (about 4 GFLOP/s here, a tenth of OpenBLAS): the baseline loads OpenBLAS from its own
// directory instead when it is installed (install_torch.sh installs it without making it the
// system default).
const char* const kOpenBlasDir = "/usr/lib/x86_64-linux-gnu/openblas-pthread";

constexpr int kObs = 16, kActions = 5;
constexpr double kMlpTarget = 3, kCnnTarget = 1, kDdpgTarget = 3, kHerSampleTargetMs = 0.2;

// Box(16) float32 observations and Discrete(5) actions whose step costs next to nothing: the
// rollout only has to exist, the update is what is timed.
class NullEnv final : public envs::Env {
 public:
  NullEnv() : Env(make_spec()) {}

 protected:
  void do_reset(const envs::Options&, std::span<std::byte> obs, std::span<double> info) override {
    write(obs, info);
  }
  envs::StepResult do_step(std::span<const double>, std::span<std::byte> obs,
                           std::span<double> info) override {
    write(obs, info);
    return {rng().uniform() < 0.1 ? 1.0 : 0.0, 0, false, false};
  }

 private:
  static envs::EnvSpec make_spec() {
    envs::EnvSpec s;
    s.id = "LearnerBench-v0";
    s.observation_space = envs::Space::box({kObs}, -10, 10);
    s.action_space = envs::Space::discrete(kActions);
    s.info_fields = {"unused"};
    s.max_episode_steps = 500;
    return s;
  }
  void write(std::span<std::byte> obs, std::span<double> info) {
    float values[kObs];
    for (float& v : values) v = static_cast<float>(rng().normal());
    std::memcpy(obs.data(), values, sizeof(values));
    info[0] = 0;
  }
};

// A goal env of PickAndPlace's sizes (observation 19, goals 3, Box(4) actions) that steps at no
// cost: DDPG's replay fills, and the update is what is timed.
class NullGoalEnv final : public envs::Env {
 public:
  NullGoalEnv() : Env(make_spec()) {}

 protected:
  void do_reset(const envs::Options&, std::span<std::byte> obs, std::span<double> info) override {
    write(obs, info);
  }
  envs::StepResult do_step(std::span<const double>, std::span<std::byte> obs,
                           std::span<double> info) override {
    write(obs, info);
    return {info[0] - 1.0, 0, false, false};
  }
  bool do_compute_reward(std::span<const double> achieved, std::span<const double> desired,
                         std::span<const double>, std::span<double> rewards) const override {
    for (std::size_t i = 0; i < rewards.size(); ++i) {
      double d2 = 0;
      for (int k = 0; k < 3; ++k) d2 += std::pow(achieved[3 * i + k] - desired[3 * i + k], 2);
      rewards[i] = d2 < 0.05 * 0.05 ? 0.0 : -1.0;
    }
    return true;
  }

 private:
  static envs::EnvSpec make_spec() {
    envs::EnvSpec s;
    s.id = "GoalLearnerBench-v0";
    s.observation_space = envs::Space::dict({{"observation", envs::Space::box({19}, -10, 10)},
                                             {"achieved_goal", envs::Space::box({3}, -10, 10)},
                                             {"desired_goal", envs::Space::box({3}, -10, 10)}});
    s.action_space = envs::Space::box({4}, -1, 1);
    s.info_fields = {"is_success"};
    s.max_episode_steps = 50;
    return s;
  }
  void write(std::span<std::byte> obs, std::span<double> info) {
    const auto& space = spec().observation_space;
    float* o = reinterpret_cast<float*>(obs.data());
    for (int k = 0; k < 19; ++k) o[k] = static_cast<float>(rng().normal());
    for (const char* goal : {"achieved_goal", "desired_goal"}) {
      float* g = reinterpret_cast<float*>(obs.data() + space.entry_offset(goal));
      for (int k = 0; k < 3; ++k) g[k] = static_cast<float>(0.1 * rng().normal());
    }
    info[0] = 0;
  }
};

// The PyTorch side: learner_torch.py on a socket pair (its stdin and stdout).
class TorchBaseline {
 public:
  TorchBaseline() {
    int fds[2];
    if (socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, fds) != 0)
      throw std::runtime_error(std::string("learner: socketpair: ") + std::strerror(errno));
    fd_ = fds[0];
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_adddup2(&actions, fds[1], 0);
    posix_spawn_file_actions_adddup2(&actions, fds[1], 1);
    // One thread for every library torch may use; OpenBLAS from its own directory.
    std::vector<std::string> env_text = {"OMP_NUM_THREADS=1", "OPENBLAS_NUM_THREADS=1",
                                         "MKL_NUM_THREADS=1"};
    if (std::filesystem::exists(std::string(kOpenBlasDir) + "/libblas.so.3")) {
      const char* old = std::getenv("LD_LIBRARY_PATH");
      env_text.push_back(std::string("LD_LIBRARY_PATH=") + kOpenBlasDir +
                         (old && *old ? std::string(":") + old : ""));
    }
    for (char** e = environ; *e; ++e) {
      const std::string entry = *e, key = entry.substr(0, entry.find('=') + 1);
      bool overridden = false;
      for (const auto& mine : env_text) overridden |= mine.compare(0, key.size(), key) == 0;
      if (!overridden) env_text.push_back(entry);
    }
    std::vector<char*> envp;
    for (auto& e : env_text) envp.push_back(e.data());
    envp.push_back(nullptr);
    std::string script = kDir + "/learner_torch.py";
    std::string python = kPython;
    char* argv[] = {python.data(), script.data(), nullptr};
    const int rc = posix_spawn(&pid_, kPython, &actions, nullptr, argv, envp.data());
    posix_spawn_file_actions_destroy(&actions);
    close(fds[1]);
    if (rc != 0) {
      close(fd_);
      throw std::runtime_error(std::string("learner: cannot start ") + kPython + ": " +
                               std::strerror(rc));
    }
  }
  ~TorchBaseline() {
    send_line("quit");
    close(fd_);
    int status = 0;
    waitpid(pid_, &status, 0);
  }
  TorchBaseline(const TorchBaseline&) = delete;
  TorchBaseline& operator=(const TorchBaseline&) = delete;

  nlohmann::json request(const std::string& command) {
    if (!send_line(command))
      throw std::runtime_error("learner: the PyTorch baseline (learner_torch.py) exited");
    std::string line;
    char c = 0;
    for (;;) {
      const ssize_t n = read(fd_, &c, 1);
      if (n == 1 && c != '\n') line += c;
      if (n == 1 && c == '\n') break;
      if (n == 0 || (n < 0 && errno != EINTR))
        throw std::runtime_error("learner: the PyTorch baseline (learner_torch.py) exited");
    }
    auto reply = nlohmann::json::parse(line);
    if (reply.contains("error"))
      throw std::runtime_error("learner: learner_torch.py: " + reply["error"].get<std::string>());
    return reply;
  }

  struct Times {
    std::vector<double> ms;  // wall time of each repetition
    double cpu_ms = 0;       // CPU time of all of them, every thread
  };
  // `reps` timed repetitions after `warmup` untimed ones.
  Times time(const std::string& what, int reps, int warmup) {
    const auto reply = request(what + " " + std::to_string(reps) + " " + std::to_string(warmup));
    return {reply["ms"].get<std::vector<double>>(), reply["cpu_ms"].get<double>()};
  }

 private:
  bool send_line(const std::string& text) {
    const std::string line = text + "\n";
    std::size_t sent = 0;
    while (sent < line.size()) {
      const ssize_t n = send(fd_, line.data() + sent, line.size() - sent, MSG_NOSIGNAL);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) return false;
      sent += static_cast<std::size_t>(n);
    }
    return true;
  }

  int fd_ = -1;
  pid_t pid_ = -1;
};

bool torch_importable() {
  const std::string command = std::string(kPython) + " -c 'import torch' >/dev/null 2>&1";
  return std::system(command.c_str()) == 0;
}

// Ours: a real Ppo on a rollout of 8 NullEnvs x 256 steps; each call times one update().
class MlpOurs {
 public:
  MlpOurs() : envs_([] { return std::make_unique<NullEnv>(); }, 8, 1) {
    agents::ppo::Config p;
    p.num_envs = 8;
    p.num_steps = 256;  // batch 2048
    p.minibatch_size = 64;
    p.update_epochs = 4;
    p.anneal_lr = false;  // as the baseline: a constant learning rate
    p.total_steps = 1'000'000'000;
    p.hidden = "64,64";
    p.activation = "relu";
    p.normalize_obs = true;
    ppo_ = std::make_unique<agents::ppo::Ppo>(p, envs_.spec(), 1);
    ppo_->start(envs_);
    ppo_->collect(envs_);
  }
  double run_ms() {
    return 1e3 * seconds([&] { stats_ = ppo_->update(); });
  }
  std::string architecture() { return ppo_->network().architecture(); }

 private:
  envs::VectorEnv envs_;
  std::unique_ptr<agents::ppo::Ppo> ppo_;
  agents::ppo::UpdateStats stats_;
};

// Ours: the encoder as a Sequential of the library's layers (checked against ActorCritic's).
class CnnOurs {
 public:
  static constexpr int kBatch = 64, kSide = 128, kDense = 128;

  CnnOurs() {
    using namespace agents::nn;
    const float gain = std::sqrt(2.0f);
    auto conv1 = std::make_unique<Conv2d>(kSide, kSide, 3, 16, 8, 4, gain);
    auto conv2 = std::make_unique<Conv2d>(conv1->out_h(), conv1->out_w(), 16, 32, 4, 2, gain);
    const int conv1_out = conv1->output_size(), flat = conv2->output_size();
    net_.add(std::move(conv1));
    net_.add(std::make_unique<Relu>(conv1_out));
    net_.add(std::move(conv2));
    net_.add(std::make_unique<Relu>(flat));
    net_.add(std::make_unique<Linear>(flat, kDense, gain));
    net_.add(std::make_unique<Relu>(kDense));
    const ActorCritic reference(envs::Space::box({kSide, kSide, 3}, 0, 255, envs::DType::kUInt8),
                                envs::Space::discrete(kActions), NetworkConfig{}, 1);
    if (reference.architecture().find("actor=[" + net_.describe() + "]") == std::string::npos)
      throw std::logic_error("learner: the benchmark's encoder '" + net_.describe() +
                             "' is not ActorCritic's: " + reference.architecture());
    const auto count = static_cast<Eigen::Index>(net_.parameter_count());
    params_.setZero(count);
    grads_.setZero(count);
    net_.bind(params_.data(), grads_.data());
    common::Rng rng(7);
    net_.initialize(rng);
    x_.resize(net_.input_size(), kBatch);
    for (Eigen::Index i = 0; i < x_.size(); ++i) x_.data()[i] = static_cast<float>(rng.uniform());
    dy_.resize(kDense, kBatch);
    for (Eigen::Index i = 0; i < dy_.size(); ++i) dy_.data()[i] = static_cast<float>(rng.normal());
  }
  double run_ms() {
    return 1e3 * seconds([&] {
             grads_.setZero();
             net_.forward(x_, ws_);
             net_.backward(dy_, ws_, nullptr);
           });
  }
  std::string describe() const { return net_.describe(); }

 private:
  agents::nn::Sequential net_;
  agents::nn::Sequential::Workspace ws_;
  agents::nn::Vector params_, grads_;
  agents::nn::Matrix x_, dy_;
};

// Ours: a real DdpgHer whose replay holds 20 cycles of 2 NullGoalEnvs; each call times one
// minibatch step (train_batch), or with `sampling` one HER batch alone.
class DdpgOurs {
 public:
  explicit DdpgOurs(bool sampling = false)
      : envs_([] { return std::make_unique<NullGoalEnv>(); }, 2, 1), sampling_(sampling) {
    agents::ddpg::Config c;
    c.eval_episodes = 0;
    ddpg_ = std::make_unique<agents::ddpg::DdpgHer>(c, envs_.spec(), 1);
    ddpg_->start(envs_);
    for (int cycle = 0; cycle < 20; ++cycle) ddpg_->collect(envs_);
    sampler_ = std::make_unique<agents::replay::HerSampler>(
        agents::replay::GoalLayout::of(envs_.spec()), c.replay_k, c.batch_size,
        static_cast<int>(envs_.spec().info_fields.size()));
  }
  double run_ms() {
    if (sampling_)
      return 1e3 * seconds([&] { sampler_->sample(ddpg_->replay(), envs_.env(0), rng_, batch_); });
    return 1e3 * seconds([&] { ddpg_->train_batch(); });
  }
  std::string architecture() const { return ddpg_->actor().architecture(); }
  std::string critic() const { return ddpg_->critic().describe(); }

 private:
  envs::VectorEnv envs_;
  bool sampling_;
  std::unique_ptr<agents::ddpg::DdpgHer> ddpg_;
  std::unique_ptr<agents::replay::HerSampler> sampler_;
  agents::replay::HerBatch batch_;
  common::Rng rng_{3};
};

struct Result {
  double ours_ms = 0;
  std::optional<double> torch_ms, ratio, ratio_min, ratio_max;
  std::optional<double> torch_cpu_per_wall;  // about 1 when torch keeps to one thread
};

// Interleaved rounds: `reps` of ours, then `torch_reps` of torch; a round's time is its median
// repetition, and the round's ratio is torch's over ours.
template <class Ours>
Result measure(Ours& ours, TorchBaseline* torch, const std::string& what, int rounds, int reps,
               int torch_reps) {
  ours.run_ms();  // warm-up: workspaces, packing buffers, caches
  std::vector<double> ours_rounds, torch_rounds, ratios;
  double torch_cpu = 0, torch_wall = 0;
  for (int r = 0; r < rounds; ++r) {
    std::vector<double> times;
    for (int k = 0; k < reps; ++k) times.push_back(ours.run_ms());
    ours_rounds.push_back(median(times));
    if (torch) {
      // The baseline warms up (autograd graphs, allocator) on its first request.
      const auto t = torch->time(what, torch_reps, r == 0 ? 2 : 0);
      torch_rounds.push_back(median(t.ms));
      ratios.push_back(torch_rounds.back() / ours_rounds.back());
      torch_cpu += t.cpu_ms;
      for (double ms : t.ms) torch_wall += ms;
    }
  }
  Result out;
  out.ours_ms = median(ours_rounds);
  if (torch) {
    out.torch_ms = median(torch_rounds);
    out.ratio = median(ratios);
    out.ratio_min = *std::min_element(ratios.begin(), ratios.end());
    out.ratio_max = *std::max_element(ratios.begin(), ratios.end());
    out.torch_cpu_per_wall = torch_cpu / torch_wall;
  }
  return out;
}

nlohmann::json optional_json(const std::optional<double>& v) {
  return v ? nlohmann::json(*v) : nlohmann::json(nullptr);
}

}  // namespace

nlohmann::json run_learner(const BenchOptions& options) {
  const std::string install = kDir + "/install_torch.sh";
  std::string skipped;
  if (!torch_importable()) {
    if (options.quick) {
      skipped = "PyTorch is not installed for " + std::string(kPython) + " (run " + install +
                " as root); --quick measures our side only";
    } else {
      std::printf("learner: PyTorch missing for %s: running %s\n", kPython, install.c_str());
      std::fflush(stdout);
      const std::string command = "sh '" + install + "'";
      if (std::system(command.c_str()) != 0 || !torch_importable())
        throw std::runtime_error("learner: the PyTorch baseline needs torch for " +
                                 std::string(kPython) + ": run " + install + " as root");
    }
  }
  std::unique_ptr<TorchBaseline> torch;
  nlohmann::json torch_info;
  if (skipped.empty()) {
    torch = std::make_unique<TorchBaseline>();
    torch_info = torch->request("info");
    std::printf("baseline: PyTorch %s, %d thread, BLAS %s\n",
                torch_info["torch"].get<std::string>().c_str(), torch_info["threads"].get<int>(),
                torch_info["blas"].get<std::string>().c_str());
    if (torch_info["blas"].get<std::string>().find("openblas") == std::string::npos)
      std::printf(
          "warning: the baseline's BLAS is not OpenBLAS (Debian's default is the reference "
          "BLAS, ~10x slower matrix products): run %s for a fair baseline\n",
          install.c_str());
  } else {
    torch_info = {{"skipped", skipped}};
    std::printf("baseline skipped: %s\n", skipped.c_str());
  }

  const int rounds = options.quick ? 1 : 11;
  MlpOurs mlp;
  const Result mlp_result =
      measure(mlp, torch.get(), "mlp", rounds, options.quick ? 1 : 5, options.quick ? 1 : 3);
  CnnOurs cnn;
  const Result cnn_result =
      measure(cnn, torch.get(), "cnn", rounds, options.quick ? 1 : 5, options.quick ? 1 : 5);

  DdpgOurs ddpg;
  const Result ddpg_result =
      measure(ddpg, torch.get(), "ddpg", rounds, options.quick ? 1 : 20, options.quick ? 1 : 20);
  DdpgOurs her(true);
  std::vector<double> her_ms;
  her.run_ms();
  for (int k = 0; k < (options.quick ? 5 : 200); ++k) her_ms.push_back(her.run_ms());
  const double her_median = median(her_ms);

  auto row = [](const char* name, const Result& r, double target) {
    char torch_ms[32] = "-", ratio[32] = "-", range[48] = "-";
    if (r.ratio) {
      std::snprintf(torch_ms, sizeof(torch_ms), "%.2f", *r.torch_ms);
      std::snprintf(ratio, sizeof(ratio), "%.2f", *r.ratio);
      std::snprintf(range, sizeof(range), "%.2f-%.2f", *r.ratio_min, *r.ratio_max);
    }
    std::printf("%-42s %9.2f %9s %7s %11s   >= %-3.0f %s\n", name, r.ours_ms, torch_ms, ratio,
                range, target, r.ratio ? (*r.ratio >= target ? "met" : "NOT MET") : "-");
    if (r.torch_cpu_per_wall && *r.torch_cpu_per_wall > 1.2)
      std::printf("warning: torch used %.1f cores' CPU time per wall second here, not one\n",
                  *r.torch_cpu_per_wall);
  };
  std::printf("%-42s %9s %9s %7s %11s   %-6s %s\n", "measurement", "ours ms", "torch ms", "ratio",
              "range", "target", "met");
  row("PPO update: 2048 samples, mb 64, 4 epochs", mlp_result, kMlpTarget);
  row("CNN encoder fwd+bwd: 64 x 128x128x3", cnn_result, kCnnTarget);
  row("DDPG update: batch 256, 3x256 actor+critic", ddpg_result, kDdpgTarget);
  std::printf("%-42s %9.3f %9s %7s %11s   <= %.1f ms %s\n", "HER sampling: batch of 256",
              her_median, "-", "-", "-", kHerSampleTargetMs,
              her_median <= kHerSampleTargetMs ? "met" : "NOT MET");
  std::printf(
      "ratio = PyTorch time / ours, median (range) over %d interleaved rounds, one thread each\n",
      rounds);

  auto part = [](const Result& r, double target, nlohmann::json extra) {
    extra["ours_ms"] = r.ours_ms;
    extra["torch_ms"] = optional_json(r.torch_ms);
    extra["ratio"] = optional_json(r.ratio);
    extra["ratio_min"] = optional_json(r.ratio_min);
    extra["ratio_max"] = optional_json(r.ratio_max);
    extra["torch_cpu_per_wall"] = optional_json(r.torch_cpu_per_wall);
    extra["target"] = target;
    extra["met"] = r.ratio ? nlohmann::json(*r.ratio >= target) : nlohmann::json(nullptr);
    return extra;
  };
  return {
      {"name", "learner"},
      {"ratio", optional_json(mlp_result.ratio)},
      {"rounds", rounds},
      {"torch", torch_info},
      {"mlp",
       part(mlp_result, kMlpTarget,
            {{"network", mlp.architecture()}, {"batch", 2048}, {"minibatch", 64}, {"epochs", 4}})},
      {"cnn", part(cnn_result, kCnnTarget, {{"network", cnn.describe()}, {"batch", 64}})},
      {"ddpg", part(ddpg_result, kDdpgTarget,
                    {{"network", ddpg.architecture()}, {"critic", ddpg.critic()}, {"batch", 256}})},
      {"her_sampling",
       {{"ours_ms", her_median},
        {"target_ms", kHerSampleTargetMs},
        {"met", her_median <= kHerSampleTargetMs},
        {"batch", 256}}}};
}

}  // namespace surgym::benchmarks
