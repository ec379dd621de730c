#pragma once
/// @file feature_stages.hpp
/// The seven steps of FeatureExtractor::extract (features.hpp, "Pipeline"), one function each, so
/// that each step can be run and tested on its own. extract() calls them in order:
///
///   1. flatten           frame → flattened frame (background = 1)
///   2. find_levels       flattened frame → body level and edge level
///   3. edge_points       flattened frame, edge level → sub-pixel edge points
///   4. find_lines        edge points → straight edges (Line)
///   5. find_objects      edge points, lines → up to two objects (Band), jointly fitted
///   6. measure_end_face  one band, one orientation of d → ObjectFeatures (end face, reliability)
///   7. find_free_ends, assign_identities, measure_objects
///                        bands (+ previous result) → which band is a and b, and d of each
///
/// Step 7 calls step 6: matching a band to the previous result weighs its measured end face.
/// Not a stable API: for features.cpp and the vision tests only.
#include "neuroservo/vision/features.hpp"

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include <array>
#include <cstddef>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace neuroservo::vision::detail {

using Params = FeatureExtractor::Params;

/// Reason of an object that passed its own checks in an ambiguous view (Features::swapped holds
/// the other assignment); resolve_identities() clears it.
inline constexpr char kAmbiguous[] =
    "identity ambiguous: the free ends passed each other in this view (pass a previous result or "
    "resolve_identities with the other view)";

/// A number as the error messages and reasons print it (ostream default format).
std::string num(double v);

/// A sub-pixel crossing of the edge level, with the unit intensity gradient there (dark → bright,
/// i.e. pointing out of the silhouette).
struct EdgePoint {
  Eigen::Vector2d x;
  Eigen::Vector2d g;
};

/// A straight edge: points i with n·x ≈ c; n is the outward normal (towards the bright side).
struct Line {
  Eigen::Vector2d m = Eigen::Vector2d::Zero(), e = Eigen::Vector2d::UnitX(), n = Eigen::Vector2d::UnitY();
  double c = 0.0;
  std::vector<int> pts;
  double length = 0.0;  ///< extent of its points along e (set for the lines find_lines keeps)
};

/// An object candidate: two parallel edges of opposite polarity with the body between.
struct Band {
  int li = -1, lj = -1;       // lines (li is the edge on the +n side)
  std::vector<int> p1, p2;    // points of the +n edge and of the −n edge
  Eigen::Vector2d e = Eigen::Vector2d::UnitX(), n = Eigen::Vector2d::UnitY();  // common direction
                              // and normal (+n: outward of edge 1), set by the joint fit
  double c1 = 0, c2 = 0;      // offsets of the two edges (c1 > c2)
  double rms = 0;
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();  // a point on the mid-line inside the body
  int score = 0;
  std::pair<double, double> run;  // dark stretch of the mid-line, along line li
  double rad0 = 0;            // radius from the two RANSAC lines (before the joint fit)
  Eigen::Vector2d axis0 = Eigen::Vector2d::Zero(), dir0 = Eigen::Vector2d::UnitX();  // mid-line
  int dsign = 0;              // held end seen: d = dsign · e (0: not known)
  double radius() const { return 0.5 * (c1 - c2); }
  double cmid() const { return 0.5 * (c1 + c2); }
};

/// Smallest-eigenvalue direction of a 2×2 scatter (the normal of a least-squares line).
Eigen::Vector2d principal_direction(const Eigen::Matrix2d& S);
Eigen::Vector2d perp(const Eigen::Vector2d& v);
/// Least-squares line through L.pts (total least squares), normal oriented along the mean
/// gradient; false for fewer than 2 points.
bool fit_line(const std::vector<EdgePoint>& E, Line& L);

/// The inlier bounds steps 4–6 share, derived from Params.
struct Tolerances {
  double inlier_px;      ///< line_inlier_px
  double cos_normal;     ///< cos(normal_tolerance_rad)
  std::size_t min_pts;   ///< fewest points of an edge: max(8, min_edge_length_px / 2)
};
Tolerances tolerances(const Params& p);

// --- Step 1 ------------------------------------------------------------------------------------
/// Flattened frame: frame (CV_8UC1, at least 16×16: FeatureExtractor checks) smoothed by
/// smooth_sigma_px and divided by the robust polynomial background, so the background reads 1.
cv::Mat flatten(const cv::Mat& frame, const Params& p);

// --- Step 2 ------------------------------------------------------------------------------------
struct Levels {
  double body = 0.0;  ///< median of the clearly dark pixels (Features::body_level)
  double edge = 0.0;  ///< the edge level, threshold_level of the way from background to body
};
/// Levels of a flattened frame; nullopt when it has too few clearly dark pixels (no silhouette).
std::optional<Levels> find_levels(const cv::Mat& flat, const Params& p);

// --- Step 3 ------------------------------------------------------------------------------------
/// Sub-pixel crossings of `level` between horizontally and vertically neighbouring pixels of the
/// flattened frame inside roi (linear interpolation), with the unit gradient (central
/// differences) there.
std::vector<EdgePoint> edge_points(const cv::Mat& flat, double level, const cv::Rect& roi);

/// What steps 4–7 read: the flattened frame, its levels and its edge points at the edge level.
struct EdgeMap {
  cv::Mat flat;
  Levels levels;
  std::vector<EdgePoint> points;
};

// --- Step 4 ------------------------------------------------------------------------------------
/// Straight edges by sequential RANSAC (seeded by Params::seed), cut at gaps and kinks and joined
/// again where collinear; at most max_lines, each at least min_edge_length_px long.
std::vector<Line> find_lines(const std::vector<EdgePoint>& E, const Params& p);
/// A line as Features::lines reports it.
EdgeLine edge_line(const Line& l);

// --- Step 5 ------------------------------------------------------------------------------------
/// Objects: pairs of opposite lines with the body between, holders dropped (holders_visible),
/// best scored first; at most two, not sharing a stretch of edge nor overlapping, each jointly
/// fitted (one direction for both edges). Their dsign is still 0 (step 7 finds free ends).
std::vector<Band> find_objects(const EdgeMap& m, const std::vector<Line>& lines, const Params& p);

// --- Step 6 ------------------------------------------------------------------------------------
/// Features of band b as object o with d = sign · b.e: the end face at the band's −d end
/// (half-ellipse fit), with holders in view the held end, and the reliability checks (reason).
ObjectFeatures measure_end_face(const EdgeMap& m, const Band& b, int o, double sign, const Params& p);

// --- Step 7 ------------------------------------------------------------------------------------
/// With holders in view: sets each band's dsign where exactly one of its ends is followed by
/// background along its axis (that is the free end; a held end has its holder beyond it).
void find_free_ends(const EdgeMap& m, std::vector<Band>& bands, const Params& p);

/// The previous result if it holds a reliable object (a tracking hint), else nullptr.
const Features* tracking_hint(const Features* previous);

/// Step 6 with d from the band's free end, else from prior_alpha_rad[o].
ObjectFeatures measure_by_prior(const EdgeMap& m, const Band& b, int o, const Params& p);

/// Step 6 with d from the band's free end, else from the hint's α of object o; cost of taking b
/// for the hint's object o (0 when that is not reliable, then d as in measure_by_prior).
struct HintMatch {
  ObjectFeatures features;
  double cost = 0.0;
};
HintMatch measure_by_hint(const EdgeMap& m, const Band& b, int o, const Features& hint,
                          const Params& p);

/// Which band is object a and which b (−1: not found), and whether one view cannot tell.
struct Identities {
  std::array<int, 2> band = {-1, -1};
  bool ambiguous = false;
};
/// Decided by the free ends (holders in view), else by the hint (may be nullptr), else by the
/// set-up (prior_alpha_rad, free ends facing each other; ambiguous where they passed).
Identities assign_identities(const EdgeMap& m, const std::vector<Band>& bands, const Features* hint,
                             const Params& p);
/// Features of both objects for the assignment `band` (a, b): an object without a band is "not
/// found"; in an ambiguous view an object that passed its checks gets reason kAmbiguous.
std::array<ObjectFeatures, 2> measure_objects(const EdgeMap& m, const std::vector<Band>& bands,
                                              const std::array<int, 2>& band, bool ambiguous,
                                              const Features* hint, const Params& p);

}  // namespace neuroservo::vision::detail
