// Each step of FeatureExtractor::extract on its own (detail/feature_stages.hpp), on synthetic
// frames whose geometry is known exactly: a back-lit body is a dark band with a flat or
// half-elliptic end face, its holder a narrower coaxial rod.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <opencv2/core.hpp>
#include <string>
#include <utility>
#include <vector>

#include "neuroservo/vision/detail/feature_stages.hpp"
#include "neuroservo/vision/features.hpp"

using namespace neuroservo::vision;
using detail::Band;
using detail::EdgeMap;
using detail::EdgePoint;
using detail::Line;
using detail::Params;
using Eigen::Vector2d;

namespace {

constexpr double kPi = std::numbers::pi;

/// One cylinder's silhouette: end-face centre `face` [px], axis direction d at angle alpha (from
/// the end face into the body), radius r, length, end-face depth b (0: flat, seen edge-on), and
/// optionally a holder of radius holder_r from the far end on (to the image border).
struct Body {
  Vector2d face;
  double alpha = 0.0, r = 20.0, length = 180.0, b = 0.0, holder_r = 0.0;
  Vector2d d() const { return {std::cos(alpha), std::sin(alpha)}; }
  Vector2d n() const { return {-std::sin(alpha), std::cos(alpha)}; }
  Vector2d far() const { return face + length * d(); }
};

/// A convex polygon by its edges: outward unit normal n and offset c (n·x <= c inside).
struct Convex {
  std::vector<std::pair<Vector2d, double>> edges;
  explicit Convex(const std::vector<Vector2d>& poly) {
    Vector2d centroid = Vector2d::Zero();
    for (const Vector2d& q : poly) centroid += q;
    centroid /= double(poly.size());
    for (std::size_t k = 0; k < poly.size(); ++k) {
      const Vector2d e = poly[(k + 1) % poly.size()] - poly[k];
      if (e.norm() < 1e-9) continue;
      Vector2d n = Vector2d(e.y(), -e.x()).normalized();
      if (n.dot(poly[k] - centroid) < 0) n = -n;
      edges.emplace_back(n, n.dot(poly[k]));
    }
  }
  /// Signed distance (negative inside; exact inside and beside the edges, the corners rounded).
  double distance(const Vector2d& x) const {
    double d = -1e300;
    for (const auto& [n, c] : edges) d = std::max(d, n.dot(x) - c);
    return d;
  }
};

/// A back-lit frame: background 200, bodies 60, each edge a Gaussian-blurred step (σ = 1.2 px)
/// centred exactly on the outline, so the 50 % level is the true outline.
cv::Mat frame(const std::vector<Body>& bodies, int w = 640, int h = 360) {
  std::vector<Convex> shapes;
  for (const Body& s : bodies) {
    const Vector2d d = s.d(), n = s.n();
    std::vector<Vector2d> poly = {s.face + s.r * n, s.far() + s.r * n, s.far() - s.r * n};
    for (int k = 0; k < 32; ++k) {  // the end face, from −n round to +n
      const double th = -0.5 * kPi + kPi * k / 32.0;
      poly.push_back(s.face - s.b * std::cos(th) * d + s.r * std::sin(th) * n);
    }
    shapes.emplace_back(poly);
    if (s.holder_r > 0) {
      const Vector2d end = s.far() + 2000.0 * d;
      shapes.emplace_back(std::vector<Vector2d>{s.far() + s.holder_r * n, end + s.holder_r * n,
                                                end - s.holder_r * n, s.far() - s.holder_r * n});
    }
  }
  constexpr double kSigma = 1.2;
  cv::Mat img(h, w, CV_8UC1);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      double dark = 0.0;
      for (const Convex& c : shapes) {
        dark = std::max(dark, 0.5 * std::erfc(c.distance(Vector2d(x, y)) / (kSigma * std::sqrt(2.0))));
      }
      img.at<std::uint8_t>(y, x) = cv::saturate_cast<std::uint8_t>(200.0 - 140.0 * dark);
    }
  }
  return img;
}

/// Steps 1–3 on a frame: what steps 4–7 read.
EdgeMap edge_map(const cv::Mat& img, const Params& p) {
  EdgeMap m;
  m.flat = detail::flatten(img, p);
  m.levels = detail::find_levels(m.flat, p).value();
  m.points = detail::edge_points(m.flat, m.levels.edge, cv::Rect(0, 0, img.cols, img.rows));
  return m;
}

/// Steps 1–5.
std::vector<Band> objects(const EdgeMap& m, const Params& p) {
  return detail::find_objects(m, detail::find_lines(m.points, p), p);
}

double angle_between_axes(const Vector2d& e, double alpha) {  // e taken either way round
  const Vector2d d(std::cos(alpha), std::sin(alpha));
  return std::atan2(std::abs(e.x() * d.y() - e.y() * d.x()), std::abs(e.dot(d)));
}

/// Distance of q from the band's mid-line [px].
double off_axis(const Band& b, const Vector2d& q) { return std::abs(b.n.dot(q) - b.cmid()); }

/// Body a of the default set-up: holder on the left (prior α of a = π), free end facing right.
Body body_a(double v = 120.0) {
  Body s;
  s.face = Vector2d(300.0, v);
  s.alpha = kPi - 0.05;
  s.holder_r = 8.0;
  return s;
}
Body body_b(double v = 200.0) {
  Body s;
  s.face = Vector2d(340.0, v);
  s.alpha = 0.08;
  s.holder_r = 8.0;
  return s;
}

}  // namespace

// --- Step 1 ------------------------------------------------------------------------------------

TEST(VisionStages, FlattenDividesOutTheBackground) {
  // Background 120 → 230 across the frame, a dark body in the middle.
  cv::Mat img(200, 300, CV_8UC1);
  for (int y = 0; y < img.rows; ++y) {
    for (int x = 0; x < img.cols; ++x) {
      img.at<std::uint8_t>(y, x) = cv::saturate_cast<std::uint8_t>(120 + 110.0 * x / 299);
    }
  }
  img(cv::Rect(100, 80, 120, 40)).setTo(50);
  const cv::Mat n = detail::flatten(img, Params{});
  ASSERT_EQ(n.type(), CV_32FC1);
  for (int x : {5, 60, 150, 240, 294}) {
    EXPECT_NEAR(n.at<float>(20, x), 1.0, 0.02) << "background at u " << x;
    EXPECT_NEAR(n.at<float>(180, x), 1.0, 0.02) << "background at u " << x;
  }
  EXPECT_LT(n.at<float>(100, 160), 0.4);  // the body: 50 over a background of ~180
}

// --- Step 2 ------------------------------------------------------------------------------------

TEST(VisionStages, LevelsAreTheDarkMedianAndTheFiftyPercentLevel) {
  cv::Mat flat(64, 64, CV_32F, cv::Scalar(1.0));
  flat(cv::Rect(10, 10, 30, 20)).setTo(0.3);
  Params p;
  const auto lv = detail::find_levels(flat, p);
  ASSERT_TRUE(lv.has_value());
  EXPECT_NEAR(lv->body, 0.3, 1e-6);
  EXPECT_NEAR(lv->edge, 0.65, 1e-6);  // half way between body and background
  p.threshold_level = 0.3;
  EXPECT_NEAR(detail::find_levels(flat, p)->edge, 1.0 - 0.3 * 0.7, 1e-6);
  // A few dark pixels (a speck of dust, 9 of them, sampled every 2nd) are no silhouette.
  cv::Mat speck(64, 64, CV_32F, cv::Scalar(1.0));
  speck(cv::Rect(20, 20, 3, 3)).setTo(0.3);
  EXPECT_FALSE(detail::find_levels(speck, p).has_value());
  // Dark but within min_contrast of the background: none either.
  flat.setTo(0.8);
  EXPECT_FALSE(detail::find_levels(flat, p).has_value());
}

// --- Step 3 ------------------------------------------------------------------------------------

TEST(VisionStages, EdgePointsAreSubPixelCrossingsWithTheGradient) {
  // A vertical edge, dark on the left: 0.2 up to u = 9, 0.6 at u = 10, 1 from u = 11 on. The
  // level 0.5 is crossed 3/4 of the way from u = 9 to 10.
  cv::Mat flat(20, 30, CV_32F, cv::Scalar(1.0));
  flat.colRange(0, 10).setTo(0.2);
  flat.col(10).setTo(0.6);
  const std::vector<EdgePoint> E = detail::edge_points(flat, 0.5, cv::Rect(0, 0, 30, 20));
  ASSERT_EQ(E.size(), 18u);  // one per row but the first and last (no central difference there)
  for (const EdgePoint& q : E) {
    EXPECT_NEAR(q.x.x(), 9.75, 1e-6);
    EXPECT_NEAR(q.g.x(), 1.0, 1e-12);  // dark → bright: out of the silhouette
    EXPECT_NEAR(q.g.y(), 0.0, 1e-12);
  }
  EXPECT_TRUE(detail::edge_points(flat, 0.5, cv::Rect(12, 0, 18, 20)).empty());  // edge not in roi
  // The same edge lying horizontally: crossings between rows, gradient along +v.
  const std::vector<EdgePoint> H = detail::edge_points(flat.t(), 0.5, cv::Rect(0, 0, 20, 30));
  ASSERT_EQ(H.size(), 18u);
  for (const EdgePoint& q : H) {
    EXPECT_NEAR(q.x.y(), 9.75, 1e-6);
    EXPECT_NEAR(q.g.y(), 1.0, 1e-12);
  }
}

// --- Step 4 ------------------------------------------------------------------------------------

namespace {

/// Edge points every 0.5 px along s ∈ [s0, s1] of the line through p0 with direction angle a,
/// gradient along the given normal sign.
void add_edge(std::vector<EdgePoint>& E, const Vector2d& p0, double a, double s0, double s1,
              double normal_sign) {
  const Vector2d e(std::cos(a), std::sin(a)), n = normal_sign * Vector2d(-e.y(), e.x());
  for (double s = s0; s <= s1; s += 0.5) E.push_back({p0 + s * e, n});
}

}  // namespace

TEST(VisionStages, LinesAreTheStraightEdgesWithTheirPolarity) {
  // The two long edges of a body (40 px apart, opposite gradients); the upper one is interrupted
  // where another body crosses it (s in (80, 110)), which must not cut it in two lines.
  const double a = 0.2;
  const Vector2d n(-std::sin(a), std::cos(a));
  std::vector<EdgePoint> E;
  add_edge(E, Vector2d(40, 100), a, 0, 80, -1.0);
  add_edge(E, Vector2d(40, 100), a, 110, 250, -1.0);
  add_edge(E, Vector2d(40, 100) + 40.0 * n, a, 0, 250, 1.0);
  const std::vector<Line> lines = detail::find_lines(E, Params{});
  ASSERT_EQ(lines.size(), 2u);
  int upper = 0, lower = 0;
  for (const Line& l : lines) {
    EXPECT_LT(angle_between_axes(l.e, a), 1e-9);
    if (l.n.dot(n) < 0) {
      ++upper;
      EXPECT_EQ(l.pts.size(), 161u + 281u);  // both pieces
      EXPECT_NEAR(l.n.dot(Vector2d(40, 100)), l.c, 1e-9);
    } else {
      ++lower;
      EXPECT_EQ(l.pts.size(), 501u);
      EXPECT_NEAR(l.length, 250.0, 1e-9);
    }
    const EdgeLine el = detail::edge_line(l);
    EXPECT_EQ(el.points, int(l.pts.size()));
    EXPECT_EQ(el.length_px, l.length);
  }
  EXPECT_EQ(upper, 1);
  EXPECT_EQ(lower, 1);
}

TEST(VisionStages, LinesTouchingEndToEndAreCutApart) {
  // Two parallel edges end to end, 2 px apart across (e.g. bodies of slightly different radius
  // on one line, tips touching): no gap along them, and one compromise line holds both within
  // line_inlier_px. The cut where two lines fit far better than one gives each its own line.
  std::vector<EdgePoint> E;
  add_edge(E, Vector2d(20, 150), 0.0, 0, 150, -1.0);
  add_edge(E, Vector2d(170, 152), 0.0, 0.5, 150, -1.0);
  const std::vector<Line> lines = detail::find_lines(E, Params{});
  ASSERT_EQ(lines.size(), 2u);
  std::vector<std::pair<double, std::size_t>> found;  // (v of the line, its points)
  for (const Line& l : lines) {
    EXPECT_LT(angle_between_axes(l.e, 0.0), 1e-9);
    found.emplace_back(l.m.y(), l.pts.size());
  }
  std::sort(found.begin(), found.end());
  EXPECT_NEAR(found[0].first, 150.0, 1e-9);
  EXPECT_EQ(found[0].second, 301u);
  EXPECT_NEAR(found[1].first, 152.0, 1e-9);
  EXPECT_EQ(found[1].second, 300u);
  // Each shorter than min_edge_length_px: no line at all.
  Params p;
  p.min_edge_length_px = 200.0;
  EXPECT_TRUE(detail::find_lines(E, p).empty());
}

// --- Step 5 ------------------------------------------------------------------------------------

TEST(VisionStages, ObjectIsThePairOfEdgesAroundTheBodyNotTheHolder) {
  const Body s = body_b();
  Params p;
  const EdgeMap m = edge_map(frame({s}), p);
  const std::vector<Band> bands = objects(m, p);
  ASSERT_EQ(bands.size(), 1u);
  const Band& b = bands[0];
  EXPECT_NEAR(b.radius(), s.r, 0.1);
  EXPECT_LT(angle_between_axes(b.e, s.alpha), 2e-3);
  EXPECT_LT(b.rms, 0.2);
  EXPECT_LT(off_axis(b, s.face), 0.2);  // the mid-line is the axis
  EXPECT_EQ(b.dsign, 0);  // step 7 decides it
  // Without holders the holder's band is an object of its own.
  p.holders_visible = false;
  const std::vector<Band> all = objects(m, p);
  ASSERT_EQ(all.size(), 2u);
  EXPECT_NEAR(std::min(all[0].radius(), all[1].radius()), s.holder_r, 0.3);
}

TEST(VisionStages, BodiesOnOneLineAreCutWhereTheMidLineTurnsBright) {
  // Tips facing each other 24 px apart: their edges are collinear (one line each side); the two
  // bodies are told apart by the bright gap on the mid-line.
  Body a, b;
  a.face = Vector2d(228.0, 160.0);
  a.alpha = kPi;
  a.length = 180.0;
  b.face = Vector2d(252.0, 160.0);
  b.alpha = 0.0;
  b.length = 180.0;
  Params p;
  p.holders_visible = false;
  const EdgeMap m = edge_map(frame({a, b}), p);
  const std::vector<Line> lines = detail::find_lines(m.points, p);
  const std::vector<Band> bands = detail::find_objects(m, lines, p);
  ASSERT_EQ(bands.size(), 2u);
  EXPECT_EQ(bands[0].li, bands[1].li);  // one pair of lines
  const double u0 = bands[0].centre.x(), u1 = bands[1].centre.x();
  EXPECT_LT(std::min(u0, u1), 228.0);
  EXPECT_GT(std::max(u0, u1), 252.0);
  for (const Band& band : bands) EXPECT_NEAR(band.radius(), 20.0, 0.1);
}

// --- Step 6 ------------------------------------------------------------------------------------

TEST(VisionStages, EndFaceCentreOfAFlatAndOfAHalfEllipticFace) {
  for (double depth : {0.0, 12.0}) {
    Body s = body_b();
    s.b = depth;
    const Params p;
    const EdgeMap m = edge_map(frame({s}), p);
    const std::vector<Band> bands = objects(m, p);
    ASSERT_EQ(bands.size(), 1u);
    const double sign = bands[0].e.dot(s.d()) > 0 ? 1.0 : -1.0;
    const ObjectFeatures f = detail::measure_end_face(m, bands[0], 1, sign, p);
    const std::string what = "end-face depth " + std::to_string(depth);
    EXPECT_TRUE(f.reliable) << what << ": " << f.reason;
    EXPECT_TRUE(f.reason.empty()) << what;
    EXPECT_LT((f.uv - s.face).norm(), 0.25) << what;
    EXPECT_NEAR(std::remainder(f.alpha_rad - s.alpha, 2 * kPi), 0.0, 2e-3) << what;
    EXPECT_NEAR(f.radius_px, s.r, 0.1) << what;
    EXPECT_LT(f.cap_rms_px, 0.3) << what;
    // The held end: the shoulder beside the holder is the far end disc (flat here).
    ASSERT_TRUE(f.held_found) << what;
    EXPECT_LT((f.held_uv - s.far()).norm(), 0.25) << what;
  }
}

TEST(VisionStages, EndFaceFlagsWhatItCannotTrust) {
  const Body s = body_b();
  Params p;
  const EdgeMap m = edge_map(frame({s}), p);
  const Band band = objects(m, p).at(0);
  const double sign = band.e.dot(s.d()) > 0 ? 1.0 : -1.0;
  p.expected_radius_px[1] = 30.0;  // known geometry says otherwise: merged silhouettes?
  ObjectFeatures f = detail::measure_end_face(m, band, 1, sign, p);
  EXPECT_FALSE(f.reliable);
  EXPECT_NE(f.reason.find("differs from the expected 30 px"), std::string::npos) << f.reason;
  p = {};
  p.max_length_px[1] = 120.0;
  f = detail::measure_end_face(m, band, 1, sign, p);
  EXPECT_FALSE(f.reliable);
  EXPECT_NE(f.reason.find("longer than max_length_px 120"), std::string::npos) << f.reason;
  EXPECT_TRUE(detail::measure_end_face(m, band, 0, sign, p).reliable) << "o = 0 is not limited";

  // The end face beyond the image border: the edges run out of the frame.
  Body out = s;
  out.face = Vector2d(-30.0, 200.0);
  p = {};
  const EdgeMap mo = edge_map(frame({out}), p);
  const Band bo = objects(mo, p).at(0);
  f = detail::measure_end_face(mo, bo, 1, bo.e.dot(out.d()) > 0 ? 1.0 : -1.0, p);
  EXPECT_FALSE(f.reliable);
  EXPECT_EQ(f.reason, "end face not found (out of view?)");
  EXPECT_NEAR(f.radius_px, out.r, 0.1) << "still measured";
}

// --- Step 7 ------------------------------------------------------------------------------------

TEST(VisionStages, FreeEndIsTheEndWithBackgroundBeyondIt) {
  const Params p;
  for (const Body& s : {body_a(), body_b()}) {
    const EdgeMap m = edge_map(frame({s}), p);
    std::vector<Band> bands = objects(m, p);
    ASSERT_EQ(bands.size(), 1u);
    detail::find_free_ends(m, bands, p);
    ASSERT_NE(bands[0].dsign, 0);
    EXPECT_GT((double(bands[0].dsign) * bands[0].e).dot(s.d()), 0.99) << "d from the free end";
  }
  // No holder: background beyond both ends, so neither is known to be free.
  Body bare = body_b();
  bare.holder_r = 0.0;
  const EdgeMap m = edge_map(frame({bare}), p);
  std::vector<Band> bands = objects(m, p);
  ASSERT_EQ(bands.size(), 1u);
  detail::find_free_ends(m, bands, p);
  EXPECT_EQ(bands[0].dsign, 0);
}

TEST(VisionStages, HoldersDecideIdentity) {
  // b above a; the free ends passed each other (a's at u 400, right of b's at u 240): without
  // holders in view this view alone would be ambiguous, the holders tell.
  Body a = body_a(220.0), b = body_b(120.0);
  a.face.x() = 400.0;
  b.face.x() = 240.0;
  const Params p;
  const EdgeMap m = edge_map(frame({a, b}), p);
  std::vector<Band> bands = objects(m, p);
  ASSERT_EQ(bands.size(), 2u);
  detail::find_free_ends(m, bands, p);
  const detail::Identities id = detail::assign_identities(m, bands, nullptr, p);
  EXPECT_FALSE(id.ambiguous);
  ASSERT_GE(id.band[0], 0);
  ASSERT_GE(id.band[1], 0);
  EXPECT_LT(off_axis(bands[id.band[0]], a.face), 1.0) << "a is the lower body";
  const auto f = detail::measure_objects(m, bands, id.band, id.ambiguous, nullptr, p);
  for (int o = 0; o < 2; ++o) {
    const Body& s = o == 0 ? a : b;
    EXPECT_TRUE(f[o].reliable) << "ab"[o] << ": " << f[o].reason;
    EXPECT_LT((f[o].uv - s.face).norm(), 0.25) << "ab"[o];
    EXPECT_NEAR(std::remainder(f[o].alpha_rad - s.alpha, 2 * kPi), 0.0, 2e-3) << "ab"[o];
  }
}

TEST(VisionStages, WithoutHoldersFreeEndsFaceEachOtherOrAreAmbiguous) {
  Params p;
  p.holders_visible = false;
  Body a = body_a(), b = body_b();
  a.holder_r = b.holder_r = 0.0;
  a.length = b.length = 150.0;
  {  // facing: a's free end (u 300) before b's (u 340) from a's holder side to b's
    const EdgeMap m = edge_map(frame({a, b}), p);
    std::vector<Band> bands = objects(m, p);
    ASSERT_EQ(bands.size(), 2u);
    detail::find_free_ends(m, bands, p);  // holders off: nothing
    EXPECT_EQ(bands[0].dsign, 0);
    const detail::Identities id = detail::assign_identities(m, bands, nullptr, p);
    EXPECT_FALSE(id.ambiguous);
    ASSERT_GE(id.band[0], 0);
    EXPECT_LT(off_axis(bands[id.band[0]], a.face), 1.0);
    const auto f = detail::measure_objects(m, bands, id.band, id.ambiguous, nullptr, p);
    EXPECT_TRUE(f[0].reliable && f[1].reliable) << f[0].reason << " / " << f[1].reason;
    EXPECT_LT((f[0].uv - a.face).norm(), 0.3);
    EXPECT_LT((f[1].uv - b.face).norm(), 0.3);

    // A previous result decides over the set-up: here one with a and b swapped.
    Features swapped;
    swapped.object = {f[1], f[0]};
    const detail::Identities tracked = detail::assign_identities(m, bands, &swapped, p);
    EXPECT_EQ(tracked.band[0], id.band[1]);
    EXPECT_EQ(tracked.band[1], id.band[0]);
    EXPECT_FALSE(tracked.ambiguous);
    EXPECT_EQ(detail::tracking_hint(&swapped), &swapped);
    swapped.object[0].reliable = swapped.object[1].reliable = false;
    EXPECT_EQ(detail::tracking_hint(&swapped), nullptr) << "no reliable object: no hint";
  }
  {  // passed: a's free end right of b's, so either assignment fits this view alone
    a.face.x() = 400.0;
    b.face.x() = 240.0;
    const EdgeMap m = edge_map(frame({a, b}), p);
    const std::vector<Band> bands = objects(m, p);
    ASSERT_EQ(bands.size(), 2u);
    const detail::Identities id = detail::assign_identities(m, bands, nullptr, p);
    EXPECT_TRUE(id.ambiguous);
    const auto f = detail::measure_objects(m, bands, id.band, id.ambiguous, nullptr, p);
    for (int o = 0; o < 2; ++o) {
      EXPECT_FALSE(f[o].reliable);
      EXPECT_STREQ(f[o].reason.c_str(), detail::kAmbiguous);
    }
  }
  {  // one body alone, no hint: placed by the side it lies on, and flagged
    Body alone = body_b();
    alone.holder_r = 0.0;
    alone.length = 150.0;
    const EdgeMap m = edge_map(frame({alone}), p);
    const std::vector<Band> bands = objects(m, p);
    ASSERT_EQ(bands.size(), 1u);
    const detail::Identities id = detail::assign_identities(m, bands, nullptr, p);
    EXPECT_TRUE(id.ambiguous);
    EXPECT_EQ(id.band[0], -1);  // centre u ≈ 415 > 319.5: right half, so b
    EXPECT_EQ(id.band[1], 0);
    const auto f = detail::measure_objects(m, bands, id.band, false, nullptr, p);
    EXPECT_EQ(f[0].reason, "not found: no pair of parallel long edges with the body between");
  }
}
