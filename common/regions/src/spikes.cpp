#include "neuroservo/regions/spikes.hpp"

namespace neuroservo::regions {

void SpikeSource::keep(std::string_view network, const snn::InferenceSession& session) {
  const std::size_t out = session.output_layer();
  NetworkSpikes n;
  n.network = std::string(network);
  n.layer = session.stats().at(out).name;
  n.neurons = session.stats().at(out).neurons;
  n.T = session.steps();
  n.spikes = session.spikes(out);
  spikes_.push_back(std::move(n));
}

}  // namespace neuroservo::regions
