#pragma once
/// @file features.hpp
/// Classical image features of the two cylinders in one camera frame (SPEC §3 "Features"): the
/// teacher of V1 and the fallback when no network is trained.
///
/// Input: one grey CV_8UC1 frame of a back-lit microscope (dark silhouettes on a bright, unevenly
/// lit background, defocus blur, sensor noise). Nothing here knows about the simulator: the same
/// code runs on a real camera.
///
/// Pipeline (each step is chosen so that defocus and uneven light do not bias the result):
///  1. Background flattening: a smooth polynomial (default cubic in u, v) is fitted robustly to the
///     bright pixels of a reduced copy (vignetting × gradient is a low-order surface); the frame is
///     divided by it, so the background reads 1 everywhere.
///  2. Threshold: the body level is the median of the clearly dark pixels; the silhouette edge is the
///     iso-contour at the 50 % level between background and body (threshold_level), which is where a
///     Gaussian-blurred straight edge lies whatever its defocus.
///  3. Sub-pixel edge points: every crossing of that level between neighbouring pixels (rows and
///     columns), linearly interpolated, with the local gradient direction (dark → bright).
///  4. Lines: sequential RANSAC over the edge points (a line hypothesis needs point and gradient
///     agreement, so edges of opposite polarity never merge), refined by least squares. Works when
///     the silhouettes overlap: the visible pieces of each long edge are still collinear. A line's
///     inliers are cut where they leave a gap or fit two lines much better than one (two nearly
///     collinear edges, e.g. of bodies on one line, tips touching), each piece is refitted, and
///     pieces are joined again only where parallel and on one line.
///  5. Objects: pairs of parallel lines of opposite polarity facing each other with the body (dark)
///     between them, cut where the mid-line turns bright (two bodies on one line, tips facing);
///     both edges are refitted jointly with one common direction (orthographic: they are exactly
///     parallel). Radius = half the distance between them.
///  6. End face: the silhouette boundary beyond the body's free end is the half-ellipse of the
///     projected end disc, t = t0 − b·sqrt(1 − (n/r)²) in axis coordinates (t along d, n across);
///     a linear least-squares fit gives t0, whose point on the axis is the end-face centre (u, v),
///     for any tilt of the face (b = 0 for a face seen edge-on). A visible face with its own grey
///     is re-traced at the 50 % level between background and face.
///  7. Identity and direction: with holders in view (Params::holders_visible), a band whose end is
///     followed by background along its axis has its free end there, so d is known, and d's side
///     (Params::prior_alpha_rad) says whether it is a or b; that decides whenever one band's free
///     end is seen. Otherwise: with a previous result (hint), each object is matched to the nearest
///     previous one and d keeps the previous direction; otherwise d points the way of
///     Params::prior_alpha_rad (holders on opposite sides) and the free ends are taken to face
///     each other. A silhouette looks the same from both ends, so when the free ends have passed
///     each other in this view both assignments fit: both objects are flagged ambiguous.
///  Every object comes with `reliable` and, when false, a reason (no pair of edges found, end face
///  out of view or hidden by the other silhouette, fit residuals too large, radius off).
///
/// Written here: the level crossings, RANSAC, the joint two-line fit and the half-ellipse fit
/// (OpenCV has no constrained two-line or half-ellipse fit, cv::fitLine fits one line, and Canny's
/// edges sit at the gradient maximum, not at the 50 % level that stays put under defocus); the
/// background fit is an Eigen QR least-squares; OpenCV does the resizing, blurring and division.
/// Overlap: when the silhouettes merge so that one band could be one longer or wider object, only
/// known geometry (expected_radius_px, max_length_px) can tell; set them where the rig knows it.
/// Each step is a function of its own, for tests: detail/feature_stages.hpp.
#include <Eigen/Core>
#include <opencv2/core.hpp>

#include <array>
#include <cstdint>
#include <numbers>
#include <optional>
#include <string>
#include <vector>

namespace neuroservo::vision {

/// Features of one object in one camera. Pixels are those of the frame given (OpenCV convention:
/// pixel (i, j) is centred at u = i, v = j; v runs down).
struct ObjectFeatures {
  Eigen::Vector2d uv = Eigen::Vector2d::Zero();  ///< end-face centre (u, v) [px]
  /// Image angle of the axis direction d (from the end face into the body): atan2(dv, du) in
  /// (−π, π], from +u towards +v.
  double alpha_rad = 0.0;
  double radius_px = 0.0;  ///< half the distance between the two long edges [px]
  bool reliable = false;
  std::string reason;  ///< why not reliable (empty when reliable)
  // Diagnostics (filled when the object was found at all).
  double edge_rms_px = 0.0;  ///< RMS distance of the edge points to the two fitted edges
  double cap_rms_px = 0.0;   ///< RMS residual of the end-face (half-ellipse) fit
  int edge_points = 0;       ///< edge points on the two long edges
  /// Held end (holders in view, Params::holders_visible): centre of the far end disc [px], from
  /// its outline beside the holder, when found with both long edges reaching it. Valid also when
  /// the end face is hidden: the body is rigid, so with d and L it places the end face.
  bool held_found = false;
  Eigen::Vector2d held_uv = Eigen::Vector2d::Zero();
  /// The same fit with the outline's depth b known (b = radius_px · |d·w|, from both views): the
  /// centre is held_mean_uv − b · held_mean_g · (cos α, sin α). Only part of the outline is
  /// visible beside the holder, so b and the centre are poorly separated by one view alone.
  Eigen::Vector2d held_mean_uv = Eigen::Vector2d::Zero();
  double held_mean_g = 0.0;
};

/// A straight silhouette edge found in the frame (diagnostics, e.g. for overlays).
struct EdgeLine {
  Eigen::Vector2d point = Eigen::Vector2d::Zero();      ///< mean of its edge points [px]
  Eigen::Vector2d direction = Eigen::Vector2d::UnitX();  ///< unit direction
  Eigen::Vector2d normal = Eigen::Vector2d::UnitY();     ///< unit normal, towards the bright side
  int points = 0;                                        ///< edge points on it
  double length_px = 0.0;                                ///< extent of its points along it
};

/// Both objects of one frame; object[0] = a, object[1] = b.
struct Features {
  std::array<ObjectFeatures, 2> object;
  double body_level = 0.0;  ///< body grey relative to the flattened background (1 = background)
  std::vector<EdgeLine> lines;  ///< straight edges found before pairing
  /// Without a hint, a and b could not be told apart in this view (see FeatureExtractor, step 7):
  /// `object` holds the more likely assignment, `swapped` the other, and objects that passed
  /// their own checks say so in their reason. resolve_identities() settles it with the other view.
  bool identity_ambiguous = false;
  std::array<ObjectFeatures, 2> swapped;
};

class FeatureExtractor {
 public:
  /// All lengths are in pixels of the frames given (so a downscaled camera needs no change to the
  /// defaults, which are set for the default rig at downscale 1 to 8).
  struct Params {
    double smooth_sigma_px = 1.0;  ///< Gaussian pre-smoothing σ against noise, in [0, 10]
    /// Edge level between background (0) and body (1): 0.5 = the 50 % level, in [0.2, 0.8].
    double threshold_level = 0.5;
    /// Smallest background − body contrast (relative to the background) that counts as an
    /// object, in [0.05, 0.95]; below it the frame is taken as empty.
    double min_contrast = 0.3;
    int background_degree = 3;   ///< degree of the background polynomial in (u, v), in [0, 4]
    int background_cells = 96;   ///< width of the reduced copy the background is fitted on, [16, 1024]
    double line_inlier_px = 1.5;  ///< RANSAC inlier distance, in (0, 20]
    /// Largest angle between an edge point's gradient and a line's normal, in [0.05, 1.2] rad.
    double normal_tolerance_rad = 0.35;
    int ransac_iterations = 400;  ///< hypotheses per line, in [10, 100000]
    int max_lines = 14;           ///< lines extracted at most (4 bodies' + 4 holders' edges, pieces), in [2, 64]
    double min_edge_length_px = 30.0;  ///< shortest edge (extent of its points) kept, in (0, 1e5]
    double min_radius_px = 4.0;     ///< radius range of an object, 0 < min < max <= 1e5
    double max_radius_px = 1000.0;
    /// Largest angle between the two long edges of one object, in (0, 0.5] rad.
    double parallel_tolerance_rad = 0.03;
    /// Largest RMS of edge points about the two edges for a reliable object, in (0, 20] px.
    double max_edge_rms_px = 0.8;
    /// Largest RMS of the end-face fit for a reliable object: max(abs, rel · radius) px;
    /// abs in (0, 20], rel in [0, 1].
    double max_cap_rms_px = 1.0;
    double max_cap_rms_rel = 0.02;
    /// Both long edges must reach the end face: their first point may lie at most
    /// abs + rel · radius beyond the fitted end-face centre (otherwise the end is hidden);
    /// abs in [0, 1e4] px, rel in [0, 2].
    double edge_start_tolerance_px = 3.0;
    double edge_start_tolerance_rel = 0.35;
    /// Known geometry of a and b (from the objects' size and the zoom), to catch silhouettes that
    /// merged into one band. Expected radius [px]: 0 = not checked, else in [min_radius_px,
    /// max_radius_px]; a radius off by more than radius_tolerance (relative, in (0, 1]) makes the
    /// object unreliable. Longest visible body from the end face [px]: 0 = not checked, else
    /// in (0, 1e6].
    std::array<double, 2> expected_radius_px = {0.0, 0.0};
    double radius_tolerance = 0.1;
    std::array<double, 2> max_length_px = {0.0, 0.0};
    /// Without a hint the free ends are taken to face each other (a's before b's along the line
    /// from a's holder side to b's); when neither assignment leaves a gap of more than this
    /// [px] between them, the identities are flagged ambiguous, in [−1e5, 1e5].
    double identity_margin_px = 0.0;
    /// Without a hint: d of a and b points the way of these image angles (default: a's holder on
    /// the left, b's on the right), finite.
    std::array<double, 2> prior_alpha_rad = {std::numbers::pi, 0.0};
    /// Each object's holder is in view at its held end (a coaxial, narrower rod, as on a real
    /// rig and in sim::Renderer): the band end with background beyond it is the free end, which
    /// fixes d and, with prior_alpha_rad, the identity, also over a hint (step 7). Bands coaxial
    /// with a wider band and narrower than holder_max_radius_rel times it are holders, not
    /// objects; in (0, 1]. Off: the silhouettes alone (both ends alike).
    bool holders_visible = true;
    double holder_max_radius_rel = 0.8;
    std::uint64_t seed = 1;  ///< RANSAC seed: the same frame gives the same result
  };

  FeatureExtractor();  ///< default Params
  /// Throws std::invalid_argument naming the bad parameter and its allowed values.
  explicit FeatureExtractor(const Params& p);
  void set_params(const Params& p);
  const Params& params() const { return p_; }

  /// Features of frame (CV_8UC1, at least 16×16; anything else throws std::invalid_argument).
  /// `previous`: the last result of the same camera, if any; its reliable objects fix identities
  /// and directions (tracking), unreliable ones are ignored.
  Features extract(const cv::Mat& frame, const Features* previous = nullptr) const;

  /// Flattened frame (background = 1, CV_32FC1, smoothed by smooth_sigma_px): step 1 alone, for
  /// inspection and tests.
  cv::Mat flatten(const cv::Mat& frame) const;

 private:
  Params p_;
};

/// Throws std::invalid_argument("FeatureExtractor::Params.<field> must be ..., got ...").
void validate(const FeatureExtractor::Params& p);

/// Both cameras look horizontally, so image v measures height in both: z = (v0_i − v) / k_i
/// (camera i's row of the principal point and px per µm, from calibration).
struct VerticalCalibration {
  std::array<double, 2> v0_px = {0.0, 0.0};
  std::array<double, 2> px_per_um = {1.0, 1.0};  ///< > 0
  double max_mismatch_um = 50.0;  ///< largest height disagreement of a kept assignment, > 0
  double min_margin_um = 100.0;   ///< the next assignment must disagree by this much more, >= 0
};

/// Settles identities left ambiguous in one or both views (Features::identity_ambiguous) with the
/// other view: of the assignments, the one whose end faces have the same height in both views is
/// kept when it is clearly the best (by min_margin_um); its objects that passed their own checks
/// become reliable. Views that stay ambiguous are left as they were. Returns the number of views
/// settled (0–2). Throws std::invalid_argument for a bad calibration.
int resolve_identities(Features& cam1, Features& cam2, const VerticalCalibration& cal);

}  // namespace neuroservo::vision
