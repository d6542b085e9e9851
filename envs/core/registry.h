// The env registry: make("ColonNav-v0", {{"colon", "C2"}}) builds a configured env.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "common/config.h"
#include "envs/core/env.h"

namespace surgym::envs {

// Builds a fresh env each call (a VectorEnv or the env checker needs several identical ones).
using EnvFactory = std::function<std::unique_ptr<Env>()>;

struct EnvEntry {
  std::string id;
  std::string summary;  // one line for list-envs
  std::function<std::unique_ptr<Env>(const common::KeyValues&)> make;
  std::function<std::vector<common::FieldInfo>()> arguments;
  // Arguments that keep the env's episodes short, for smoke tests and the env checker.
  common::KeyValues quick_check_args;
};

class Registry {
 public:
  // The process-wide registry; programs register the envs they ship at startup.
  static Registry& global();

  // Throws std::invalid_argument if the id is taken.
  void add(EnvEntry entry);
  bool has(const std::string& id) const;
  // Throws std::invalid_argument listing the registered ids for an unknown id.
  const EnvEntry& entry(const std::string& id) const;
  // Throws as entry() does, or common::ConfigError for bad arguments.
  std::unique_ptr<Env> make(const std::string& id, const common::KeyValues& args = {}) const;
  // A factory bound to id and args; the arguments are validated now, not at first call.
  EnvFactory factory(const std::string& id, const common::KeyValues& args = {}) const;
  std::vector<std::string> ids() const;

 private:
  std::vector<EnvEntry> entries_;
};

// Registers an env whose constructor takes its Config and whose Config has
// `static const common::ConfigSchema<Config>& schema()`.
template <class EnvT, class Config>
void register_env(Registry& registry, std::string id, std::string summary,
                  common::KeyValues quick_check_args = {}) {
  registry.add({std::move(id), std::move(summary),
                [](const common::KeyValues& args) -> std::unique_ptr<Env> {
                  return std::make_unique<EnvT>(Config::schema().parse(args));
                },
                [] { return Config::schema().describe(); }, std::move(quick_check_args)});
}

}  // namespace surgym::envs
