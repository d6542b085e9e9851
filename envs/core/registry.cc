#include "envs/core/registry.h"

#include <algorithm>
#include <stdexcept>

namespace surgym::envs {

Registry& Registry::global() {
  static Registry registry;
  return registry;
}

void Registry::add(EnvEntry entry) {
  if (has(entry.id)) throw std::invalid_argument("env id '" + entry.id + "' is registered twice");
  entries_.push_back(std::move(entry));
  std::sort(entries_.begin(), entries_.end(),
            [](const EnvEntry& a, const EnvEntry& b) { return a.id < b.id; });
}

bool Registry::has(const std::string& id) const {
  return std::any_of(entries_.begin(), entries_.end(),
                     [&](const EnvEntry& e) { return e.id == id; });
}

const EnvEntry& Registry::entry(const std::string& id) const {
  for (const auto& e : entries_)
    if (e.id == id) return e;
  std::string known;
  for (const auto& e : entries_) known += (known.empty() ? "" : ", ") + e.id;
  throw std::invalid_argument("unknown env id '" + id + "'; registered: " + known);
}

std::unique_ptr<Env> Registry::make(const std::string& id, const common::KeyValues& args) const {
  return entry(id).make(args);
}

EnvFactory Registry::factory(const std::string& id, const common::KeyValues& args) const {
  const EnvEntry& e = entry(id);
  e.make(args);  // validate the arguments once, here, where the error is easy to attribute
  return [make = e.make, args] { return make(args); };
}

std::vector<std::string> Registry::ids() const {
  std::vector<std::string> out;
  for (const auto& e : entries_) out.push_back(e.id);
  return out;
}

}  // namespace surgym::envs
