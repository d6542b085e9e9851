// Safety properties of a policy network: a box of raw inputs (the precondition) and conditions on
// the logits that must hold for every input in it (the postconditions).
//
// File format "surgym-properties-v1" (JSON; models/colon/properties/colon_nav_safe.json):
//   {
//     "format": "surgym-properties-v1",
//     "properties": [
//       {
//         "name": "theta_up",                      // required, unique, used for file names
//         "description": "...",                    // optional
//         "input_bounds": [[low, high], ...],      // one finite [low, high] per network input,
//                                                  // low <= high (low == high fixes the input)
//         "forbidden_action": 1,                   // optional: {"not_argmax": 1, "head": 0}
//         "postconditions": [                      // optional; all of them must hold
//           {"not_argmax": i, "head": h},          // action i of head h is not the argmax
//           {"greater": [j, i], "head": h}         // logit j of head h > logit i of head h
//         ]
//       }, ...
//     ]
//   }
// Other keys ("env", "actions", "semantics", "bright_cells", ...) are documentation and ignored.
// "head" defaults to 0; action indices count within their head. A property needs at least one
// postcondition (forbidden_action or postconditions). "i is not the argmax" is violated at x when
// y_i >= y_j for every other j of the head (ties count as violations).
#pragma once

#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include "agents/verify/relu_network.h"

namespace surgym::agents::verify {

struct Postcondition {
  enum class Kind { kNotArgmax, kGreater };
  Kind kind = Kind::kNotArgmax;
  int head = 0;
  int action = 0;      // not_argmax: the action; greater: i, the smaller logit
  int greater = 0;     // greater: j, the larger logit (y_j > y_i); unused for not_argmax
  std::string origin;  // where the file gives it ("forbidden_action", "postconditions[1]")
};

struct Property {
  std::string name, description;
  std::vector<double> low, high;  // the precondition, per raw input
  std::vector<Postcondition> postconditions;
};

// Parses a property file (the format above); `source` names it in errors. Throws
// std::invalid_argument "SOURCE: property 'NAME': what is wrong" on a malformed file.
std::vector<Property> parse_properties(const std::string& text, const std::string& source);
// Reads and parses a file; throws std::runtime_error when it cannot be read.
std::vector<Property> read_properties(const std::filesystem::path& path);
// Checks that the properties fit the network (input count, finite non-empty intervals, head
// and action indices); throws std::invalid_argument "SOURCE: property 'NAME': ..." otherwise.
void check_properties(const std::vector<Property>& properties, const ReluNetwork& net,
                      const std::string& source);
// read_properties + check_properties.
std::vector<Property> load_properties(const std::filesystem::path& path, const ReluNetwork& net);

// True when output vector y (the logits) violates the postcondition / any of the property's.
bool violates(const Postcondition& post, const ReluNetwork& net, std::span<const double> y);
bool violates(const Property& property, const ReluNetwork& net, std::span<const double> y);
// "action 1 (head 0) is not the argmax", "y_3 > y_1 (head 0)".
std::string describe(const Postcondition& post);

// The property as a VNN-LIB query on the network's .nnet export (agents/nn/nnet_export.h): the
// input bounds on the raw inputs X_i (the .nnet carries the normaliser), and the UNSAFE region
// on the logits Y_j (global output indices): "sat" means the property is violated.
std::string to_vnnlib(const Property& property, const ReluNetwork& net);

}  // namespace surgym::agents::verify
