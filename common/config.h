// Typed per-env configuration: each env declares its Config struct's fields once (name,
// member, allowed values, one-line doc); parsing `key=value` arguments, printing the argument
// table and saving the config beside results all come from that one declaration.
#pragma once

#include <algorithm>
#include <charconv>
#include <concepts>
#include <functional>
#include <iomanip>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace surgym::common {

using KeyValues = std::map<std::string, std::string>;

// A bad key or value; the message names the key and what is allowed.
class ConfigError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

// One row of an env's argument table.
struct FieldInfo {
  std::string name;
  std::string default_value;
  std::string allowed;  // e.g. "integer in [0, 200]", "one of: state, pixels"
  std::string doc;
};

// Splits "key=value" into its parts; throws ConfigError when there is no '=' or no key.
std::pair<std::string, std::string> split_key_value(const std::string& argument);

template <class Config>
class ConfigSchema {
 public:
  explicit ConfigSchema(std::string owner) : owner_(std::move(owner)) {}

  ConfigSchema& integer(std::string name, int Config::*member, int low, int high, std::string doc) {
    return add(
        std::move(name), range_text("integer", low, high), std::move(doc),
        [=](Config& c, const std::string& v) { return parse_in_range(v, low, high, c.*member); },
        [=](const Config& c) { return std::to_string(c.*member); });
  }

  ConfigSchema& integer(std::string name, long long Config::*member, long long low, long long high,
                        std::string doc) {
    return add(
        std::move(name), range_text("integer", double(low), double(high)), std::move(doc),
        [=](Config& c, const std::string& v) { return parse_in_range(v, low, high, c.*member); },
        [=](const Config& c) { return std::to_string(c.*member); });
  }

  ConfigSchema& real(std::string name, double Config::*member, double low, double high,
                     std::string doc) {
    return add(
        std::move(name), range_text("number", low, high), std::move(doc),
        [=](Config& c, const std::string& v) { return parse_in_range(v, low, high, c.*member); },
        [=](const Config& c) { return number_text(c.*member); });
  }

  ConfigSchema& boolean(std::string name, bool Config::*member, std::string doc) {
    return add(
        std::move(name), "true or false", std::move(doc),
        [=](Config& c, const std::string& v) {
          if (v != "true" && v != "1" && v != "false" && v != "0") return false;
          c.*member = v == "true" || v == "1";
          return true;
        },
        [=](const Config& c) { return std::string(c.*member ? "true" : "false"); });
  }

  ConfigSchema& choice(std::string name, std::string Config::*member,
                       std::vector<std::string> values, std::string doc) {
    std::string allowed = "one of: ";
    for (std::size_t i = 0; i < values.size(); ++i) allowed += (i ? ", " : "") + values[i];
    return add(
        std::move(name), allowed, std::move(doc),
        [=](Config& c, const std::string& v) {
          for (const auto& value : values)
            if (value == v) {
              c.*member = v;
              return true;
            }
          return false;
        },
        [=](const Config& c) { return c.*member; });
  }

  // A free-form string (a path, a preset name checked later by the env).
  ConfigSchema& text(std::string name, std::string Config::*member, std::string allowed,
                     std::string doc) {
    return add(
        std::move(name), std::move(allowed), std::move(doc),
        [=](Config& c, const std::string& v) {
          c.*member = v;
          return true;
        },
        [=](const Config& c) { return c.*member; });
  }

  // Adds every field of `part`, the schema of one of Config's base classes: a config composed
  // of parts (an algorithm's, a network's, ...) reads and writes as one flat list of keys.
  // Fields named in `except` are left out (a config that fixes or redefines them).
  template <class Part>
  requires std::derived_from<Config, Part> ConfigSchema& include(
      const ConfigSchema<Part>& part, std::initializer_list<std::string_view> except = {}) {
    for (const auto& f : part.fields_)
      if (std::find(except.begin(), except.end(), f.info.name) == except.end())
        fields_.push_back(
            {f.info,
             [set = f.set](Config& c, const std::string& v) {
               return set(static_cast<Part&>(c), v);
             },
             [get = f.get](const Config& c) { return get(static_cast<const Part&>(c)); }});
    return *this;
  }

  // Defaults overridden by `args`; throws ConfigError on an unknown key or a bad value.
  Config parse(const KeyValues& args) const {
    Config config;
    for (const auto& [key, value] : args) {
      const Field* field = find(key);
      if (field == nullptr) {
        std::string known;
        for (const auto& f : fields_) known += (known.empty() ? "" : ", ") + f.info.name;
        throw ConfigError(owner_ + ": unknown argument '" + key + "'; known arguments: " + known);
      }
      if (!field->set(config, value))
        throw ConfigError(owner_ + ": bad value '" + value + "' for '" + key + "': expected " +
                          field->info.allowed);
    }
    return config;
  }

  KeyValues to_key_values(const Config& config) const {
    KeyValues out;
    for (const auto& f : fields_) out[f.info.name] = f.get(config);
    return out;
  }

  std::vector<FieldInfo> describe() const {
    const Config defaults;
    std::vector<FieldInfo> out;
    for (const auto& f : fields_) {
      FieldInfo info = f.info;
      info.default_value = f.get(defaults);
      out.push_back(std::move(info));
    }
    return out;
  }

 private:
  struct Field {
    FieldInfo info;
    std::function<bool(Config&, const std::string&)> set;  // false: value not allowed
    std::function<std::string(const Config&)> get;
  };

  ConfigSchema& add(std::string name, std::string allowed, std::string doc, auto set, auto get) {
    fields_.push_back({{std::move(name), "", std::move(allowed), std::move(doc)}, set, get});
    return *this;
  }
  const Field* find(const std::string& key) const {
    for (const auto& f : fields_)
      if (f.info.name == key) return &f;
    return nullptr;
  }
  // The whole string must be a number in [low, high]; the negated comparison rejects NaN.
  template <class T>
  static bool parse_in_range(const std::string& text, T low, T high, T& out) {
    T parsed{};
    const char* end = text.data() + text.size();
    const auto [stop, error] = std::from_chars(text.data(), end, parsed);
    if (error != std::errc() || stop != end || !(parsed >= low && parsed <= high)) return false;
    out = parsed;
    return true;
  }
  static std::string number_text(double v) {
    std::ostringstream s;
    s << std::setprecision(12) << v;
    return s.str();
  }
  static std::string range_text(const char* kind, double low, double high) {
    return std::string(kind) + " in [" + number_text(low) + ", " + number_text(high) + "]";
  }

  template <class>
  friend class ConfigSchema;

  std::string owner_;
  std::vector<Field> fields_;
};

}  // namespace surgym::common
