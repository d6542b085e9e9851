#include "envs/core/env_checker.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <functional>
#include <limits>
#include <memory>

#include "envs/core/vector_env.h"

namespace surgym::envs {
namespace {

// The failure of one check: thrown by the helpers below, caught per check.
struct CheckFailed : std::runtime_error {
  using std::runtime_error::runtime_error;
};

void require(bool condition, const std::string& what) {
  if (!condition) throw CheckFailed(what);
}

// One env with its own buffers.
struct Probe {
  std::unique_ptr<Env> env;
  std::vector<std::byte> obs;
  std::vector<double> info;
  std::vector<double> action;

  explicit Probe(const EnvFactory& factory) : env(factory()) {
    const EnvSpec& s = env->spec();
    obs.resize(s.observation_space.byte_size());
    info.resize(s.info_fields.size());
    action.resize(s.action_space.size());
  }
  void reset(std::optional<std::uint64_t> seed) { env->reset(seed, obs, info); }
  StepResult step() { return env->step(action, obs, info); }
};

bool same_bytes(std::span<const std::byte> a, std::span<const std::byte> b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size()) == 0;
}
bool same_doubles(std::span<const double> a, std::span<const double> b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}
bool same_result(const StepResult& a, const StepResult& b) {
  return std::memcmp(&a.reward, &b.reward, sizeof(double)) == 0 &&
         std::memcmp(&a.cost, &b.cost, sizeof(double)) == 0 && a.terminated == b.terminated &&
         a.truncated == b.truncated;
}

void require_valid(const Probe& p, const std::string& when) {
  const EnvSpec& s = p.env->spec();
  require(s.observation_space.contains(p.obs.data()),
          when + ": observation outside " + s.observation_space.describe());
  for (std::size_t k = 0; k < p.info.size(); ++k)
    require(std::isfinite(p.info[k]), when + ": info '" + s.info_fields[k] + "' is not finite");
}

void require_valid(const Probe& p, const StepResult& r, const std::string& when) {
  require_valid(p, when);
  require(std::isfinite(r.reward), when + ": reward is not finite");
  require(std::isfinite(r.cost), when + ": cost is not finite");
}

std::string at_step(int t) { return "step " + std::to_string(t); }

void check_spec(const EnvFactory& factory, const CheckOptions&) {
  Probe p(factory);
  const EnvSpec& s = p.env->spec();
  require(!s.id.empty(), "spec has no id");
  require(s.observation_space.byte_size() > 0, "observation space is empty");
  require(s.action_space.kind() != Space::Kind::kDict, "Dict action spaces are not supported");
  require(s.max_episode_steps > 0, "max_episode_steps must be positive");
  for (std::size_t i = 0; i < s.info_fields.size(); ++i)
    for (std::size_t j = i + 1; j < s.info_fields.size(); ++j)
      require(s.info_fields[i] != s.info_fields[j], "info field '" + s.info_fields[i] + "' twice");
  for (const auto& metric : s.episode_metrics)
    require(std::find(s.info_fields.begin(), s.info_fields.end(), metric) != s.info_fields.end(),
            "episode metric '" + metric + "' is not an info field");
}

void check_reset(const EnvFactory& factory, const CheckOptions& o) {
  Probe a(factory), b(factory);
  a.reset(o.seed);
  b.reset(o.seed);
  require_valid(a, "reset");
  require(same_bytes(a.obs, b.obs), "two envs reset with the same seed differ in observation");
  require(same_doubles(a.info, b.info), "two envs reset with the same seed differ in info");
  // The same env reset again with the same seed must start the same episode.
  const auto first = a.obs;
  common::Rng rng(o.seed);
  for (int t = 0; t < 5 && !a.env->episode_over(); ++t) {
    a.env->spec().action_space.sample(rng, a.action);
    a.step();
  }
  a.reset(o.seed);
  require(same_bytes(a.obs, first), "reset with the same seed after some steps differs");
}

// Steps two envs with identical seeded random actions (resetting them when an episode ends)
// and compares everything bitwise; checks spaces and finiteness on the way.
void check_trajectory(const EnvFactory& factory, const CheckOptions& o) {
  Probe a(factory), b(factory);
  common::Rng action_rng(o.seed);
  a.reset(o.seed);
  b.reset(o.seed);
  for (int t = 0; t < o.trajectory_steps; ++t) {
    a.env->spec().action_space.sample(action_rng, a.action);
    b.action = a.action;
    const StepResult ra = a.step(), rb = b.step();
    require_valid(a, ra, at_step(t));
    require(same_result(ra, rb) && same_bytes(a.obs, b.obs) && same_doubles(a.info, b.info),
            "same seed and actions gave different results at " + at_step(t));
    if (ra.terminated || ra.truncated) {
      a.reset(std::nullopt);
      b.reset(std::nullopt);
      require_valid(a, "reset after " + at_step(t));
      require(same_bytes(a.obs, b.obs), "autoreset observations differ after " + at_step(t));
    }
  }
}

// Bad actions: each must throw InvalidAction with a message and leave the env as it was, which
// is checked by stepping it and a twin that never saw the bad action.
void check_bad_actions(const EnvFactory& factory, const CheckOptions& o) {
  Probe a(factory), twin(factory);
  a.reset(o.seed);
  twin.reset(o.seed);
  const Space& space = a.env->spec().action_space;
  common::Rng rng(o.seed);
  space.sample(rng, a.action);
  const std::vector<double> good = a.action;

  std::vector<std::pair<std::string, std::vector<double>>> bad;
  for (std::size_t i = 0; i < good.size(); ++i) {
    auto with = [&](double v) {
      auto action = good;
      action[i] = v;
      return action;
    };
    bad.emplace_back("NaN in element " + std::to_string(i), with(std::nan("")));
    if (space.kind() == Space::Kind::kBox) {
      if (std::isfinite(space.high()[i]))
        bad.emplace_back("above high in element " + std::to_string(i), with(space.high()[i] + 1));
      if (std::isfinite(space.low()[i]))
        bad.emplace_back("below low in element " + std::to_string(i), with(space.low()[i] - 1));
    } else {
      bad.emplace_back("-1 in element " + std::to_string(i), with(-1));
      bad.emplace_back("n in element " + std::to_string(i),
                       with(static_cast<double>(space.nvec()[i])));
      bad.emplace_back("0.5 in element " + std::to_string(i), with(0.5));
    }
  }
  bad.emplace_back("too few elements", std::vector<double>(good.begin(), good.end() - 1));

  for (const auto& [what, action] : bad) {
    const auto obs_before = a.obs;
    bool rejected = false;
    try {
      a.env->step(action, a.obs, a.info);
    } catch (const std::invalid_argument& e) {
      rejected = std::string(e.what()).size() > 0;
    }
    require(rejected, "action with " + what + " was not rejected with an error");
    require(same_bytes(a.obs, obs_before), "rejected action (" + what + ") changed the obs buffer");
  }
  a.action = good;
  twin.action = good;
  const StepResult ra = a.step(), rb = twin.step();
  require(same_result(ra, rb) && same_bytes(a.obs, twin.obs) && same_doubles(a.info, twin.info),
          "rejected actions changed the env's state: its next step differs from a twin's");
}

// Runs one episode to its end through a VectorEnv of one and beside it a plain env: the step
// that ends it must carry the final observation and info, then the next episode's first ones.
void check_episode_end(const EnvFactory& factory, const CheckOptions& o) {
  Probe plain(factory);
  VectorEnv vec(factory, 1, 1);
  plain.reset(o.seed);
  vec.reset(o.seed);
  common::Rng rng(o.seed);
  for (int t = 0; t < o.max_steps_to_episode_end; ++t) {
    plain.env->spec().action_space.sample(rng, plain.action);
    const StepResult r = plain.step();
    vec.step(plain.action);
    if (!(r.terminated || r.truncated)) {
      require(!vec.has_final(0), "has_final set on " + at_step(t) + ", which ended no episode");
      continue;
    }
    require(vec.has_final(0), "the step that ended the episode has no final observation");
    require(same_bytes(vec.final_observation(0), plain.obs), "final observation differs");
    require(same_doubles(vec.final_info(0), plain.info), "final info differs");
    plain.reset(std::nullopt);
    require(same_bytes(vec.observation(0), plain.obs),
            "after autoreset the observation is not the new episode's first");
    return;
  }
  throw CheckFailed(
      "no episode ended within " + std::to_string(o.max_steps_to_episode_end) +
      " steps (max_episode_steps = " + std::to_string(plain.env->spec().max_episode_steps) + ")");
}

// A VectorEnv of N with T threads equals N independent envs seeded seed + i, bitwise.
void check_vector(const EnvFactory& factory, const CheckOptions& o, int threads) {
  const int n = o.vector_envs;
  std::vector<std::unique_ptr<Probe>> plain;
  for (int i = 0; i < n; ++i) {
    plain.push_back(std::make_unique<Probe>(factory));
    plain[i]->reset(o.seed + i);
  }
  VectorEnv vec(factory, n, threads);
  vec.reset(o.seed);
  for (int i = 0; i < n; ++i)
    require(same_bytes(vec.observation(i), plain[i]->obs),
            "reset observation of env " + std::to_string(i) + " differs");
  const std::size_t act = vec.spec().action_space.size();
  std::vector<double> actions(n * act);
  common::Rng rng(o.seed);
  for (int t = 0; t < o.trajectory_steps; ++t) {
    for (int i = 0; i < n; ++i)
      vec.spec().action_space.sample(rng, std::span(actions).subspan(i * act, act));
    vec.step(actions);
    for (int i = 0; i < n; ++i) {
      Probe& p = *plain[i];
      std::copy_n(actions.begin() + i * act, act, p.action.begin());
      const StepResult r = p.step();
      const std::string where = "env " + std::to_string(i) + " at " + at_step(t);
      const StepResult rv{vec.rewards()[i], vec.costs()[i], vec.terminated()[i] != 0,
                          vec.truncated()[i] != 0};
      require(same_result(r, rv), "reward/cost/flags of " + where + " differ");
      if (r.terminated || r.truncated) {
        require(same_bytes(vec.final_observation(i), p.obs), "final observation of " + where);
        p.reset(std::nullopt);
      }
      require(same_bytes(vec.observation(i), p.obs), "observation of " + where + " differs");
      require(same_doubles(vec.info(i), p.info), "info of " + where + " differs");
    }
  }
}

}  // namespace

std::vector<CheckResult> check_env(const EnvFactory& factory, const CheckOptions& options) {
  using Check = std::function<void()>;
  std::vector<std::pair<std::string, Check>> checks = {
      {"spec", [&] { check_spec(factory, options); }},
      {"reset-determinism", [&] { check_reset(factory, options); }},
      {"trajectory-determinism+spaces+finite", [&] { check_trajectory(factory, options); }},
      {"bad-actions-rejected", [&] { check_bad_actions(factory, options); }},
      {"episode-end-final-obs", [&] { check_episode_end(factory, options); }},
  };
  for (int t : options.thread_counts)
    checks.emplace_back("vector-equals-independent(N=" + std::to_string(options.vector_envs) +
                            ",T=" + std::to_string(t) + ")",
                        [&, t] { check_vector(factory, options, t); });

  std::vector<CheckResult> results;
  for (auto& [name, check] : checks) {
    CheckResult r{name, true, "ok"};
    try {
      check();
    } catch (const std::exception& e) {
      r.passed = false;
      r.detail = e.what();
    }
    results.push_back(std::move(r));
  }
  return results;
}

}  // namespace surgym::envs
