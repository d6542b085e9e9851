#include "agents/sweep/sweep_config.h"

#include <toml++/toml.h>

#include <charconv>
#include <cstdio>
#include <fstream>
#include <set>
#include <sstream>

#include "agents/learners/learners.h"

namespace surgym::agents::sweep {
namespace {

class Parser {
 public:
  Parser(std::string source, const envs::Registry& registry)
      : source_(std::move(source)), registry_(registry) {}

  [[noreturn]] void fail(const std::string& key, const std::string& problem) const {
    throw SweepConfigError(source_ + ": " + (key.empty() ? "" : key + ": ") + problem);
  }

  // Allows only these keys in a table.
  void check_keys(const toml::table& table, const std::string& where,
                  std::initializer_list<const char*> allowed) const {
    for (auto&& [key, value] : table) {
      bool known = false;
      std::string list;
      for (const char* a : allowed) {
        known = known || key.str() == a;
        list += (list.empty() ? "" : ", ") + std::string(a);
      }
      if (!known)
        fail(where.empty() ? std::string(key.str()) : where + "." + std::string(key.str()),
             "unknown key (known here: " + list + ")");
    }
  }

  // A scalar as the text the config schemas parse.
  std::string scalar(const toml::node& node, const std::string& key) const {
    if (const auto* s = node.as_string()) return s->get();
    if (const auto* i = node.as_integer()) return std::to_string(i->get());
    if (const auto* b = node.as_boolean()) return b->get() ? "true" : "false";
    if (const auto* f = node.as_floating_point()) {
      char text[32];
      const auto r = std::to_chars(text, text + sizeof text, f->get());
      return std::string(text, r.ptr);
    }
    fail(key, "expected a string, number or boolean");
  }

  std::string text(const toml::table& table, const char* key, const std::string& where,
                   bool required, std::string fallback = "") const {
    const toml::node* node = table.get(key);
    const std::string name = where.empty() ? key : where + "." + key;
    if (!node) {
      if (required) fail(name, "missing");
      return fallback;
    }
    const auto* s = node->as_string();
    if (!s) fail(name, "expected a string");
    return s->get();
  }

  long long integer(const toml::table& table, const char* key, long long low, long long high,
                    long long fallback) const {
    const toml::node* node = table.get(key);
    if (!node) return fallback;
    const auto* i = node->as_integer();
    if (!i || i->get() < low || i->get() > high)
      fail(key,
           "expected an integer in [" + std::to_string(low) + ", " + std::to_string(high) + "]");
    return i->get();
  }

  common::KeyValues key_values(const toml::node* node, const std::string& where) const {
    common::KeyValues out;
    if (!node) return out;
    const auto* table = node->as_table();
    if (!table) fail(where, "expected a table of key = value");
    for (auto&& [key, value] : *table)
      out[std::string(key.str())] = scalar(value, where + "." + std::string(key.str()));
    return out;
  }

  std::vector<std::uint64_t> seeds(const toml::node* node) const {
    if (!node) fail("seeds", "missing (a range \"1..10\" or a list [1, 2, 3])");
    std::vector<std::uint64_t> out;
    if (const auto* s = node->as_string()) {
      const std::string t = s->get();
      const auto dots = t.find("..");
      unsigned long long a = 0, b = 0;
      const bool ok =
          dots != std::string::npos &&
          std::from_chars(t.data(), t.data() + dots, a).ptr == t.data() + dots &&
          std::from_chars(t.data() + dots + 2, t.data() + t.size(), b).ptr == t.data() + t.size() &&
          dots > 0 && dots + 2 < t.size() && a <= b;
      if (!ok) fail("seeds", "'" + t + "' is not a range (want \"a..b\" with a <= b)");
      if (b - a >= 1'000'000) fail("seeds", "'" + t + "' has more than a million seeds");
      for (auto v = a; v <= b; ++v) out.push_back(v);
    } else if (const auto* list = node->as_array()) {
      for (const auto& v : *list) {
        const auto* i = v.as_integer();
        if (!i || i->get() < 0) fail("seeds", "list entries must be non-negative integers");
        out.push_back(static_cast<std::uint64_t>(i->get()));
      }
    } else {
      fail("seeds", "expected a range \"a..b\" or a list of integers");
    }
    if (out.empty()) fail("seeds", "empty list");
    if (std::set(out.begin(), out.end()).size() != out.size()) fail("seeds", "repeated seed");
    return out;
  }

  const std::string& source() const { return source_; }
  const envs::Registry& registry() const { return registry_; }

 private:
  std::string source_;
  const envs::Registry& registry_;
};

struct EnvEntry {
  std::string id, label, init_from;
  common::KeyValues args, train;  // train: hyper-parameters of this env's runs, over [train]
};

std::string grid_label(const common::KeyValues& point) {
  std::string label;
  for (const auto& [key, value] : point) label += (label.empty() ? "" : "+") + key + "=" + value;
  return label;
}

std::string run_name(const std::string& env_label, const std::string& algo, const std::string& grid,
                     std::uint64_t seed) {
  return env_label + "-" + algo + (grid.empty() ? "" : "-" + grid) + "-s" + std::to_string(seed);
}

// A name safe as a directory: no path separators, no leading dot.
bool safe_name(const std::string& s) {
  if (s.empty() || s[0] == '.' || s.size() > 200) return false;
  for (char c : s)
    if (c == '/' || c == '\\' || c == '\0' || c == '\n') return false;
  return true;
}

std::vector<std::string> parse_algos(const Parser& p, const toml::table& root) {
  std::vector<std::string> algos;
  const auto* algo_list = root.get_as<toml::array>("algos");
  if (!algo_list) p.fail("algos", "missing (a list, e.g. [\"ppo\", \"lppo\"])");
  for (const auto& a : *algo_list) {
    const auto* s = a.as_string();
    if (!s) p.fail("algos", "entries must be strings");
    try {
      learner_for(s->get());
    } catch (const common::ConfigError&) {
      p.fail("algos", "unknown algorithm '" + s->get() + "' (known: " + algo_names() + ")");
    }
    if (std::find(algos.begin(), algos.end(), s->get()) != algos.end())
      p.fail("algos", "'" + s->get() + "' twice");
    algos.push_back(s->get());
  }
  if (algos.empty()) p.fail("algos", "empty list");
  return algos;
}

std::vector<EnvEntry> parse_envs(const Parser& p, const toml::table& root) {
  const envs::Registry& registry = p.registry();
  std::vector<EnvEntry> env_entries;
  const auto* env_array = root.get_as<toml::array>("envs");
  if (!env_array || env_array->empty())
    p.fail("envs", "missing: at least one [[envs]] table with an id");
  for (std::size_t k = 0; k < env_array->size(); ++k) {
    const std::string where = "envs[" + std::to_string(k) + "]";
    const auto* t = (*env_array)[k].as_table();
    if (!t) p.fail(where, "expected a table");
    p.check_keys(*t, where, {"id", "label", "args", "init_from", "train"});
    EnvEntry e;
    e.id = p.text(*t, "id", where, true);
    if (!registry.has(e.id)) {
      std::string known;
      for (const auto& id : registry.ids()) known += (known.empty() ? "" : ", ") + id;
      p.fail(where + ".id", "unknown env '" + e.id + "' (known: " + known + ")");
    }
    e.label = p.text(*t, "label", where, false, e.id);
    if (!safe_name(e.label)) p.fail(where + ".label", "'" + e.label + "' cannot name a directory");
    e.args = p.key_values(t->get("args"), where + ".args");
    e.init_from = p.text(*t, "init_from", where, false);
    e.train = p.key_values(t->get("train"), where + ".train");
    try {
      registry.factory(e.id, e.args);
    } catch (const std::exception& error) {
      p.fail(where + ".args", error.what());
    }
    for (const auto& other : env_entries)
      if (other.label == e.label) p.fail(where + ".label", "'" + e.label + "' used twice");
    env_entries.push_back(std::move(e));
  }
  for (const auto& e : env_entries) {
    if (e.init_from.empty()) continue;
    const auto parent = std::find_if(env_entries.begin(), env_entries.end(),
                                     [&](const EnvEntry& o) { return o.label == e.init_from; });
    if (parent == env_entries.end() || parent->label == e.label)
      p.fail("envs." + e.label + ".init_from", "'" + e.init_from + "' is no other env's label");
    if (!parent->init_from.empty())
      p.fail("envs." + e.label + ".init_from", "'" + e.init_from +
                                                   "' itself starts from another env (one level "
                                                   "of fine-tuning only)");
  }
  return env_entries;
}

// The final evaluation of every run: [eval].
struct EvalSettings {
  int episodes = 10;
  std::uint64_t seed = 1000000;
  bool video = false, stochastic = false;
  std::vector<EvalTarget> targets;  // besides the training env
};

EvalSettings parse_eval(const Parser& p, const toml::table& root) {
  EvalSettings settings;
  if (const toml::node* node = root.get("eval")) {
    const auto* t = node->as_table();
    if (!t) p.fail("eval", "expected a table");
    p.check_keys(*t, "eval", {"episodes", "seed", "video", "stochastic", "envs"});
    if (const toml::node* e = t->get("episodes")) {
      const auto* i = e->as_integer();
      if (!i || i->get() < 1 || i->get() > 1'000'000)
        p.fail("eval.episodes", "expected an integer in [1, 1000000]");
      settings.episodes = static_cast<int>(i->get());
    }
    if (const toml::node* e = t->get("seed")) {
      const auto* i = e->as_integer();
      if (!i || i->get() < 0) p.fail("eval.seed", "expected a non-negative integer");
      settings.seed = static_cast<std::uint64_t>(i->get());
    }
    if (const toml::node* e = t->get("video")) {
      const auto* b = e->as_boolean();
      if (!b) p.fail("eval.video", "expected true or false");
      settings.video = b->get();
    }
    if (const toml::node* e = t->get("stochastic")) {
      const auto* b = e->as_boolean();
      if (!b) p.fail("eval.stochastic", "expected true or false");
      settings.stochastic = b->get();
    }
    if (const toml::node* e = t->get("envs")) {
      const auto* list = e->as_array();
      if (!list) p.fail("eval.envs", "expected [[eval.envs]] tables");
      for (std::size_t k = 0; k < list->size(); ++k) {
        const std::string where = "eval.envs[" + std::to_string(k) + "]";
        const auto* et = (*list)[k].as_table();
        if (!et) p.fail(where, "expected a table");
        p.check_keys(*et, where, {"label", "args"});
        EvalTarget target{p.text(*et, "label", where, true),
                          p.key_values(et->get("args"), where + ".args")};
        if (!safe_name(target.label))
          p.fail(where + ".label", "'" + target.label + "' cannot name a file");
        settings.targets.push_back(std::move(target));
      }
    }
  }
  return settings;
}

// [[exclude]]: (env label, algo) pairs, "" = any.
std::vector<std::pair<std::string, std::string>> parse_exclusions(
    const Parser& p, const toml::table& root, const std::vector<EnvEntry>& env_entries,
    const std::vector<std::string>& algos) {
  std::vector<std::pair<std::string, std::string>> excluded;  // (env label, algo), "" = any
  if (const toml::node* node = root.get("exclude")) {
    const auto* list = node->as_array();
    if (!list) p.fail("exclude", "expected [[exclude]] tables");
    for (std::size_t k = 0; k < list->size(); ++k) {
      const std::string where = "exclude[" + std::to_string(k) + "]";
      const auto* t = (*list)[k].as_table();
      if (!t) p.fail(where, "expected a table");
      p.check_keys(*t, where, {"env", "algo"});
      const std::string env = p.text(*t, "env", where, false),
                        algo = p.text(*t, "algo", where, false);
      if (env.empty() && algo.empty()) p.fail(where, "names neither env nor algo");
      if (!env.empty() && std::none_of(env_entries.begin(), env_entries.end(),
                                       [&](const EnvEntry& e) { return e.label == env; }))
        p.fail(where + ".env", "'" + env + "' is no env label");
      if (!algo.empty() && std::find(algos.begin(), algos.end(), algo) == algos.end())
        p.fail(where + ".algo", "'" + algo + "' is not one of the sweep's algos");
      excluded.emplace_back(env, algo);
    }
  }
  return excluded;
}

}  // namespace

nlohmann::json RunSpec::to_json() const {
  nlohmann::json evals_json = nlohmann::json::array();
  for (const auto& e : evals) evals_json.push_back({{"label", e.label}, {"args", e.args}});
  // Hyper-parameters added after sweeps were first written stay out at their defaults, so that
  // those sweeps keep their hashes and their directories resume.
  const common::KeyValues defaults = learner_for(algo).parse({{"algo", algo}});
  common::KeyValues described = params;
  for (const char* later :
       {"cost_gamma", "cost_gae_lambda", "lambda_optimizer", "lambda_cost_window",
        "lambda_cost_metric", "stagger_steps", "reward_critic_state", "lambda_kp", "lambda_kd"}) {
    const auto it = described.find(later);
    if (it != described.end() && it->second == defaults.at(later)) described.erase(it);
  }
  nlohmann::json json = {{"name", name},           {"env", env_id},
                         {"env_label", env_label}, {"env_args", env_args},
                         {"algo", algo},           {"grid", grid_label},
                         {"params", described},    {"seed", seed},
                         {"threads", threads},     {"checkpoint_every", checkpoint_every},
                         {"init_from", init_from}, {"eval_episodes", eval_episodes},
                         {"eval_seed", eval_seed}, {"video", video},
                         {"evals", evals_json},    {"shard_key", shard_key}};
  // Only when set, so that the sweeps written before the key keep their hashes.
  if (eval_stochastic) json["eval_stochastic"] = true;
  return json;
}

RunSpec RunSpec::from_json(const nlohmann::json& j) {
  try {
    RunSpec r;
    r.name = j.at("name").get<std::string>();
    r.env_id = j.at("env").get<std::string>();
    r.env_label = j.at("env_label").get<std::string>();
    r.env_args = j.at("env_args").get<common::KeyValues>();
    r.algo = j.at("algo").get<std::string>();
    r.grid_label = j.at("grid").get<std::string>();
    r.params = j.at("params").get<common::KeyValues>();
    r.seed = j.at("seed").get<std::uint64_t>();
    r.threads = j.at("threads").get<int>();
    r.checkpoint_every = j.at("checkpoint_every").get<int>();
    r.init_from = j.at("init_from").get<std::string>();
    r.eval_episodes = j.at("eval_episodes").get<int>();
    r.eval_seed = j.at("eval_seed").get<std::uint64_t>();
    r.video = j.at("video").get<bool>();
    r.eval_stochastic = j.value("eval_stochastic", false);
    for (const auto& e : j.at("evals"))
      r.evals.push_back({e.at("label").get<std::string>(), e.at("args").get<common::KeyValues>()});
    r.shard_key = j.at("shard_key").get<int>();
    return r;
  } catch (const nlohmann::json::exception& e) {
    throw std::runtime_error(std::string("not a sweep run spec: ") + e.what());
  }
}

std::vector<const RunSpec*> Sweep::shard(int index, int count) const {
  std::vector<const RunSpec*> out;
  for (const auto& r : runs)
    if (r.shard_key % count == index) out.push_back(&r);
  return out;
}

std::string content_hash(const std::string& text) {
  std::uint64_t h = 1469598103934665603ull;
  for (unsigned char c : text) {
    h ^= c;
    h *= 1099511628211ull;
  }
  char out[17];
  std::snprintf(out, sizeof out, "%016llx", static_cast<unsigned long long>(h));
  return out;
}

std::pair<int, int> parse_shard(const std::string& text) {
  const auto slash = text.find('/');
  int i = -1, n = 0;
  const bool ok = slash != std::string::npos &&
                  std::from_chars(text.data(), text.data() + slash, i).ptr == text.data() + slash &&
                  std::from_chars(text.data() + slash + 1, text.data() + text.size(), n).ptr ==
                      text.data() + text.size() &&
                  n >= 1 && i >= 0 && i < n;
  if (!ok)
    throw std::invalid_argument("--shard '" + text + "': want i/n with 0 <= i < n, e.g. 0/4");
  return {i, n};
}

Sweep parse_sweep(const std::string& text, const std::string& source,
                  const envs::Registry& registry) {
  toml::table root;
  try {
    root = toml::parse(text, source);
  } catch (const toml::parse_error& e) {
    std::ostringstream where;
    where << source << ":" << e.source().begin.line << ":" << e.source().begin.column;
    throw SweepConfigError(where.str() + ": " + std::string(e.description()));
  }
  const Parser p(source, registry);
  p.check_keys(root, "",
               {"name", "description", "algos", "seeds", "threads", "checkpoint_every", "envs",
                "train", "algo", "grid", "eval", "exclude"});
  Sweep sweep;
  sweep.name = p.text(root, "name", "", true);
  if (!safe_name(sweep.name)) p.fail("name", "'" + sweep.name + "' cannot name a directory");
  sweep.description = p.text(root, "description", "", false);
  const int threads = static_cast<int>(p.integer(root, "threads", 1, 1024, 1));
  const int checkpoint_every =
      static_cast<int>(p.integer(root, "checkpoint_every", 1, 1'000'000, 20));

  const std::vector<std::string> algos = parse_algos(p, root);
  const auto seeds = p.seeds(root.get("seeds"));

  const std::vector<EnvEntry> env_entries = parse_envs(p, root);

  // Hyper-parameters: [train], [algo.<name>], env train tables, [grid].
  std::set<std::string> param_names;
  for (const auto& algo : algos)
    for (const auto& field : learner_for(algo).describe()) param_names.insert(field.name);
  const auto check_params = [&](const common::KeyValues& kv, const std::string& where) {
    for (const auto& [key, value] : kv)
      if (!param_names.count(key))
        p.fail(where + "." + key, "unknown key (a hyper-parameter of surgym train --help)");
  };
  const common::KeyValues train = p.key_values(root.get("train"), "train");
  check_params(train, "train");
  for (const auto& e : env_entries) check_params(e.train, "envs." + e.label + ".train");
  std::map<std::string, common::KeyValues> per_algo;
  if (const toml::node* node = root.get("algo")) {
    const auto* t = node->as_table();
    if (!t) p.fail("algo", "expected tables [algo.<name>]");
    for (auto&& [key, value] : *t) {
      const std::string name(key.str());
      if (std::find(algos.begin(), algos.end(), name) == algos.end())
        p.fail("algo." + name, "not one of the sweep's algos");
      per_algo[name] = p.key_values(&value, "algo." + name);
      check_params(per_algo[name], "algo." + name);
    }
  }
  std::vector<std::pair<std::string, std::vector<std::string>>> grid_axes;
  if (const toml::node* node = root.get("grid")) {
    const auto* t = node->as_table();
    if (!t) p.fail("grid", "expected a table of key = [values]");
    for (auto&& [key, value] : *t) {
      const std::string name = "grid." + std::string(key.str());
      if (!param_names.count(std::string(key.str())))
        p.fail(name, "unknown key (a hyper-parameter of surgym train --help)");
      const auto* list = value.as_array();
      if (!list) p.fail(name, "expected a list of values");
      if (list->empty()) p.fail(name, "empty list: the grid would have no points");
      std::vector<std::string> values;
      for (const auto& v : *list) values.push_back(p.scalar(v, name));
      grid_axes.emplace_back(std::string(key.str()), std::move(values));
    }
  }
  if (train.count("algo")) p.fail("train.algo", "set the algorithms with algos = [...]");
  // Every grid point: the cartesian product of the axes.
  std::vector<common::KeyValues> points(1);
  for (const auto& [key, values] : grid_axes) {
    std::vector<common::KeyValues> next;
    for (const auto& point : points)
      for (const auto& v : values) {
        auto q = point;
        q[key] = v;
        next.push_back(std::move(q));
      }
    points = std::move(next);
  }

  const EvalSettings eval = parse_eval(p, root);

  const auto excluded = parse_exclusions(p, root, env_entries, algos);

  // Expansion: parents first (envs without init_from), each chain on one shard.
  std::map<std::string, int> root_key;  // name of a parent run -> its shard key
  int next_key = 0;
  for (int pass = 0; pass < 2; ++pass)
    for (const auto& e : env_entries) {
      if ((pass == 0) != e.init_from.empty()) continue;
      for (const auto& algo : algos) {
        const bool skip = std::any_of(excluded.begin(), excluded.end(), [&](const auto& x) {
          return (x.first.empty() || x.first == e.label) && (x.second.empty() || x.second == algo);
        });
        if (skip) continue;
        for (const auto& point : points)
          for (const auto seed : seeds) {
            RunSpec r;
            r.env_id = e.id;
            r.env_label = e.label;
            r.env_args = e.args;
            r.algo = algo;
            r.grid_label = grid_label(point);
            r.seed = seed;
            r.threads = threads;
            r.checkpoint_every = checkpoint_every;
            r.eval_episodes = eval.episodes;
            r.eval_seed = eval.seed;
            r.video = eval.video;
            r.eval_stochastic = eval.stochastic;
            r.name = run_name(e.label, algo, r.grid_label, seed);
            if (!safe_name(r.name)) p.fail("grid", "run name '" + r.name + "' is not a file name");
            common::KeyValues given = train;
            for (const auto& [k, v] : per_algo[algo]) given[k] = v;
            for (const auto& [k, v] : e.train) given[k] = v;
            for (const auto& [k, v] : point) given[k] = v;
            given["algo"] = algo;
            try {
              r.params = learner_for(algo).complete(given);
            } catch (const std::exception& error) {
              p.fail("run " + r.name, error.what());
            }
            if (r.threads > learner_for(algo).num_envs(r.params))
              p.fail("threads", std::to_string(r.threads) + " exceeds num_envs " +
                                    std::to_string(learner_for(algo).num_envs(r.params)) +
                                    " of run " + r.name);
            r.evals.push_back({"", {}});
            for (const auto& target : eval.targets) {
              common::KeyValues args = e.args;
              for (const auto& [k, v] : target.args) args[k] = v;
              try {
                registry.factory(e.id, args);
              } catch (const std::exception& error) {
                p.fail("eval.envs." + target.label, error.what());
              }
              r.evals.push_back(target);
            }
            if (e.init_from.empty()) {
              r.shard_key = next_key++;
              root_key[r.name] = r.shard_key;
            } else {
              r.init_from = run_name(e.init_from, algo, r.grid_label, seed);
              const auto parent = root_key.find(r.init_from);
              if (parent == root_key.end())
                p.fail(
                    "envs." + e.label + ".init_from",
                    "run " + r.init_from + " is excluded, so " + r.name + " cannot start from it");
              r.shard_key = parent->second;
            }
            sweep.runs.push_back(std::move(r));
          }
      }
    }
  if (sweep.runs.empty()) p.fail("exclude", "every combination is excluded: no runs");

  nlohmann::json all = nlohmann::json::array();
  for (const auto& r : sweep.runs) all.push_back(r.to_json());
  sweep.hash = content_hash(all.dump());
  return sweep;
}

Sweep load_sweep(const std::filesystem::path& path, const envs::Registry& registry) {
  std::ifstream in(path);
  if (!in) throw SweepConfigError(path.string() + ": cannot read the sweep file");
  std::ostringstream text;
  text << in.rdbuf();
  return parse_sweep(text.str(), path.string(), registry);
}

}  // namespace surgym::agents::sweep
