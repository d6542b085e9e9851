// Export of an MLP policy to the .nnet text format of Reluplex / Marabou-style verifiers: the
// normaliser as the format's input means and ranges (with the +-clip as input bounds), the
// actor's ReLU hidden layers, and linear outputs = the policy head (the logits of a discrete
// policy, whose argmax is the greedy action).
#pragma once

#include <filesystem>
#include <string>

#include "agents/nn/actor_critic.h"

namespace surgym::agents::nn {

// The .nnet text of the network's actor; throws std::invalid_argument naming what does not fit
// the format (a CNN, an LSTM, tanh hidden layers). `comment` goes into the header lines.
std::string to_nnet(const ActorCritic& net, const std::string& comment);
// Writes to_nnet atomically (temporary file, then rename).
void write_nnet(const ActorCritic& net, const std::filesystem::path& path,
                const std::string& comment);

}  // namespace surgym::agents::nn
