#pragma once
/// @file visual_cortex_snn.hpp
/// V1's `snn` backend (SPEC §4): both camera frames, binarised and stitched, as spikes → a
/// spiking CNN → population-coded end-face centres (u, v) per object and camera, the four axis
/// angles α, the radii and a validity per view, imitating the rig's truth (not the teacher).
/// What is network and what is rule:
///  - network: every published value, validity included (trained against the truth's `valid`,
///    so pfc_plan's blind policy sees views flagged as the teacher flags them);
///  - rule: the image-to-spike conversion (V1Coding::binarise: binning, background flattening,
///    threshold; then snn::image_to_spikes' 2×4 window into 8 channels), angles unwrapped to the
///    branch their coded range is centred on, validity = its decoded value ≥ ½.
/// Two stages, both from that step's frames alone (no track of the last estimate), so a first
/// frame or a lost object needs no special case and a re-published step gets the same answer
/// from PrimaryVisualCortex::step's cache:
///  - global: the whole frame pair, binned, → every published value;
///  - foveal (optional, visual_cortex_fovea.hpp): each view's end face refined through crops
///    centred on the last estimate, coarse to fine: `fovea_wide_model` (a binned crop that
///    reaches far) once, then `fovea_model` (full resolution) `fovea_passes` times, each pass
///    recentred on the last answer; they replace (u, v) and, with `fovea_alpha`, α;
///  - axis (optional, V1AxisCoding): `axis_model` finds two points of each view's axis behind
///    the end face the foveal stages found, and α becomes the angle through them.
#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include <neuroservo/regions/spikes.hpp>
#include <neuroservo/regions/calibration.hpp>
#include <neuroservo/regions/view_tracker.hpp>
#include <neuroservo/io/param.hpp>
#include <neuroservo/regions/interfaces.hpp>
#include <neuroservo/snn/model_file.hpp>

namespace neuroservo::regions {

/// Values in, values out of V1's network; shared by `neuroservo train v1`, eval and the backend so
/// they cannot disagree.
struct V1Coding {
  /// Outputs, in any order (the preset orders them): the 12 values of x (SPEC §1 layout; α in
  /// rad), the radii R·k in px per view and a validity per view (1 = the truth's `valid`).
  static constexpr std::array<std::string_view, 20> kOutputs{
      "u_a1",      "v_a1",      "u_a2",      "v_a2",      "u_b1",      "v_b1",     "u_b2",
      "v_b2",      "alpha_a1",  "alpha_a2",  "alpha_b1",  "alpha_b2",  "radius_a1", "radius_a2",
      "radius_b1", "radius_b2", "valid_a1",  "valid_a2",  "valid_b1",  "valid_b2"};
  /// Binarisation: a binned pixel is 1 (object) where its mean is below kThreshold times the
  /// local background, the brightest binned pixel of its kBackgroundBlock² block and the 8
  /// blocks around it. The objects are dark silhouettes (≈ 20 of 255) on a bright, vignetted,
  /// defocus-blurred field (≈ 150–210); flattening by the local maximum keeps one threshold
  /// right from the centre to the corners. The 3 × 3 blocks (24 binned px = 96 px of the
  /// downscale-4 frame at bin 4) are wider than an object's diameter (2R ≈ 50 px there), so
  /// they always hold background unless both objects cover them.
  static constexpr double kThreshold = 0.5;
  static constexpr int kBackgroundBlock = 8;

  /// How frames of rows × cols px map onto the input shape {8, H_c, W_c}: each camera is binned
  /// by `bin` (the largest factor that fits) into a 2H_c × 2W_c image, the centred crop of the
  /// frame, so the stitched pair is 2H_c × 4W_c and the 2×4 window gives H_c × W_c per channel.
  struct Layout {
    int frame_rows = 0, frame_cols = 0;  ///< the camera frames
    int bin = 1;                          ///< px of the frame per binned px (each way)
    int rows = 0, cols = 0;               ///< binned image of one camera
    int row0 = 0, col0 = 0;               ///< first frame px used (centred crop)
  };
  /// Throws std::runtime_error (naming `where`) if the frames are smaller than the input needs.
  static Layout layout(const snn::NetworkDesc& d, int frame_rows, int frame_cols,
                       const std::string& where);
  /// One camera's frame (row-major uint8, frame_rows × frame_cols) → its binary image; `block`:
  /// the background block's side in binned px (the foveal stage, at bin 1, passes 32).
  static snn::BinaryImage binarise(const Layout& l, const std::uint8_t* frame,
                                   int block = kBackgroundBlock);
  /// Both frames → the input raster (one column: a pixel that is 1 fires at every step).
  static snn::Raster input(const Layout& l, const std::uint8_t* frame1, const std::uint8_t* frame2);

  /// Targets in `d`'s output order from the truth: x (12, px and rad), radius_px (4), valid (4).
  /// An angle is unwrapped to the 2π branch nearest its range's centre (a's axis points near
  /// ±π, where a range across the cut would otherwise split); a value that is not finite (a view
  /// without a feature) takes its range's centre, so it costs the loss nothing in particular.
  static std::vector<double> targets(const snn::NetworkDesc& d, const double* x,
                                     const double* radius_px, const double* valid);
  /// Decoded outputs → what V1 publishes (angles wrapped to (−π, π], valid = decoded ≥ ½).
  static VisualState decode(const snn::NetworkDesc& d, const std::vector<double>& outputs);
  /// Throws std::runtime_error (naming `where`) unless `d` is a v1 network with an image input
  /// [8, H, W] and exactly the outputs kOutputs (any order).
  static void check(const snn::NetworkDesc& d, const std::string& where);
};

class VisualCortexSnn final : public PrimaryVisualCortex, public SpikeSource {
 public:
  struct Params {
    int fovea_passes = 2;     ///< foveal passes per view, each recentred on the last answer
    bool fovea_alpha = true;  ///< α from the foveal stage (false: the global stage's)
    /// The axis stage's two points, at these distances from the end face along the foveal α,
    /// in the view's radius (the global stage's, px): so they scale with zoom and downscale. A
    /// point whose crop would leave the frame is not used (one point: α through it and the
    /// end face; none: the foveal α). The compact model was trained on points 1.6–8 radii
    /// behind the end face (bodies ≈ 12 radii long).
    double axis_near_radii = 2.25;
    double axis_far_radii = 6.4;
    /// The axis stage's α replaces the foveal one only within this of it (rad): a larger
    /// disagreement is another object's body across a crop, not a better angle.
    double axis_gate_rad = 0.3;
    /// Runs of the axis stage per point, each recentred on the last answer.
    int axis_passes = 1;
    /// The axis stage as a check of the foveal answer: a view is published invalid when the
    /// body seen along the foveal α from the end face (V1AxisCoding::body_length) is shorter
    /// than axis_min_body_radii, or a point the stage found is not on a body
    /// (V1AxisCoding::on_body). A far-off α leaves the body within a few radii, as for poses
    /// beyond the training sets' (|α| beyond 0.5 rad of horizontal), where the networks answer
    /// within their ranges and the planner, trusting them, turns the object further away;
    /// pfc_plan's blind policy then stops turning it.
    bool axis_check = true;
    /// The shortest body the check accepts, in radii: the training poses' bodies are at least
    /// ≈ 5.6 radii long in either view (12 radii, foreshortened by at most cos 62°).
    double axis_min_body_radii = 3.0;
    /// The tracking rule after the networks (regions/view_tracker.hpp; false: each frame pair's
    /// answer is published as it is). The networks answer each frame pair on its own, so a view
    /// misread in one frame (an end face taken on the other body where the silhouettes meet)
    /// would reach VH as it is: with the rule, a view whose height disagrees with its other view
    /// by more than tracking.view_agreement_px, or which jumps from its track, is published
    /// invalid and at its track's estimate. A view never accepted is unknown (NaN), as the
    /// teacher publishes it: a flagged first answer is no estimate.
    bool track = true;
    /// hidden_motion, gate_px, gate_growth_px and max_extrapolation_steps are the v1 file's
    /// shared keys (VisualCortexTeacher::Params, for both backends); view_agreement_px is this
    /// backend's (the teacher's identity check does its work there).
    ViewTracker::Params tracking = [] {
      ViewTracker::Params t;
      t.view_agreement_px = 4.0;
      return t;
    }();
    /// fovea_passes, fovea_alpha, axis_*, track, view_agreement_px declared once: the check and
    /// v1's config file use them.
    static const io::Table<Params>& table();
    /// The one rule between keys (the constructor and v1's config file check it): the far point
    /// at least a radius beyond the near one.
    bool axis_points_apart() const { return axis_far_radii >= axis_near_radii + 1.0; }
  };
  /// The optional stages after the global one: foveal (coarse to fine; empty: none) and axis
  /// (empty: none; it needs a foveal stage).
  struct Stages {
    std::vector<std::string> fovea;
    std::string axis;
  };
  /// `model_path` is read with snn::load_model (module "v1") and checked: its coding, and that it
  /// was trained on frames of the calibration's scale (the model records px per µm of the
  /// training data's cameras, i.e. their downscale). `fovea_paths` (coarse to fine, may be
  /// empty) are the foveal stages' models (module "v1_fovea", each with the crop binning it was
  /// trained with), checked the same way and against the global model's frame size; the last
  /// runs `fovea_passes` times, the others once; `stages.axis` the axis stage's (module
  /// "v1_axis"), checked the same way. Throws std::runtime_error naming the file,
  /// std::invalid_argument for bad params or an axis stage without a foveal one.
  VisualCortexSnn(const std::string& model_path, const Calibration& calibration,
                  const Stages& stages, const Params& params);
  /// The global stage alone.
  VisualCortexSnn(const std::string& model_path, const Calibration& calibration)
      : VisualCortexSnn(model_path, calibration, {}, Params()) {}
  ~VisualCortexSnn() override;
  /// Forgets the tracks (a new episode).
  void reset() override { tracker_.reset(); }

  const snn::Provenance& provenance() const { return provenance_; }
  const snn::Network& network() const { return *net_; }
  /// Frame size the model was trained on (rows, cols).
  std::array<int, 2> frame_size() const { return {layout_.frame_rows, layout_.frame_cols}; }
  /// Per-layer spikes, rates and synaptic operations of the last step's window: the global
  /// stage's layers, then each foveal stage's ("fovea<i>/<layer>", i = 0 the coarsest, summed
  /// over its runs of the step; rates are means per run).
  const std::vector<snn::LayerStats>& last_stats() const { return stats_; }
  bool has_fovea() const { return !fovea_.empty(); }
  bool has_axis() const { return axis_.net != nullptr; }
  /// Views since construction that took the axis stage's α (through two points, or one point
  /// and the end face), that kept the foveal one (the gate, or no point in the frame), and that
  /// axis_check published invalid.
  struct AxisCounts {
    long two_points = 0, one_point = 0, gated = 0, no_point = 0;
    long off_body = 0;  ///< views published invalid by axis_check (also counted above)
  };
  const AxisCounts& axis_counts() const { return axis_counts_; }
  int fovea_stages() const { return int(fovea_.size()); }
  const Params& params() const { return params_; }

 protected:
  /// Throws std::invalid_argument for a frame that is not CV_8UC1 of the model's frame size.
  VisualState compute(const cv::Mat& frame1, const cv::Mat& frame2) override;

 private:
  std::string path_;
  std::unique_ptr<snn::Network> net_;  // stable address: the session keeps a reference
  std::unique_ptr<snn::InferenceSession> session_;
  snn::Provenance provenance_;
  V1Coding::Layout layout_;
  Params params_;
  struct FoveaStage {
    std::unique_ptr<snn::Network> net;  // stable address: the session keeps a reference
    std::unique_ptr<snn::InferenceSession> session;
    int bin = 1;
  };
  std::vector<FoveaStage> fovea_;  // coarse to fine
  FoveaStage axis_;                // net null: none
  AxisCounts axis_counts_;
  /// The axis stage on view `view` of state s (its end face and α already the foveal stages'),
  /// its layer statistics added to stats_[stats_first..]; returns its network runs.
  int refine_axis(const snn::BinaryImage& binary, int view, VisualState& s, size_t stats_first);
  /// The tracking rule on the networks' answer (params_.track).
  VisualState tracked(VisualState s);
  std::vector<snn::LayerStats> stats_;
  ViewTracker tracker_;
};

}  // namespace neuroservo::regions
