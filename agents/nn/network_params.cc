#include "agents/nn/network_params.h"

#include <sstream>

namespace surgym::agents::nn {

const common::ConfigSchema<NetworkParams>& NetworkParams::schema() {
  using P = NetworkParams;
  static const auto schema =
      common::ConfigSchema<P>("train")
          .choice("encoder", &P::encoder, {"auto", "mlp", "cnn"},
                  "auto: cnn for image observations, mlp otherwise")
          .text("hidden", &P::hidden, "sizes separated by commas", "MLP hidden layers")
          .choice("activation", &P::activation, {"relu", "tanh"}, "MLP activation")
          .integer("cnn_dense", &P::cnn_dense, 1, 4096, "CNN: dense layer after the convolutions")
          .integer("lstm", &P::lstm, 0, 4096, "LSTM hidden size after the encoder (0 = none)")
          .boolean("normalize_obs", &P::normalize_obs,
                   "running mean/std normalisation of vector observations")
          .boolean("reward_critic_state", &P::reward_critic_state,
                   "the reward critic sees the env's critic-only state too (false: only the "
                   "policy's inputs; lppo's cost critic then gets its own body that sees it)");
  return schema;
}

std::vector<int> NetworkParams::hidden_sizes() const { return parse_layer_sizes(hidden, "hidden"); }

std::vector<int> parse_layer_sizes(const std::string& text, const std::string& key) {
  std::vector<int> sizes;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) {
    if (item.empty()) continue;
    std::size_t used = 0;
    int value = 0;
    try {
      value = std::stoi(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != item.size() || value < 1 || value > 4096)
      throw common::ConfigError("train: bad value '" + text + "' for '" + key +
                                "': expected layer sizes in [1, 4096] separated by "
                                "commas");
    sizes.push_back(value);
  }
  return sizes;
}

NetworkConfig NetworkParams::network() const {
  NetworkConfig config;
  config.encoder = encoder;
  config.hidden = hidden_sizes();
  config.activation = activation;
  config.cnn_dense = cnn_dense;
  config.lstm = lstm;
  config.normalize = normalize_obs;
  config.reward_critic_state = reward_critic_state;
  return config;
}

}  // namespace surgym::agents::nn
