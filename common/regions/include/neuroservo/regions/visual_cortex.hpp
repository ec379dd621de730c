#pragma once
/// @file visual_cortex.hpp
/// V1's teacher (SPEC §3 "Features"): both camera frames of a step → the state x_t (12-D), radii
/// and a validity flag per object and camera, with vision::FeatureExtractor doing the image work.
/// This class only assembles: it tracks each camera (the previous reliable result is the
/// extractor's hint), settles a/b identities across the views (vision::resolve_identities with
/// the calibration's principal-point rows). Where a view is unreliable (typically an end face
/// hidden behind the other silhouette while the objects pass each other in that view) it
/// reports valid = false and an estimate instead of a frozen value, which a controller would
/// chase forever: v from the other camera when that one sees the object (both cameras look
/// horizontally, so v measures height in both), u and α moved as Params::hidden_motion says
/// (NaN until a view was ever seen); where the body itself is still found and its angle agrees
/// with the track's, α is its measured one and (u, v) is put on its axis line (see
/// Params::min_line_sin and Params::line_alpha_gate_rad).
#include <Eigen/Core>
#include <array>
#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include <neuroservo/regions/calibration.hpp>
#include <neuroservo/regions/view_tracker.hpp>
#include <neuroservo/vision/features.hpp>
#include <opencv2/core.hpp>

#include <neuroservo/regions/interfaces.hpp>

namespace neuroservo::regions {

/// V1's `teacher` backend.
class VisualCortexTeacher final : public PrimaryVisualCortex {
 public:
  using PrimaryVisualCortex::step;
  struct Params {
    /// Extractor settings; expected_radius_px and max_length_px are filled per camera from the
    /// calibration (radius · px/µm, 1.05 · length · px/µm) unless use_known_geometry is false.
    vision::FeatureExtractor::Params extractor;
    bool use_known_geometry = true;
    /// Largest vertical mismatch of an identity assignment across views [µm], > 0.
    double identity_max_mismatch_um = 50.0;
    /// The tracking rule (regions/view_tracker.hpp): hidden_motion, max_extrapolation_steps,
    /// gate_px, gate_growth_px, declared there (the teacher's view agreement is its identity
    /// check, identity_max_mismatch_um, so view_agreement_px stays off).
    std::string hidden_motion = "other_view";
    int max_extrapolation_steps = 20;
    double gate_px = 15.0;
    double gate_growth_px = 3.0;
    ViewTracker::Params tracking() const;
    /// An unreliable view whose body was still found is estimated on the body's axis line; at
    /// the other view's height where |sin α| >= min_line_sin (the line is steep enough for the
    /// row to fix u), else at the foot of the extrapolated point. In [0, 1].
    double min_line_sin = 0.3;
    /// The body's axis line is used for an unreliable view only where its α agrees with the
    /// track's (the last measured α, held while hidden) within line_alpha_gate_rad; else the
    /// view keeps its moved estimate. Why: while the objects cross in a view the extractor often
    /// measures the merged band of both silhouettes, whose α is off by ~0.13 rad (measured on the
    /// vision loop's hidden views: p90 |α error| 0.131 rad with the line's α, 0.018 rad with the
    /// held one), and at the bodies' length that tilts the reconstructed axes by hundreds of µm,
    /// so VH's distance reads ~0 for objects 500 µm apart. In [0, π]; 0 = always use the line.
    double line_alpha_gate_rad = 0.02;
    /// An end face hidden in one view is placed from the same object's held end (far disc, seen
    /// beside the holder) minus its projected length L·J_c·d, with d from both views' α (eq. 10):
    /// the body is rigid, so that is a measurement, reported valid (the gate still applies).
    bool end_from_held_end = true;
    /// Where the end face is seen too, it must lie within max(held_agreement_px, 0.06 · radius)
    /// of the one placed from the held end (0 = not checked, else > 0); if not, the placed one
    /// is used (held_conflict_use_held) or the view is unreliable.
    double held_agreement_px = 1.5;
    bool held_conflict_use_held = false;
    /// Every range above declared once: set_params and v1's config file use it.
    static const io::Table<Params>& table();
  };

  /// Throws std::invalid_argument naming the bad parameter (also for a bad calibration).
  VisualCortexTeacher(const Calibration& calibration, const Params& params);
  void set_params(const Params& params);
  const Params& params() const { return params_; }
  /// Forget tracking and held features (a new episode).
  void reset() override;

  /// One step from camera 1 and camera 2 frames (CV_8UC1). Throws std::invalid_argument for a
  /// frame of the wrong type or size (see FeatureExtractor::extract).
  VisualState step(const cv::Mat& frame1, const cv::Mat& frame2);
  /// The features of the last step, per camera, as the extractor gave them after identities were
  /// settled (diagnostics).
  const std::array<std::optional<vision::Features>, 2>& last_features() const { return raw_; }

 protected:
  VisualState compute(const cv::Mat& frame1, const cv::Mat& frame2) override {
    return step(frame1, frame2);
  }

 private:
  void place_hidden_end_faces(std::array<vision::Features, 2>& f) const;

  Calibration cal_;
  Params params_;
  std::array<vision::FeatureExtractor, 2> extractors_;
  std::array<std::optional<vision::Features>, 2> last_;  // hints (last reliable result)
  std::array<std::optional<vision::Features>, 2> raw_;   // last step's results
  ViewTracker tracker_;
};

}  // namespace neuroservo::regions
