#include "agents/verify/property.h"

#include <charconv>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <stdexcept>

namespace surgym::agents::verify {
namespace {

using nlohmann::json;

constexpr const char* kFormat = "surgym-properties-v1";

// Shortest text that reads back as v; `fixed` avoids exponents (VNN-LIB wants decimals).
std::string number(double v, bool fixed = false) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char text[400];
  const auto r = fixed ? std::to_chars(text, text + sizeof text, v, std::chars_format::fixed)
                       : std::to_chars(text, text + sizeof text, v);
  std::string s(text, r.ptr);
  if (fixed && s.find('.') == std::string::npos) s += ".0";
  return s;
}

std::string where(const Postcondition& post, std::size_t index) {
  return post.origin.empty() ? "postcondition " + std::to_string(index) : post.origin;
}

// Errors of one property: "SOURCE: property 'NAME': what".
struct Context {
  const std::string& source;
  std::string name;
  [[noreturn]] void fail(const std::string& what) const {
    throw std::invalid_argument(
        source + ": " + (name.empty() ? std::string() : "property '" + name + "': ") + what);
  }
};

int integer(const Context& c, const json& value, const std::string& what) {
  if (!value.is_number_integer()) c.fail(what + " must be an integer, not " + value.dump());
  return value.get<int>();
}

Postcondition parse_postcondition(const Context& c, const json& p, const std::string& origin) {
  Postcondition post;
  post.origin = origin;
  if (!p.is_object() || p.contains("not_argmax") == p.contains("greater"))
    c.fail(origin +
           ": expected {\"not_argmax\": i, \"head\": h} or {\"greater\": [j, i], "
           "\"head\": h}, not " +
           p.dump());
  for (const auto& [key, value] : p.items())
    if (key != "not_argmax" && key != "greater" && key != "head")
      c.fail(origin + ": unknown key '" + key + "' (known: not_argmax, greater, head)");
  if (p.contains("head")) post.head = integer(c, p["head"], origin + ": head");
  if (p.contains("not_argmax")) {
    post.kind = Postcondition::Kind::kNotArgmax;
    post.action = integer(c, p["not_argmax"], origin + ": not_argmax");
  } else {
    const json& g = p["greater"];
    if (!g.is_array() || g.size() != 2)
      c.fail(origin + ": greater must be [j, i] (meaning y_j > y_i), not " + g.dump());
    post.kind = Postcondition::Kind::kGreater;
    post.greater = integer(c, g[0], origin + ": greater[0]");
    post.action = integer(c, g[1], origin + ": greater[1]");
  }
  return post;
}

}  // namespace

std::vector<Property> parse_properties(const std::string& text, const std::string& source) {
  json root;
  try {
    root = json::parse(text);
  } catch (const json::exception& e) {
    throw std::invalid_argument(source + ": not valid JSON: " + e.what());
  }
  const Context file{source, ""};
  if (!root.is_object() || !root.contains("format") || root["format"] != kFormat)
    file.fail(std::string("not a property file (\"format\" must be \"") + kFormat + "\")");
  if (!root.contains("properties") || !root["properties"].is_array() || root["properties"].empty())
    file.fail("\"properties\" must be a non-empty array");
  std::vector<Property> out;
  std::set<std::string> names;
  std::size_t index = 0;
  for (const json& p : root["properties"]) {
    Context c{source, ""};
    if (!p.is_object()) c.fail("properties[" + std::to_string(index) + "] is not an object");
    if (!p.contains("name") || !p["name"].is_string() || p["name"].get<std::string>().empty())
      c.fail("properties[" + std::to_string(index) + "] needs a \"name\" (a non-empty string)");
    Property prop;
    prop.name = c.name = p["name"].get<std::string>();
    if (prop.name.find_first_of("/\\") != std::string::npos || prop.name[0] == '.')
      c.fail("the name must not contain '/' or '\\' or start with '.' (it names files)");
    if (!names.insert(prop.name).second) c.fail("the name is given twice");
    if (p.contains("description") && p["description"].is_string())
      prop.description = p["description"].get<std::string>();
    if (!p.contains("input_bounds") || !p["input_bounds"].is_array())
      c.fail("needs \"input_bounds\": one [low, high] per input");
    std::size_t i = 0;
    for (const json& b : p["input_bounds"]) {
      const std::string at = "input_bounds[" + std::to_string(i++) + "]";
      if (!b.is_array() || b.size() != 2) c.fail(at + ": expected [low, high], not " + b.dump());
      for (const json& v : b)
        if (!v.is_number())
          c.fail(at + ": bound " + v.dump() + " is not a number (NaN is not allowed)");
      prop.low.push_back(b[0].get<double>());
      prop.high.push_back(b[1].get<double>());
    }
    if (p.contains("forbidden_action")) {
      Postcondition post;
      post.kind = Postcondition::Kind::kNotArgmax;
      post.action = integer(c, p["forbidden_action"], "forbidden_action");
      post.origin = "forbidden_action";
      prop.postconditions.push_back(post);
    }
    if (p.contains("postconditions")) {
      const json& list = p["postconditions"];
      if (!list.is_array()) c.fail("\"postconditions\" must be an array");
      for (std::size_t k = 0; k < list.size(); ++k)
        prop.postconditions.push_back(
            parse_postcondition(c, list[k], "postconditions[" + std::to_string(k) + "]"));
    }
    if (prop.postconditions.empty())
      c.fail("no postcondition (give \"forbidden_action\" or \"postconditions\")");
    out.push_back(std::move(prop));
    ++index;
  }
  return out;
}

std::vector<Property> read_properties(const std::filesystem::path& path) {
  std::ifstream file(path);
  if (!file) throw std::runtime_error(path.string() + ": cannot open the property file");
  std::ostringstream text;
  text << file.rdbuf();
  return parse_properties(text.str(), path.string());
}

void check_properties(const std::vector<Property>& properties, const ReluNetwork& net,
                      const std::string& source) {
  for (const Property& p : properties) {
    const Context c{source, p.name};
    if (p.low.size() != p.high.size())
      c.fail(std::to_string(p.low.size()) + " low bounds but " + std::to_string(p.high.size()) +
             " high bounds");
    if (static_cast<int>(p.low.size()) != net.input_size())
      c.fail(std::to_string(p.low.size()) + " input bounds for a network of " +
             std::to_string(net.input_size()) + " inputs");
    for (std::size_t i = 0; i < p.low.size(); ++i) {
      const std::string at = "input_bounds[" + std::to_string(i) + "]";
      if (!std::isfinite(p.low[i]) || !std::isfinite(p.high[i]))
        c.fail(at + ": [" + number(p.low[i]) + ", " + number(p.high[i]) +
               "] is not a pair of finite numbers");
      if (p.low[i] > p.high[i])
        c.fail(at + ": empty interval [" + number(p.low[i]) + ", " + number(p.high[i]) +
               "] (low > high)");
    }
    if (p.postconditions.empty()) c.fail("no postcondition");
    for (std::size_t k = 0; k < p.postconditions.size(); ++k) {
      const Postcondition& post = p.postconditions[k];
      const std::string at = where(post, k);
      if (post.head < 0 || post.head >= net.head_count())
        c.fail(at + ": head " + std::to_string(post.head) + " is out of range (the network has " +
               std::to_string(net.head_count()) + (net.head_count() == 1 ? " head)" : " heads)"));
      const int n = net.heads()[post.head];
      const bool greater = post.kind == Postcondition::Kind::kGreater;
      for (int a :
           greater ? std::vector<int>{post.greater, post.action} : std::vector<int>{post.action})
        if (a < 0 || a >= n)
          c.fail(at + ": action " + std::to_string(a) + " is out of range (head " +
                 std::to_string(post.head) + " has " + std::to_string(n) + " outputs: 0.." +
                 std::to_string(n - 1) + ")");
      if (greater && post.greater == post.action)
        c.fail(at + ": greater [" + std::to_string(post.greater) + ", " +
               std::to_string(post.action) + "] compares a logit with itself");
    }
  }
}

std::vector<Property> load_properties(const std::filesystem::path& path, const ReluNetwork& net) {
  auto properties = read_properties(path);
  check_properties(properties, net, path.string());
  return properties;
}

bool violates(const Postcondition& post, const ReluNetwork& net, std::span<const double> y) {
  const int off = net.head_offset(post.head);
  const double yi = y[off + post.action];
  if (post.kind == Postcondition::Kind::kGreater) return !(y[off + post.greater] > yi);
  for (int j = 0; j < net.heads()[post.head]; ++j)
    if (j != post.action && !(y[off + j] <= yi)) return false;
  return true;
}

bool violates(const Property& property, const ReluNetwork& net, std::span<const double> y) {
  for (const Postcondition& post : property.postconditions)
    if (violates(post, net, y)) return true;
  return false;
}

std::string describe(const Postcondition& post) {
  const std::string head = " (head " + std::to_string(post.head) + ")";
  if (post.kind == Postcondition::Kind::kGreater)
    return "y_" + std::to_string(post.greater) + " > y_" + std::to_string(post.action) + head;
  return "action " + std::to_string(post.action) + head + " is not the argmax";
}

std::string to_vnnlib(const Property& property, const ReluNetwork& net) {
  std::ostringstream out;
  out << "; surgym property '" << property.name << "'";
  if (!property.description.empty()) out << ": " << property.description;
  out << "\n; network " << net.describe() << " (its .nnet export): X_i are the raw inputs, Y_j the"
      << " logits\n; the assertions state the UNSAFE region: sat = the property is violated\n";
  for (int i = 0; i < net.input_size(); ++i) out << "(declare-const X_" << i << " Real)\n";
  for (int j = 0; j < net.output_size(); ++j) out << "(declare-const Y_" << j << " Real)\n";
  out << "\n; precondition\n";
  for (int i = 0; i < net.input_size(); ++i) {
    out << "(assert (>= X_" << i << " " << number(property.low[i], true) << "))\n";
    out << "(assert (<= X_" << i << " " << number(property.high[i], true) << "))\n";
  }
  // Each postcondition's violation is a conjunction of comparisons; the property is violated
  // when any of them is.
  std::vector<std::vector<std::string>> cases;
  out << "\n; violated when any of these is true:\n";
  for (const Postcondition& post : property.postconditions) {
    const int off = net.head_offset(post.head);
    const std::string yi = "Y_" + std::to_string(off + post.action);
    std::vector<std::string> terms;
    if (post.kind == Postcondition::Kind::kGreater) {
      out << ";   not " << describe(post) << "\n";
      terms.push_back("(<= Y_" + std::to_string(off + post.greater) + " " + yi + ")");
    } else {
      out << ";   action " << post.action << " (head " << post.head << ") is the argmax\n";
      for (int j = 0; j < net.heads()[post.head]; ++j)
        if (j != post.action) terms.push_back("(>= " + yi + " Y_" + std::to_string(off + j) + ")");
      if (terms.empty()) terms.push_back("(>= " + yi + " " + yi + ")");  // a one-action head
    }
    cases.push_back(std::move(terms));
  }
  // (or (and ...) (and ...)) is the disjunctive form VNN-LIB tools read.
  auto conjunction = [](const std::vector<std::string>& terms, bool wrap) {
    if (terms.size() == 1 && !wrap) return terms[0];
    std::string text = "(and";
    for (const auto& t : terms) text += " " + t;
    return text + ")";
  };
  if (cases.size() == 1) {
    out << "(assert " << conjunction(cases[0], false) << ")\n";
  } else {
    out << "(assert (or";
    for (const auto& terms : cases) out << "\n  " << conjunction(terms, true);
    out << "))\n";
  }
  return out.str();
}

}  // namespace surgym::agents::verify
