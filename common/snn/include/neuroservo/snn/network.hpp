#pragma once
// A spiking network built from a NetworkDesc: the batched STBP path (forward + BPTT with
// surrogate gradients) and the sparse batch-1 inference path for the control loop.
#include "neuroservo/snn/description.hpp"

#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace neuroservo::snn {

/// Per-layer statistics of one inference window.
struct LayerStats {
  std::string name, type;
  long neurons = 0;
  long spikes = 0;        ///< spikes emitted in the window (pooling: nonzero outputs)
  double firing_rate = 0; ///< spikes / (neurons * T)
  long synops = 0;        ///< synaptic operations actually done (active inputs x fan-out)
  double cost_model = 0;  ///< dense cost of eqs. 5-6 for the same window
};

class Network {
 public:
  /// Builds the layers and initialises weights: trainable ones from desc.seed, the LSM reservoirs
  /// from their own seeds (so ensemble members differ only by seed).
  explicit Network(NetworkDesc desc);
  ~Network();
  Network(const Network&);
  Network& operator=(const Network&);

  const NetworkDesc& description() const { return desc_; }
  int steps() const { return desc_.steps; }
  long input_size() const;
  long output_size() const;

  /// All trainable weights and biases, flat (layout fixed by the description).
  const Vector& parameters() const { return params_; }
  void set_parameters(const Vector& p);
  /// Non-trainable weights (LSM reservoirs, fixed connections), saved in model files too.
  const Vector& fixed_weights() const { return fixed_; }
  void set_fixed_weights(const Vector& f);

  /// Population-encodes input values (needs input coding in the description).
  Raster encode_input(const std::vector<double>& values) const;
  /// Decodes output spike counts (one per output neuron, summed over the window).
  std::vector<double> decode_output(const Vector& counts) const;

  /// Verification mode for gradient checks: spikes become sigmoid(slope (U - V_th)), so the loss
  /// is smooth and BPTT with the sigmoid surrogate is its exact gradient. Never for real use.
  void set_smooth_forward(bool on) { smooth_ = on; }
  bool smooth_forward() const { return smooth_; }

  /// Scratch memory of the batched path (one per thread; reused across calls).
  struct Workspace;
  struct WorkspaceDeleter {
    void operator()(Workspace* w) const;
  };
  using WorkspacePtr = std::unique_ptr<Workspace, WorkspaceDeleter>;
  WorkspacePtr make_workspace() const;

  /// Batched forward + BPTT over samples [begin, end): returns the summed loss
  /// sum_b mean_j ((v^_j - v_j) / (hi_j - lo_j))^2 and adds scale * d(loss)/d(params) to *grad
  /// (grad may be null: forward only). Thread-safe for distinct workspaces.
  double loss_and_gradient(const std::vector<Raster>& inputs, const std::vector<Vector>& targets,
                           size_t begin, size_t end, double scale, Vector* grad,
                           Workspace& ws) const;
  /// A loss on the decoded outputs, for objectives other than loss_and_gradient's squared
  /// error (PPO's policy loss on a Gaussian around decoded values): called with the decoded
  /// values (one row per output coding, one column per sample of the range), it returns the
  /// loss and writes d loss / d decoded into `d_decoded` (same shape, zero on entry).
  using DecodedLoss =
      std::function<double(const Eigen::MatrixXd& decoded, Eigen::MatrixXd& d_decoded)>;
  /// Batched forward over samples [begin, end), `loss` on the decoded outputs, and, when grad
  /// is not null, BPTT of its gradient: through the rate decoding (d v^_j / d S_i[t] = Δ_j for
  /// each neuron i of output j, at every step) and the surrogate spikes into the parameters;
  /// adds scale * d(loss)/d(params) to *grad. Returns loss's value. The same forward and
  /// backward as loss_and_gradient (tested against finite differences in the smooth mode).
  double decoded_loss_and_gradient(const std::vector<Raster>& inputs, size_t begin, size_t end,
                                   const DecodedLoss& loss, double scale, Vector* grad,
                                   Workspace& ws) const;
  /// Output spike counts of the batched path (n_out x batch), for evaluation.
  Matrix forward_counts(const std::vector<Raster>& inputs, size_t begin, size_t end,
                        Workspace& ws) const;

  // Internals shared with InferenceSession.
  struct Conn {
    int src = 0, begin = 0, end = 0;
    Sign sign = Sign::free;
    bool trainable = true;
    long offset = 0;  ///< into params_ (trainable) or fixed_
    int rows = 0, cols = 0;
  };
  struct Node {
    LayerType type = LayerType::dense;
    long n = 0;
    LifParams lif;
    long bias_offset = -1;  ///< into params_, -1 = no bias
    std::vector<Conn> conns;
    long rec_offset = -1;   ///< LSM recurrent matrix n x n in fixed_
    std::vector<std::pair<int, Scalar>> gated_by;  ///< (gate node, strength)
    // spatial geometry (conv / pool): input C,H,W and output C,H,W
    int ci = 0, hi = 0, wi = 0, co = 0, ho = 0, wo = 0, k = 1, stride = 1, pad = 0;
  };
  const std::vector<Node>& nodes() const { return nodes_; }
  /// Effective weight matrix of connection c of node k (sign constraint applied).
  const Matrix& weight(int k, int c) const { return weff_[k][c]; }
  const Matrix& recurrent(int k) const { return wrec_[k]; }
  Scalar bias(int k, long i) const { return params_[nodes_[k].bias_offset + i]; }

 private:
  void sync_weights();
  /// The forward pass of the batched path over samples [begin, end) into ws.
  void forward_window(const std::vector<Raster>& inputs, size_t begin, size_t end,
                      Workspace& ws) const;
  /// Output spike counts of the last forward_window (n_out x B).
  Matrix window_counts(const Workspace& ws) const;
  /// BPTT of G = d loss / d S_out (n_out x B, the same at every step) after forward_window;
  /// adds the parameter gradient to *grad.
  void backward_window(const Matrix& G, Vector* grad, Workspace& ws) const;
  NetworkDesc desc_;
  std::vector<Node> nodes_;
  Vector params_, fixed_;
  std::vector<std::vector<Matrix>> weff_;
  std::vector<Matrix> wrec_;
  bool smooth_ = false;
};

/// The batch-1 inference path for the control loop: event-driven, only spiking inputs touch their
/// weight columns. Layers are feed-forward within a step, so it runs layer by layer over the whole
/// window: each source neuron's weight column is loaded once and added to the currents of every
/// step it spiked in (the paper-size weights do not fit in cache; this is what makes it fast);
/// only the LIF (and LSM) recurrence runs step by step. Holds its buffers; one session per
/// thread. Keeps a reference to the network.
class InferenceSession {
 public:
  explicit InferenceSession(const Network& net);
  /// Runs one window of T steps from rest; returns spike counts per output neuron.
  const Vector& run(const Raster& input);
  std::vector<double> decoded() const { return net_.decode_output(counts_); }
  /// Statistics of the last run, one entry per layer (input included).
  const std::vector<LayerStats>& stats() const { return stats_; }
  /// One event of the last run: its step within the window and the neuron's index in its layer.
  struct Spike {
    int t = 0;
    int neuron = 0;
  };
  /// Layer `layer`'s events of the last run (numbered as stats(); 0 is the input), in step
  /// order: the spikes of a spiking layer, the nonzero entries of the input and of a pooling
  /// layer. Throws std::out_of_range for a layer the network does not have.
  std::vector<Spike> spikes(std::size_t layer) const;
  /// The output layer's number in stats() and spikes().
  std::size_t output_layer() const;
  /// T, the steps of a window.
  int steps() const { return net_.steps(); }

 private:
  /// Events of one layer over the window (spikes; graded values for the input and pooling),
  /// ordered by step and, after by_neuron(), also by neuron (CSR).
  struct Events {
    std::vector<int> step_off, idx;
    std::vector<Scalar> val;
    std::vector<int> nrn_off, nrn_t;
    std::vector<Scalar> nrn_v;
    void clear() {
      step_off.assign(1, 0);
      idx.clear();
      val.clear();
    }
    void by_neuron(long n);
  };
  const Network& net_;
  std::vector<Events> ev_;
  Matrix cur_;
  Vector u_, tmp_;
  std::vector<int> prev_;
  Vector counts_;
  std::vector<LayerStats> stats_;
};

}  // namespace neuroservo::snn
