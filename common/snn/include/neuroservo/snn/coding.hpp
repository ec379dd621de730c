#pragma once
// Neuron model and spike coding of SPEC §2: the iterative LIF (eqs. 2-4), its surrogate
// derivatives for STBP, population uniform encoding / rate decoding, and image-to-spike.
#include <Eigen/Core>

#include <cstdint>
#include <string>
#include <vector>

#include <neuroservo/io/param.hpp>

namespace neuroservo::snn {

using Scalar = float;  // float32 throughout: what the peers (PyTorch) use, half the bandwidth.
using Matrix = Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>;
using Vector = Eigen::Matrix<Scalar, Eigen::Dynamic, 1>;
/// A spike raster: neurons x time steps (column t = step t). A raster with one column stands for
/// an input that is the same at every step (images: a pixel that is 1 fires at every step).
using Raster = Matrix;

enum class SurrogateKind { rectangular, sigmoid };

/// Surrogate for H'(U - V_th) in STBP: rectangular 1/a * 1[|x| < a/2] (default, as in STBP),
/// or the derivative of sigmoid(slope * x).
struct Surrogate {
  SurrogateKind kind = SurrogateKind::rectangular;
  Scalar width = 1.0f;  ///< a of the rectangular window, > 0
  Scalar slope = 4.0f;  ///< slope of the sigmoid, > 0
  Scalar derivative(Scalar x) const;
  static SurrogateKind parse_kind(const std::string& name);  ///< "rectangular" | "sigmoid"
};

/// Iterative LIF of eqs. 2-4: U[t+1] = k_r U[t] (1 - S[t]) + I[t+1]; S = H(U - V_th).
struct LifParams {
  Scalar k_r = 0.2f;   ///< leak factor in [0, 1)
  Scalar v_th = 0.5f;  ///< threshold, > 0
  Surrogate surrogate;
  /// Throws std::invalid_argument "<where>: <field> must be ..., got ..." (against table()).
  void validate(const std::string& where) const;
  /// k_r, v_th, surrogate, surrogate_width, surrogate_slope declared once: validate and the
  /// network description's reader (defaults and every layer) use them.
  static const io::Table<LifParams>& table();
};

/// Population uniform coder of one value v in [lo, hi] with N neurons over T steps:
/// resolution D = (hi - lo) / (N T), K = round((v - lo) / D) spikes spread as evenly as possible
/// over the neurons and, per neuron, evenly over the steps; v^ = lo + D * (spike count).
class PopulationCoder {
 public:
  PopulationCoder(double lo, double hi, int neurons, int steps);
  /// The resolution rule: the fewest neurons that reach resolution `delta` with `steps` steps.
  static int neurons_for_resolution(double lo, double hi, double delta, int steps);

  double lo() const { return lo_; }
  double hi() const { return hi_; }
  int neurons() const { return n_; }
  int steps() const { return t_; }
  double resolution() const { return (hi_ - lo_) / (double(n_) * t_); }

  /// Number of spikes for v (v outside [lo, hi] is clamped).
  long spike_count(double v) const;
  /// Writes the N x T raster of v into rows [row0, row0 + N) of `raster` (which has T columns).
  void encode_into(double v, Raster& raster, int row0) const;
  Raster encode(double v) const;
  double decode_count(double count) const { return lo_ + resolution() * count; }
  /// Decodes rows [row0, row0 + N) of a raster with T columns.
  double decode(const Raster& raster, int row0 = 0) const;

 private:
  double lo_, hi_;
  int n_, t_;
};

/// Image to spikes (SPEC §2): the two binarised frames (same size, H x W, nonzero = 1) are stitched
/// side by side (H x 2W) and cut by a non-overlapping 2x4 window into 8 channels of
/// (H/2) x (2W/4) pixels; channel index = 4 * (row in window) + (column in window). Returns a
/// one-column raster in C,H,W order (constant over the window: a 1 pixel fires at every step).
/// H must be even and 2W a multiple of 4.
using BinaryImage = Eigen::Matrix<std::uint8_t, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
Raster image_to_spikes(const BinaryImage& frame1, const BinaryImage& frame2);
/// Shape {C, H, W} that image_to_spikes produces for two frames of rows x cols.
std::vector<int> image_spike_shape(int rows, int cols);

}  // namespace neuroservo::snn
