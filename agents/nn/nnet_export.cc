#include "agents/nn/nnet_export.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "common/files.h"
#include "common/format.h"

namespace surgym::agents::nn {
namespace {

void row(std::ostringstream& out, const std::vector<double>& values) {
  for (double v : values) out << common::format_number(v) << ",";
  out << "\n";
}

}  // namespace

std::string to_nnet(const ActorCritic& net, const std::string& comment) {
  if (net.image_input() || net.recurrent())
    throw std::invalid_argument(".nnet export needs an MLP policy; this one is " +
                                net.architecture());
  std::vector<const Linear*> linears;
  for (const Layer* layer : net.actor_layers()) {
    if (const auto* linear = dynamic_cast<const Linear*>(layer))
      linears.push_back(linear);
    else if (!dynamic_cast<const Relu*>(layer))
      throw std::invalid_argument(".nnet export needs ReLU hidden layers, not " +
                                  layer->describe() + " (train with --activation relu)");
  }
  const int inputs = net.actor_input_size();
  std::vector<int> sizes = {inputs};
  for (const Linear* l : linears) sizes.push_back(l->output_size());

  std::ostringstream out;
  out << "// " << comment << "\n// surgym .nnet export: " << net.architecture() << "\n";
  out << linears.size() << "," << inputs << "," << sizes.back() << ","
      << *std::max_element(sizes.begin(), sizes.end()) << ",\n";
  for (int s : sizes) out << s << ",";
  out << "\n0,\n";
  // Normalisation: x' = (x - mean) / range after clipping x to [min, max]; ours clips the
  // normalised value to +-clip, i.e. x to mean +- clip * range.
  std::vector<double> mean(inputs, 0.0), range(inputs, 1.0), low(inputs), high(inputs);
  double clip = 1e9;
  if (const RunningNormalizer* norm = net.normalizer()) {
    const auto offset = norm->offset(), scale = norm->scale();
    clip = norm->clip();
    for (int i = 0; i < inputs; ++i) {
      mean[i] = offset[i];
      range[i] = 1.0 / scale[i];
    }
  }
  for (int i = 0; i < inputs; ++i) {
    low[i] = mean[i] - clip * range[i];
    high[i] = mean[i] + clip * range[i];
  }
  row(out, low);
  row(out, high);
  mean.push_back(0.0);  // outputs are not de-normalised
  range.push_back(1.0);
  row(out, mean);
  row(out, range);
  for (const Linear* l : linears) {
    const auto w = l->weight();
    for (Eigen::Index r = 0; r < w.rows(); ++r) {
      for (Eigen::Index c = 0; c < w.cols(); ++c) out << common::format_number(w(r, c)) << ",";
      out << "\n";
    }
    for (Eigen::Index r = 0; r < w.rows(); ++r) out << common::format_number(l->bias()[r]) << ",\n";
  }
  return out.str();
}

void write_nnet(const ActorCritic& net, const std::filesystem::path& path,
                const std::string& comment) {
  common::write_file_atomically(path, to_nnet(net, comment));
}

}  // namespace surgym::agents::nn
