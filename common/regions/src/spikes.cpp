#include "neuroservo/regions/spikes.hpp"

namespace neuroservo::regions {

void SpikeSource::keep_spikes(const std::string& network, const snn::InferenceSession& session) {
  if (!recording_) return;
  const std::size_t out = session.output_layer();
  NetworkSpikes n;
  n.network = network;
  n.layer = session.stats().at(out).name;
  n.neurons = session.stats().at(out).neurons;
  n.T = session.steps();
  n.spikes = session.spikes(out);
  spikes_.push_back(std::move(n));
}

}  // namespace neuroservo::regions
