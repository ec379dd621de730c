#pragma once
/// @file spikes.hpp
/// What a region's spiking networks fired in its last step, for the paper's Fig. 13 (a spike
/// raster of each region over a run). Every `backend: snn` region is a SpikeSource; recording is
/// off by default and then costs a flag test per network run. What is kept is each network's output layer (the
/// population the region decodes), one entry per run of a network in the step: V1 runs its
/// foveal and axis stages once per view and pass, the planner its three subnetworks.
#include <string>
#include <string_view>
#include <vector>

#include <neuroservo/snn/network.hpp>

namespace neuroservo::regions {

/// The output layer's spikes of one network run.
struct NetworkSpikes {
  std::string network;  ///< e.g. "vh", "pfc_plan/attraction", "v1/fovea a1"
  std::string layer;    ///< the recorded layer's name
  long neurons = 0;     ///< its size
  int T = 0;            ///< steps of the window
  std::vector<snn::InferenceSession::Spike> spikes;
};

class SpikeSource {
 public:
  virtual ~SpikeSource() = default;
  /// From now on keep the output spikes of every network the region runs (off: none kept).
  void record_spikes(bool on) {
    recording_ = on;
    spikes_.clear();
  }
  bool recording_spikes() const { return recording_; }
  /// The networks the last step ran, in run order (empty unless recording).
  const std::vector<NetworkSpikes>& last_spikes() const { return spikes_; }

 protected:
  /// A new step: forget the last one's spikes.
  void begin_spikes() { spikes_.clear(); }
  /// After `session` ran network `network`: keep its output layer's spikes (when recording; a
  /// name built per call is built under recording_spikes()).
  void keep_spikes(std::string_view network, const snn::InferenceSession& session) {
    if (recording_) keep(network, session);
  }

 private:
  void keep(std::string_view network, const snn::InferenceSession& session);
  bool recording_ = false;
  std::vector<NetworkSpikes> spikes_;
};

}  // namespace neuroservo::regions
