#include "neuroservo/vision/features.hpp"

#include <opencv2/imgproc.hpp>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <sstream>
#include <stdexcept>

namespace neuroservo::vision {

namespace {

std::string num(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

[[noreturn]] void fail(const std::string& field, const std::string& what, double got) {
  throw std::invalid_argument("FeatureExtractor::Params." + field + " must be " + what + ", got " +
                              num(got));
}

void in_range(double v, double lo, double hi, const std::string& field) {
  if (!(v >= lo && v <= hi)) fail(field, "in [" + num(lo) + ", " + num(hi) + "]", v);
}
void in_open_closed(double v, double lo, double hi, const std::string& field) {
  if (!(v > lo && v <= hi)) fail(field, "in (" + num(lo) + ", " + num(hi) + "]", v);
}

}  // namespace

void validate(const FeatureExtractor::Params& p) {
  in_range(p.smooth_sigma_px, 0.0, 10.0, "smooth_sigma_px");
  in_range(p.threshold_level, 0.2, 0.8, "threshold_level");
  in_range(p.min_contrast, 0.05, 0.95, "min_contrast");
  in_range(p.background_degree, 0, 4, "background_degree");
  in_range(p.background_cells, 16, 1024, "background_cells");
  in_open_closed(p.line_inlier_px, 0.0, 20.0, "line_inlier_px");
  in_range(p.normal_tolerance_rad, 0.05, 1.2, "normal_tolerance_rad");
  in_range(p.ransac_iterations, 10, 100000, "ransac_iterations");
  in_range(p.max_lines, 2, 64, "max_lines");
  in_open_closed(p.min_edge_length_px, 0.0, 1e5, "min_edge_length_px");
  in_open_closed(p.min_radius_px, 0.0, 1e5, "min_radius_px");
  in_open_closed(p.max_radius_px, 0.0, 1e5, "max_radius_px");
  if (!(p.min_radius_px < p.max_radius_px)) {
    fail("max_radius_px", "> min_radius_px (" + num(p.min_radius_px) + ")", p.max_radius_px);
  }
  in_open_closed(p.parallel_tolerance_rad, 0.0, 0.5, "parallel_tolerance_rad");
  in_open_closed(p.max_edge_rms_px, 0.0, 20.0, "max_edge_rms_px");
  in_open_closed(p.max_cap_rms_px, 0.0, 20.0, "max_cap_rms_px");
  in_range(p.max_cap_rms_rel, 0.0, 1.0, "max_cap_rms_rel");
  in_range(p.edge_start_tolerance_px, 0.0, 1e4, "edge_start_tolerance_px");
  in_range(p.edge_start_tolerance_rel, 0.0, 2.0, "edge_start_tolerance_rel");
  for (int o = 0; o < 2; ++o) {
    const std::string i = "[" + std::to_string(o) + "]";
    if (p.expected_radius_px[o] != 0.0) {
      in_range(p.expected_radius_px[o], p.min_radius_px, p.max_radius_px,
               "expected_radius_px" + i + " (0 = off, else)");
    }
    if (p.max_length_px[o] != 0.0) {
      in_open_closed(p.max_length_px[o], 0.0, 1e6, "max_length_px" + i + " (0 = off, else)");
    }
  }
  in_range(p.identity_margin_px, -1e5, 1e5, "identity_margin_px");
  in_open_closed(p.holder_max_radius_rel, 0.0, 1.0, "holder_max_radius_rel");
  in_open_closed(p.radius_tolerance, 0.0, 1.0, "radius_tolerance");
  for (int o = 0; o < 2; ++o) {
    if (!std::isfinite(p.prior_alpha_rad[o])) {
      fail("prior_alpha_rad[" + std::to_string(o) + "]", "finite", p.prior_alpha_rad[o]);
    }
  }
}

namespace {
const char* const kAmbiguous =
    "identity ambiguous: the free ends passed each other in this view (pass a previous result or "
    "resolve_identities with the other view)";
}  // namespace

namespace detail {

/// A sub-pixel crossing of the edge level, with the unit intensity gradient there (dark → bright,
/// i.e. pointing out of the silhouette).
struct EdgePoint {
  Eigen::Vector2d x;
  Eigen::Vector2d g;
};

/// A straight edge: points i with n·x ≈ c; n is the outward normal (towards the bright side).
struct Line {
  Eigen::Vector2d m, e, n;
  double c = 0.0;
  std::vector<int> pts;
};

/// An object candidate: two parallel edges of opposite polarity with the body between.
struct Band {
  int li = -1, lj = -1;       // lines (li is the edge on the +n side)
  std::vector<int> p1, p2;    // points of the +n edge and of the −n edge
  Eigen::Vector2d e, n;       // common direction and normal (+n: outward of edge 1)
  double c1 = 0, c2 = 0;      // offsets of the two edges (c1 > c2)
  double rms = 0;
  Eigen::Vector2d centre;     // a point on the mid-line inside the body
  int score = 0;
  std::pair<double, double> run;  // dark stretch of the mid-line, along line li
  double rad0 = 0;            // radius from the two RANSAC lines (before the joint fit)
  Eigen::Vector2d axis0 = Eigen::Vector2d::Zero(), dir0 = Eigen::Vector2d::UnitX();  // mid-line
  int dsign = 0;              // held end seen: d = dsign · e (0: not known)
  double radius() const { return 0.5 * (c1 - c2); }
  double cmid() const { return 0.5 * (c1 + c2); }
};

/// Smallest-eigenvalue direction of a 2×2 scatter (the normal of a least-squares line).
Eigen::Vector2d principal_direction(const Eigen::Matrix2d& S) {
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(S);
  return es.eigenvectors().col(1);  // largest eigenvalue: the line direction
}

Eigen::Vector2d perp(const Eigen::Vector2d& v) { return Eigen::Vector2d(-v.y(), v.x()); }

/// Least-squares line through pts (total least squares), normal oriented along the mean gradient.
bool fit_line(const std::vector<EdgePoint>& E, Line& L) {
  if (L.pts.size() < 2) return false;
  Eigen::Vector2d m = Eigen::Vector2d::Zero(), g = Eigen::Vector2d::Zero();
  for (int i : L.pts) {
    m += E[i].x;
    g += E[i].g;
  }
  m /= double(L.pts.size());
  Eigen::Matrix2d S = Eigen::Matrix2d::Zero();
  for (int i : L.pts) {
    const Eigen::Vector2d q = E[i].x - m;
    S += q * q.transpose();
  }
  L.m = m;
  L.e = principal_direction(S);
  L.n = perp(L.e);
  if (L.n.dot(g) < 0) L.n = -L.n;
  L.c = L.n.dot(m);
  return true;
}

}  // namespace detail

FeatureExtractor::FeatureExtractor() : FeatureExtractor(Params{}) {}
FeatureExtractor::FeatureExtractor(const Params& p) { set_params(p); }

void FeatureExtractor::set_params(const Params& p) {
  validate(p);
  p_ = p;
}

namespace {

void check_frame(const cv::Mat& frame) {
  if (frame.empty()) throw std::invalid_argument("FeatureExtractor: frame is empty (need CV_8UC1)");
  if (frame.type() != CV_8UC1) {
    throw std::invalid_argument("FeatureExtractor: frame must be CV_8UC1 (one 8-bit grey channel), got "
                                "type " + std::to_string(frame.type()) + " with " +
                                std::to_string(frame.channels()) + " channel(s)");
  }
  if (frame.cols < 16 || frame.rows < 16) {
    throw std::invalid_argument("FeatureExtractor: frame must be at least 16×16, got " +
                                std::to_string(frame.cols) + "×" + std::to_string(frame.rows));
  }
}

/// Robust polynomial background (see file comment of features.hpp), evaluated at full size.
cv::Mat fit_background(const cv::Mat& frame, int degree, int cells) {
  const int W = frame.cols, H = frame.rows;
  const int cw = std::min(cells, W);
  const int ch = std::max(4, std::min(H, int(std::lround(double(cw) * H / W))));
  cv::Mat small;
  cv::resize(frame, small, cv::Size(cw, ch), 0, 0, cv::INTER_AREA);
  small.convertTo(small, CV_64F);
  const double cx = 0.5 * (W - 1), cy = 0.5 * (H - 1), hx = std::max(0.5 * W, 1.0),
               hy = std::max(0.5 * H, 1.0);
  std::vector<std::pair<int, int>> mono;
  for (int a = 0; a <= degree; ++a)
    for (int b = 0; a + b <= degree; ++b) mono.emplace_back(a, b);
  const int nt = int(mono.size()), np = cw * ch;
  Eigen::MatrixXd A(np, nt);
  Eigen::VectorXd y(np);
  for (int j = 0; j < ch; ++j) {
    const double vn = ((j + 0.5) * H / ch - 0.5 - cy) / hy;
    for (int i = 0; i < cw; ++i) {
      const double un = ((i + 0.5) * W / cw - 0.5 - cx) / hx;
      const int k = j * cw + i;
      for (int t = 0; t < nt; ++t) A(k, t) = std::pow(un, mono[t].first) * std::pow(vn, mono[t].second);
      y[k] = small.at<double>(j, i);
    }
  }
  // Start from the clearly bright pixels, then keep those within ±15 % of the current fit.
  std::vector<double> sorted(y.data(), y.data() + np);
  std::nth_element(sorted.begin(), sorted.begin() + np * 95 / 100, sorted.end());
  const double p95 = sorted[np * 95 / 100];
  std::vector<char> use(np);
  for (int k = 0; k < np; ++k) use[k] = y[k] > 0.6 * p95;
  Eigen::VectorXd coef = Eigen::VectorXd::Zero(nt);
  coef[0] = p95;
  for (int it = 0; it < 5; ++it) {
    int n = 0;
    for (int k = 0; k < np; ++k) n += use[k];
    if (n < 3 * nt) break;  // too few background pixels: keep the last (or constant) fit
    Eigen::MatrixXd As(n, nt);
    Eigen::VectorXd ys(n);
    for (int k = 0, r = 0; k < np; ++k) {
      if (!use[k]) continue;
      As.row(r) = A.row(k);
      ys[r++] = y[k];
    }
    coef = As.colPivHouseholderQr().solve(ys);
    const Eigen::VectorXd f = A * coef;
    for (int k = 0; k < np; ++k) use[k] = y[k] > 0.85 * f[k] && y[k] < 1.15 * f[k];
  }
  // Evaluated on the reduced grid and brought to full size bilinearly: the surface is so smooth
  // that this is exact to ~0.01 DN (and ~10× cheaper than evaluating every pixel).
  const Eigen::VectorXd fs = A * coef;
  cv::Mat small_bg(ch, cw, CV_32F);
  for (int j = 0; j < ch; ++j) {
    for (int i = 0; i < cw; ++i) small_bg.at<float>(j, i) = float(std::max(fs[j * cw + i], 1.0));
  }
  cv::Mat bg;
  cv::resize(small_bg, bg, cv::Size(W, H), 0, 0, cv::INTER_LINEAR);
  return bg;
}

/// Sub-pixel crossings of level `thr` between horizontally and vertically neighbouring pixels of
/// N inside roi (linear interpolation), with the unit gradient (central differences) there.
std::vector<detail::EdgePoint> crossings(const cv::Mat& N, double thr, const cv::Rect& roi) {
  using Eigen::Vector2d;
  std::vector<detail::EdgePoint> E;
  const int W = N.cols, H = N.rows;
  const int x0 = std::max(roi.x, 0), y0 = std::max(roi.y, 0);
  const int x1 = std::min(roi.x + roi.width, W), y1 = std::min(roi.y + roi.height, H);
  for (int y = std::max(y0, 1); y < std::min(y1, H - 1); ++y) {
    const float *r = N.ptr<float>(y), *ru = N.ptr<float>(y - 1), *rd = N.ptr<float>(y + 1);
    for (int x = x0; x + 1 < std::min(x1, W); ++x) {
      const double a = r[x] - thr, b = r[x + 1] - thr;
      if ((a < 0) == (b < 0)) continue;
      const double f = a / (a - b);
      const Vector2d g(r[x + 1] - r[x], 0.25 * ((rd[x] - ru[x]) + (rd[x + 1] - ru[x + 1])));
      if (g.squaredNorm() > 0) E.push_back({Vector2d(x + f, y), g.normalized()});
    }
  }
  for (int y = y0; y + 1 < std::min(y1, H); ++y) {
    const float *r = N.ptr<float>(y), *rd = N.ptr<float>(y + 1);
    for (int x = std::max(x0, 1); x < std::min(x1, W - 1); ++x) {
      const double a = r[x] - thr, b = rd[x] - thr;
      if ((a < 0) == (b < 0)) continue;
      const double f = a / (a - b);
      const Vector2d g(0.25 * ((r[x + 1] - r[x - 1]) + (rd[x + 1] - rd[x - 1])), rd[x] - r[x]);
      if (g.squaredNorm() > 0) E.push_back({Vector2d(x, y + f), g.normalized()});
    }
  }
  return E;
}

}  // namespace

cv::Mat FeatureExtractor::flatten(const cv::Mat& frame) const {
  check_frame(frame);
  const cv::Mat bg = fit_background(frame, p_.background_degree, p_.background_cells);
  cv::Mat f;
  frame.convertTo(f, CV_32F);
  if (p_.smooth_sigma_px > 0) {
    cv::GaussianBlur(f, f, cv::Size(0, 0), p_.smooth_sigma_px, p_.smooth_sigma_px, cv::BORDER_REPLICATE);
  }
  cv::divide(f, bg, f);
  return f;
}

Features FeatureExtractor::extract(const cv::Mat& frame, const Features* previous) const {
  using detail::Band;
  using detail::EdgePoint;
  using detail::Line;
  using Eigen::Vector2d;
  const cv::Mat N = flatten(frame);
  const int W = N.cols, H = N.rows;
  Features out;
  auto none = [&](const std::string& why) {
    for (auto& o : out.object) {
      o.reliable = false;
      o.reason = why;
    }
    return out;
  };

  // --- Body level and edge level --------------------------------------------------------------
  std::vector<float> dark;
  for (int y = 0; y < H; y += 2) {
    const float* r = N.ptr<float>(y);
    for (int x = 0; x < W; x += 2) {
      if (r[x] < 1.0 - p_.min_contrast) dark.push_back(r[x]);
    }
  }
  if (dark.size() < 16) return none("no dark silhouette in the frame");
  std::nth_element(dark.begin(), dark.begin() + dark.size() / 2, dark.end());
  const double body = dark[dark.size() / 2];
  out.body_level = body;
  const double thr = 1.0 - p_.threshold_level * (1.0 - body);

  // --- Sub-pixel crossings of the edge level ----------------------------------------------------
  const std::vector<EdgePoint> E = crossings(N, thr, cv::Rect(0, 0, W, H));
  if (E.size() < 8) return none("no silhouette edges in the frame");

  // --- Sequential RANSAC for straight edges ------------------------------------------------------
  const double tol = p_.line_inlier_px, cos_tol = std::cos(p_.normal_tolerance_rad);
  std::mt19937_64 gen(p_.seed);
  std::vector<int> pool(E.size());
  for (std::size_t i = 0; i < E.size(); ++i) pool[i] = int(i);
  std::vector<Line> lines;
  const std::size_t min_pts = std::size_t(std::max(8.0, 0.5 * p_.min_edge_length_px));
  constexpr std::size_t kScoreSample = 4000;  // hypotheses are scored on a subsample of the pool
  int failures = 0;
  while (int(lines.size()) < p_.max_lines && failures < 3 && pool.size() >= min_pts) {
    std::vector<int> sample = pool;
    if (sample.size() > kScoreSample) {
      std::shuffle(sample.begin(), sample.end(), gen);
      sample.resize(kScoreSample);
    }
    std::uniform_int_distribution<std::size_t> pick(0, pool.size() - 1);
    int best = 0;
    Vector2d bn = Vector2d::Zero();
    double bc = 0;
    for (int it = 0; it < p_.ransac_iterations; ++it) {
      const EdgePoint& A = E[pool[pick(gen)]];
      const EdgePoint& B = E[pool[pick(gen)]];
      const Vector2d dv = B.x - A.x;
      if (dv.norm() < 0.25 * p_.min_edge_length_px) continue;
      Vector2d n = detail::perp(dv).normalized();
      if (n.dot(A.g) < 0) n = -n;
      if (n.dot(A.g) < cos_tol || n.dot(B.g) < cos_tol) continue;
      const double c = n.dot(A.x);
      int cnt = 0;
      for (int i : sample) cnt += std::abs(n.dot(E[i].x) - c) < tol && n.dot(E[i].g) > cos_tol;
      if (cnt > best) {
        best = cnt;
        bn = n;
        bc = c;
      }
    }
    if (best < 2) {
      ++failures;
      continue;
    }
    Line L;
    L.n = bn;
    L.c = bc;
    for (int round = 0; round < 3; ++round) {
      L.pts.clear();
      for (int i : pool) {
        if (std::abs(L.n.dot(E[i].x) - L.c) < tol && L.n.dot(E[i].g) > cos_tol) L.pts.push_back(i);
      }
      if (!detail::fit_line(E, L)) break;
    }
    double smin = 1e300, smax = -1e300;
    for (int i : L.pts) {
      const double s = L.e.dot(E[i].x - L.m);
      smin = std::min(smin, s);
      smax = std::max(smax, s);
    }
    if (L.pts.size() < min_pts || smax - smin < p_.min_edge_length_px) {
      ++failures;
      continue;
    }
    failures = 0;
    // Two nearly collinear edges (e.g. the top edges of two bodies on one line, a few px apart)
    // can win one compromise line that fits neither. So the inliers are cut into contiguous
    // pieces (gaps > 4 px), each piece is fitted on its own, and pieces are joined again only where
    // they are collinear (all points within 0.6 · tol of the joined line): the visible pieces of
    // one edge interrupted by the other body stay one line.
    std::vector<Line> groups;
    {
      std::vector<std::pair<double, int>> order;
      for (int i : L.pts) order.emplace_back(L.e.dot(E[i].x - L.m), i);
      std::sort(order.begin(), order.end());
      std::vector<Line> pieces;
      Line cur;
      for (std::size_t k = 0; k < order.size(); ++k) {
        if (k > 0 && order[k].first - order[k - 1].first > 4.0) {
          pieces.push_back(cur);
          cur.pts.clear();
        }
        cur.pts.push_back(order[k].second);
      }
      pieces.push_back(cur);
      // Edges that touch end to end leave no gap: a piece whose points fit two lines (split at
      // one place along it) far better than one is cut there (kept apart unless collinear).
      {
        std::vector<Line> cut;
        std::vector<Line> todo = pieces;
        while (!todo.empty()) {
          Line q = std::move(todo.back());
          todo.pop_back();
          const std::size_t n = q.pts.size();
          if (n < 40) {
            cut.push_back(std::move(q));
            continue;
          }
          // Prefix moments of the points in order along the line: scatter of any run in O(1).
          std::vector<Eigen::Matrix<double, 5, 1>> pre(n + 1, Eigen::Matrix<double, 5, 1>::Zero());
          for (std::size_t k = 0; k < n; ++k) {
            const Vector2d x = E[q.pts[k]].x - E[q.pts[0]].x;
            Eigen::Matrix<double, 5, 1> m;
            m << x.x(), x.y(), x.x() * x.x(), x.x() * x.y(), x.y() * x.y();
            pre[k + 1] = pre[k] + m;
          }
          auto sse = [&](std::size_t a, std::size_t b) {  // points [a, b)
            const double c = double(b - a);
            const Eigen::Matrix<double, 5, 1> m = pre[b] - pre[a];
            const double mx = m[0] / c, my = m[1] / c;
            const double sxx = m[2] - c * mx * mx, sxy = m[3] - c * mx * my, syy = m[4] - c * my * my;
            const double tr = sxx + syy, det = sxx * syy - sxy * sxy;
            return std::max(0.0, 0.5 * tr - std::sqrt(std::max(0.0, 0.25 * tr * tr - det)));
          };
          const double all = sse(0, n);
          double best = all;
          std::size_t at = 0;
          for (std::size_t k = 20; k + 20 <= n; ++k) {
            const double v = sse(0, k) + sse(k, n);
            if (v < best) {
              best = v;
              at = k;
            }
          }
          if (at > 0 && all / double(n) > 0.15 && best < 0.25 * all) {
            Line l, r;
            l.pts.assign(q.pts.begin(), q.pts.begin() + long(at));
            r.pts.assign(q.pts.begin() + long(at), q.pts.end());
            todo.push_back(std::move(l));
            todo.push_back(std::move(r));
          } else {
            cut.push_back(std::move(q));
          }
        }
        pieces.swap(cut);
      }
      std::vector<Line> fitted, small;
      for (Line& q : pieces) {
        if (q.pts.size() >= 8 && detail::fit_line(E, q)) fitted.push_back(std::move(q));
        else small.push_back(std::move(q));
      }
      std::sort(fitted.begin(), fitted.end(),
                [](const Line& x, const Line& y) { return x.pts.size() > y.pts.size(); });
      for (Line& q : fitted) {
        bool joined = false;
        // Collinear: the piece's points lie on the group's line (median distance under 0.5 px,
        // robust to the few points where an edge bends into an end-face outline).
        for (Line& g : groups) {
          // Same direction (the RANSAC band also holds short stretches of edges that merely
          // cross it) and on the line.
          if (!(g.n.dot(q.n) > std::cos(2.0 * p_.parallel_tolerance_rad))) continue;
          std::vector<double> dist;
          for (int i : q.pts) dist.push_back(std::abs(g.n.dot(E[i].x) - g.c));
          std::nth_element(dist.begin(), dist.begin() + dist.size() / 2, dist.end());
          if (!(dist[dist.size() / 2] < 0.5)) continue;
          Line j = g;
          j.pts.insert(j.pts.end(), q.pts.begin(), q.pts.end());
          detail::fit_line(E, j);
          g = std::move(j);
          joined = true;
          break;
        }
        if (!joined) groups.push_back(std::move(q));
      }
      for (const Line& q : small) {  // stragglers join the group they lie on, if any
        for (Line& g : groups) {
          bool fits = true;
          for (int i : q.pts) fits = fits && std::abs(g.n.dot(E[i].x) - g.c) < tol;
          if (!fits) continue;
          g.pts.insert(g.pts.end(), q.pts.begin(), q.pts.end());
          detail::fit_line(E, g);
          break;
        }
      }
    }
    // Each group then takes all its inliers from the pool (a piece may be a short part of an
    // edge whose other parts the compromise line missed), largest group first, no point twice.
    std::sort(groups.begin(), groups.end(),
              [](const Line& x, const Line& y) { return x.pts.size() > y.pts.size(); });
    {
      std::vector<char> taken(E.size(), 0);
      for (Line& g : groups) {
        for (int round = 0; round < 2; ++round) {
          std::vector<int> mine;
          for (int i : pool) {
            if (!taken[i] && std::abs(g.n.dot(E[i].x) - g.c) < tol && g.n.dot(E[i].g) > cos_tol) {
              mine.push_back(i);
            }
          }
          if (mine.size() < 2) break;
          Line h = g;
          h.pts = std::move(mine);
          if (!detail::fit_line(E, h)) break;
          g = std::move(h);
        }
        for (int i : g.pts) taken[i] = 1;
      }
    }
    std::vector<int> rest;
    rest.reserve(pool.size());
    for (int i : pool) {
      bool near = std::abs(L.n.dot(E[i].x) - L.c) < 2 * tol && L.n.dot(E[i].g) > cos_tol;
      for (const Line& g : groups) {
        near = near || (std::abs(g.n.dot(E[i].x) - g.c) < 2 * tol && g.n.dot(E[i].g) > cos_tol);
      }
      if (!near) rest.push_back(i);
    }
    pool.swap(rest);
    for (Line& g : groups) {
      double gmin = 1e300, gmax = -1e300;
      for (int i : g.pts) {
        const double t = g.e.dot(E[i].x - g.m);
        gmin = std::min(gmin, t);
        gmax = std::max(gmax, t);
      }
      if (g.pts.size() < min_pts || gmax - gmin < p_.min_edge_length_px) continue;
      if (int(lines.size()) >= p_.max_lines) break;
      out.lines.push_back({g.m, g.e, g.n, int(g.pts.size()), gmax - gmin});
      lines.push_back(std::move(g));
    }
  }

  // --- Pairs of edges: candidate objects --------------------------------------------------------
  auto sample_dark = [&](const Vector2d& q) {
    const int x = int(std::lround(q.x())), y = int(std::lround(q.y()));
    if (x < 0 || y < 0 || x >= W || y >= H) return false;
    return N.at<float>(y, x) < thr;
  };
  const double cos_par = std::cos(p_.parallel_tolerance_rad);
  std::vector<Band> cands;
  for (std::size_t i = 0; i < lines.size(); ++i) {
    for (std::size_t j = i + 1; j < lines.size(); ++j) {
      const Line &Li = lines[i], &Lj = lines[j];
      if (!(Li.n.dot(Lj.n) < -cos_par)) continue;
      // Each edge lies on the dark side of the other.
      const double di = Li.c - Li.n.dot(Lj.m), dj = Lj.c - Lj.n.dot(Li.m);
      if (!(di > 0 && dj > 0)) continue;
      const double w = 0.5 * (di + dj);
      if (w < 2 * p_.min_radius_px || w > 2 * p_.max_radius_px) continue;
      // Positions of both edges' points along Li.
      std::vector<double> si(Li.pts.size()), sj(Lj.pts.size());
      double lo_all = 1e300, hi_all = -1e300;
      for (std::size_t k = 0; k < Li.pts.size(); ++k) {
        si[k] = Li.e.dot(E[Li.pts[k]].x - Li.m);
        lo_all = std::min(lo_all, si[k]);
        hi_all = std::max(hi_all, si[k]);
      }
      for (std::size_t k = 0; k < Lj.pts.size(); ++k) {
        sj[k] = Li.e.dot(E[Lj.pts[k]].x - Li.m);
        lo_all = std::min(lo_all, sj[k]);
        hi_all = std::max(hi_all, sj[k]);
      }
      // Dark runs of the mid-line: collinear edges of two separate bodies (e.g. the tips facing
      // each other on one line) are split where the mid-line turns bright between them, while a
      // body crossing the band (dark) keeps both pieces of an edge together.
      const Vector2d mid0 = Li.m - 0.5 * w * Li.n;
      std::vector<std::pair<double, double>> runs;
      double run0 = 0;
      bool in_run = false;
      for (double q = lo_all; q <= hi_all + 1.0; q += 1.0) {
        const bool dk = q <= hi_all && sample_dark(mid0 + q * Li.e);
        if (dk && !in_run) run0 = q;
        if (!dk && in_run) runs.emplace_back(run0, q - 1.0);
        in_run = dk;
      }
      for (const auto& [r0, r1] : runs) {
        if (r1 - r0 < p_.min_edge_length_px) continue;
        Band b;
        b.li = int(i);
        b.lj = int(j);
        double a1 = 1e300, b1 = -1e300, a2 = 1e300, b2 = -1e300;
        for (std::size_t k = 0; k < si.size(); ++k) {
          if (si[k] < r0 - 2 || si[k] > r1 + 2) continue;
          b.p1.push_back(Li.pts[k]);
          a1 = std::min(a1, si[k]);
          b1 = std::max(b1, si[k]);
        }
        for (std::size_t k = 0; k < sj.size(); ++k) {
          if (sj[k] < r0 - 2 || sj[k] > r1 + 2) continue;
          b.p2.push_back(Lj.pts[k]);
          a2 = std::min(a2, sj[k]);
          b2 = std::max(b2, sj[k]);
        }
        if (b.p1.size() < min_pts || b.p2.size() < min_pts) continue;
        const double lo = std::max(a1, a2), hi = std::min(b1, b2);
        if (hi - lo < std::max(p_.min_edge_length_px, 0.5 * std::min(b1 - a1, b2 - a2))) continue;
        b.run = {r0, r1};
        b.rad0 = 0.5 * w;
        b.axis0 = mid0;
        b.dir0 = Li.e;
        b.score = int(b.p1.size() + b.p2.size());
        b.centre = mid0 + 0.5 * (lo + hi) * Li.e;
        cands.push_back(std::move(b));
      }
    }
  }
  // A holder is a narrower rod coaxial with its object: its two edges form a band of their own,
  // which must not be taken for an object (it can outscore a partly hidden body).
  if (p_.holders_visible) {
    const double cos_coax = std::cos(2.0 * p_.parallel_tolerance_rad);
    std::vector<Band> kept;
    for (const Band& c : cands) {
      bool holder = false;
      for (const Band& b : cands) {
        if (&b == &c || !(c.rad0 < p_.holder_max_radius_rel * b.rad0)) continue;
        const Vector2d nb = detail::perp(b.dir0);
        holder = holder || (std::abs(c.dir0.dot(b.dir0)) > cos_coax &&
                            std::abs(nb.dot(c.axis0 - b.axis0)) < 0.3 * b.rad0);
      }
      if (!holder) kept.push_back(c);
    }
    cands.swap(kept);
  }
  std::sort(cands.begin(), cands.end(), [](const Band& x, const Band& y) { return x.score > y.score; });

  // Joint fit: one direction for both edges (orthographic: the edges are exactly parallel). The
  // edge points are collected again from all crossings near the two edges within the band's dark
  // run: a collinear edge of the other object may have claimed some of them in the RANSAC.
  auto fit_once = [&](Band& b) {
    Vector2d m1 = Vector2d::Zero(), m2 = Vector2d::Zero();
    for (int k : b.p1) m1 += E[k].x;
    for (int k : b.p2) m2 += E[k].x;
    m1 /= double(b.p1.size());
    m2 /= double(b.p2.size());
    Eigen::Matrix2d S = Eigen::Matrix2d::Zero();
    for (int k : b.p1) S += (E[k].x - m1) * (E[k].x - m1).transpose();
    for (int k : b.p2) S += (E[k].x - m2) * (E[k].x - m2).transpose();
    b.e = detail::principal_direction(S);
    b.n = detail::perp(b.e);
    if (b.n.dot(lines[b.li].n) < 0) b.n = -b.n;
    b.c1 = b.n.dot(m1);
    b.c2 = b.n.dot(m2);
    double ss = 0;
    for (int k : b.p1) ss += std::pow(b.n.dot(E[k].x) - b.c1, 2);
    for (int k : b.p2) ss += std::pow(b.n.dot(E[k].x) - b.c2, 2);
    b.rms = std::sqrt(ss / double(b.p1.size() + b.p2.size()));
  };
  auto joint_fit = [&](Band& b) {
    fit_once(b);
    const Line& Li = lines[b.li];
    std::vector<int> q1, q2;
    for (std::size_t k = 0; k < E.size(); ++k) {
      const double s = Li.e.dot(E[k].x - Li.m);
      if (s < b.run.first - 2 || s > b.run.second + 2) continue;
      const double nx = b.n.dot(E[k].x), ng = b.n.dot(E[k].g);
      if (std::abs(nx - b.c1) < tol && ng > cos_tol) q1.push_back(int(k));
      if (std::abs(nx - b.c2) < tol && -ng > cos_tol) q2.push_back(int(k));
    }
    if (q1.size() >= min_pts && q2.size() >= min_pts) {
      b.p1.swap(q1);
      b.p2.swap(q2);
      fit_once(b);
    }
    // Drop points beyond 3 RMS (cap ends, stray crossings) and refit once.
    const double cut = std::max(3.0 * b.rms, 0.3);
    auto keep = [&](std::vector<int>& v, double c) {
      std::vector<int> r;
      for (int k : v) {
        if (std::abs(b.n.dot(E[k].x) - c) < cut) r.push_back(k);
      }
      if (r.size() >= 2) v.swap(r);
    };
    keep(b.p1, b.c1);
    keep(b.p2, b.c2);
    // Stretches apart from the rest (past a gap > 4 px) that do not run along the edge (own
    // direction off by more than 2 · parallel_tolerance_rad, or under 5 points) are where another
    // outline merely crosses the edge line, e.g. the other body's edges where the tips touch:
    // kept, they would stretch the band over the other body. Pieces of the edge itself (beyond a
    // body crossing it) run along it and stay.
    auto contiguous = [&](std::vector<int>& v) {
      std::vector<std::pair<double, int>> o;
      for (int k : v) o.emplace_back(b.e.dot(E[k].x), k);
      std::sort(o.begin(), o.end());
      std::vector<std::pair<std::size_t, std::size_t>> runs;  // [first, last] indices into o
      for (std::size_t k = 0; k < o.size(); ++k) {
        if (k == 0 || o[k].first - o[k - 1].first > 4.0) runs.emplace_back(k, k);
        runs.back().second = k;
      }
      if (runs.size() < 2) return;
      std::size_t longest = 0;
      for (std::size_t q = 1; q < runs.size(); ++q) {
        auto ext = [&](std::size_t i) { return o[runs[i].second].first - o[runs[i].first].first; };
        if (ext(q) > ext(longest)) longest = q;
      }
      std::vector<int> r;
      const double cos_run = std::cos(2.0 * p_.parallel_tolerance_rad);
      for (std::size_t q = 0; q < runs.size(); ++q) {
        if (q != longest) {
          if (runs[q].second - runs[q].first + 1 < 5) continue;
          Eigen::Vector2d m = Eigen::Vector2d::Zero();
          for (std::size_t k = runs[q].first; k <= runs[q].second; ++k) m += E[o[k].second].x;
          m /= double(runs[q].second - runs[q].first + 1);
          Eigen::Matrix2d S = Eigen::Matrix2d::Zero();
          for (std::size_t k = runs[q].first; k <= runs[q].second; ++k) {
            S += (E[o[k].second].x - m) * (E[o[k].second].x - m).transpose();
          }
          if (!(std::abs(detail::principal_direction(S).dot(b.e)) > cos_run)) continue;
        }
        for (std::size_t k = runs[q].first; k <= runs[q].second; ++k) r.push_back(o[k].second);
      }
      if (r.size() >= 2) v.swap(r);
    };
    contiguous(b.p1);
    contiguous(b.p2);
    fit_once(b);
  };

  std::vector<Band> bands;
  auto inside = [&](const Band& b, const Vector2d& q) {
    if (std::abs(b.n.dot(q) - b.cmid()) > b.radius()) return false;
    double lo = 1e300, hi = -1e300;
    for (const auto* v : {&b.p1, &b.p2}) {
      for (int k : *v) {
        const double s = b.e.dot(E[k].x);
        lo = std::min(lo, s);
        hi = std::max(hi, s);
      }
    }
    const double s = b.e.dot(q);
    return s >= lo && s <= hi;
  };
  for (Band& c : cands) {
    if (bands.size() == 2) break;
    bool clash = false;
    for (const Band& b : bands) {  // same edge line and the same stretch of it
      const bool shared = c.li == b.li || c.li == b.lj || c.lj == b.li || c.lj == b.lj;
      const bool same_frame = c.li == b.li;  // runs are measured along li
      clash = clash || (shared && (!same_frame || (c.run.first <= b.run.second &&
                                                   b.run.first <= c.run.second)));
    }
    if (clash) continue;
    joint_fit(c);
    for (const Band& b : bands) clash = clash || inside(b, c.centre) || inside(c, b.centre);
    if (clash) continue;
    bands.push_back(c);
  }

  // --- Held ends: with holders in view, the end of a band that is followed by background along
  // its axis is the free end (a held end always has its holder, or the other body, beyond it).
  // Probed on the axis and ±0.2 r beside it, 1.15 r to 1.65 r beyond the last edge points (past
  // any end-face outline); "background" is a flattened level above 1 − 0.15 · contrast.
  if (p_.holders_visible) {
    const double bright = 1.0 - 0.15 * (1.0 - body);
    for (Band& b : bands) {
      const double r = b.radius(), cm = b.cmid();
      const Vector2d m0 = b.centre - (b.n.dot(b.centre) - cm) * b.n;
      double tlo = 1e300, thi = -1e300;
      for (const auto* v : {&b.p1, &b.p2}) {
        for (int k : *v) {
          const double t = b.e.dot(E[k].x - m0);
          tlo = std::min(tlo, t);
          thi = std::max(thi, t);
        }
      }
      // 1: background beyond this end, 0: not, −1: cannot tell (out of the image, or mixed).
      auto beyond = [&](double t_end, double out) {
        int in = 0, lit = 0, total = 0;
        for (int j = 0; j < 6; ++j) {
          for (double nn : {-0.2, 0.0, 0.2}) {
            ++total;
            const Vector2d q = m0 + (t_end + out * (1.15 + 0.1 * j) * r + out * 2.0) * b.e + nn * r * b.n;
            const int x = int(std::lround(q.x())), y = int(std::lround(q.y()));
            if (x < 0 || y < 0 || x >= W || y >= H) continue;
            ++in;
            lit += N.at<float>(y, x) > bright;
          }
        }
        if (3 * in < 2 * total) return -1;
        if (5 * lit >= 4 * in) return 1;
        if (5 * lit <= in) return 0;
        return -1;
      };
      const int lo = beyond(tlo, -1.0), hi = beyond(thi, 1.0);
      if (lo == 1 && hi != 1) b.dsign = 1;        // free end at the low end: d = +e
      else if (hi == 1 && lo != 1) b.dsign = -1;  // free end at the high end: d = −e
    }
  }

  // --- End face of a band, for object o and one orientation of d (+e or −e) -------------------
  auto measure = [&](const Band& b, int o, double sign) {
    ObjectFeatures f;
    const Vector2d d = sign * b.e;
    const double r = b.radius(), cm = b.cmid();
    f.radius_px = r;
    f.alpha_rad = std::atan2(d.y(), d.x());
    if (f.alpha_rad == -std::numbers::pi) f.alpha_rad = std::numbers::pi;
    f.edge_rms_px = b.rms;
    f.edge_points = int(b.p1.size() + b.p2.size());
    const Vector2d m0 = b.centre - (b.n.dot(b.centre) - cm) * b.n;  // on the axis
    auto tcoord = [&](const Vector2d& x) { return d.dot(x - m0); };
    auto ncoord = [&](const Vector2d& x) { return b.n.dot(x) - cm; };
    double t1 = 1e300, t2 = 1e300, t1max = -1e300, t2max = -1e300;
    for (int k : b.p1) {
      t1 = std::min(t1, tcoord(E[k].x));
      t1max = std::max(t1max, tcoord(E[k].x));
    }
    for (int k : b.p2) {
      t2 = std::min(t2, tcoord(E[k].x));
      t2max = std::max(t2max, tcoord(E[k].x));
    }
    const double t_ref = 0.5 * (std::max(t1, t2) + std::min(t1max, t2max));
    // Held end (with holders in view): the far disc's outline beside the holder (0.6 r < |n| <
    // 0.9 r, outward gradient along +d) is the half-ellipse t = t0 + b·sqrt(1 − (n/r)²); its t0
    // is the far disc's centre. A rigid body: where the end face is hidden, the far end and the
    // known length still place it (VisualCortexTeacher does, with d from both views).
    if (p_.holders_visible && (b.dsign == 0 || std::abs(double(b.dsign) - sign) < 0.5)) {
      const double t_far = std::max(t1max, t2max), slack = 2.0 * tol;
      std::vector<Eigen::Vector2d> tg;
      int neg = 0, pos = 0;
      for (const EdgePoint& q : E) {
        const double t = tcoord(q.x), n = ncoord(q.x);
        if (t < t_far - slack || t > t_far + 1.05 * r + slack) continue;
        if (std::abs(n) < 0.6 * r || std::abs(n) > 0.9 * r || d.dot(q.g) < 0.3) continue;
        tg.emplace_back(t, std::sqrt(std::max(0.0, 1.0 - (n / r) * (n / r))));
        (n < 0 ? neg : pos) += 1;
      }
      double t0f = 0, bf = 0, rmsf = 1e300;
      std::vector<char> use(tg.size(), 1);
      bool ok = neg >= 4 && pos >= 4;
      for (int round = 0; ok && round < 2; ++round) {
        Eigen::Matrix2d AtA = Eigen::Matrix2d::Zero();
        Eigen::Vector2d Aty = Eigen::Vector2d::Zero();
        int n = 0;
        for (std::size_t k = 0; k < tg.size(); ++k) {
          if (!use[k]) continue;
          const Eigen::Vector2d a(1.0, tg[k].y());
          AtA += a * a.transpose();
          Aty += a * tg[k].x();
          ++n;
        }
        if (n < 8 || std::abs(AtA.determinant()) < 1e-9) {
          ok = false;
          break;
        }
        const Eigen::Vector2d sol = AtA.ldlt().solve(Aty);
        t0f = sol[0];
        bf = sol[1];
        double ss = 0;
        for (std::size_t k = 0; k < tg.size(); ++k) {
          if (use[k]) ss += std::pow(tg[k].x() - t0f - bf * tg[k].y(), 2);
        }
        rmsf = std::sqrt(ss / n);
        const double cut = std::max(3.0 * rmsf, 0.5);
        for (std::size_t k = 0; k < tg.size(); ++k) {
          use[k] = std::abs(tg[k].x() - t0f - bf * tg[k].y()) < cut;
        }
      }
      // Both long edges run up to it (else the far end is hidden and the edges stop early).
      auto edges_reach = [&](double t_end) {
        const double lo = t_end - 0.4 * r - 2.0, hi = t_end - 0.05 * r - 1.0;
        for (const auto* v : {&b.p1, &b.p2}) {
          int n = 0;
          for (int k : *v) {
            const double t = tcoord(E[k].x);
            n += t >= lo && t <= hi;
          }
          if (n < 0.5 * (hi - lo)) return false;
        }
        return true;
      };
      if (ok && bf > -std::max(2.0, 0.05 * r) && bf < 1.05 * r + 2.0 &&
          rmsf <= std::max(p_.max_cap_rms_px, p_.max_cap_rms_rel * r) && edges_reach(t0f)) {
        double tbar = 0, gbar = 0;
        int n = 0;
        for (std::size_t k = 0; k < tg.size(); ++k) {
          if (!use[k]) continue;
          tbar += tg[k].x();
          gbar += tg[k].y();
          ++n;
        }
        f.held_uv = m0 + t0f * d;
        f.held_mean_uv = m0 + (tbar / n) * d;
        f.held_mean_g = gbar / n;
        f.held_found = true;
      }
    }
    f.uv = m0 + std::min(t1, t2) * d;  // provisional: where the edges start
    // Apex: the boundary point on the axis nearest the body, on the end-face side.
    double t_apex = -1e300;
    for (const EdgePoint& q : E) {
      const double t = tcoord(q.x);
      if (t < t_ref && std::abs(ncoord(q.x)) < 0.3 * r) t_apex = std::max(t_apex, t);
    }
    if (t_apex == -1e300) {
      f.reason = "end face not found (out of view?)";
      return f;
    }
    // Outline points of the end: within the strip |n| < 0.85 r, in the t window [tlo, thi].
    struct Cap {
      std::vector<Eigen::Vector2d> tg;  // (t, g = sqrt(1 − (n/r)²))
      double nmin = 1e300, nmax = -1e300;
    };
    auto collect = [&](const std::vector<EdgePoint>& pts, double tlo, double thi) {
      Cap c;
      for (const EdgePoint& q : pts) {
        const double t = tcoord(q.x), n = ncoord(q.x);
        if (t >= t_ref || t < tlo || t > thi || std::abs(n) >= 0.85 * r) continue;
        if (-d.dot(q.g) < -0.2) continue;  // gradient into the body: not this end's outline
        c.tg.emplace_back(t, std::sqrt(std::max(0.0, 1.0 - (n / r) * (n / r))));
        c.nmin = std::min(c.nmin, n);
        c.nmax = std::max(c.nmax, n);
      }
      return c;
    };
    // Linear least squares for t = t0 − b·g, one refit without points beyond 3 RMS.
    double t0 = 0, bb = 0, rms = 0;
    auto fit = [&](const Cap& c) {
      std::vector<char> use(c.tg.size(), 1);
      for (int round = 0; round < 2; ++round) {
        Eigen::Matrix2d AtA = Eigen::Matrix2d::Zero();
        Eigen::Vector2d Aty = Eigen::Vector2d::Zero();
        int n = 0;
        for (std::size_t k = 0; k < c.tg.size(); ++k) {
          if (!use[k]) continue;
          const Eigen::Vector2d a(1.0, -c.tg[k].y());
          AtA += a * a.transpose();
          Aty += a * c.tg[k].x();
          ++n;
        }
        if (n < 8 || std::abs(AtA.determinant()) < 1e-9) return false;
        const Eigen::Vector2d sol = AtA.ldlt().solve(Aty);
        t0 = sol[0];
        bb = sol[1];
        double ss = 0;
        for (std::size_t k = 0; k < c.tg.size(); ++k) {
          if (use[k]) ss += std::pow(c.tg[k].x() - t0 + bb * c.tg[k].y(), 2);
        }
        rms = std::sqrt(ss / n);
        const double cut = std::max(3.0 * rms, 0.5);
        for (std::size_t k = 0; k < c.tg.size(); ++k) {
          use[k] = std::abs(c.tg[k].x() - t0 + bb * c.tg[k].y()) < cut;
        }
      }
      return true;
    };
    const double slack = 2.0 * tol;
    Cap cap = collect(E, t_apex - slack, t_apex + 1.05 * r + slack);
    if (!fit(cap)) {
      f.reason = "end face: too few outline points";
      return f;
    }
    // A visible end face may have its own grey (its outline then lies at the 50 % level between
    // background and face, not body): re-extract the outline at the level read inside the face.
    if (bb > 4.0) {
      const Vector2d c = m0 + t0 * d;
      const int rad = int(std::clamp(0.25 * std::min(bb, r), 1.0, 8.0));
      const cv::Rect win = cv::Rect(int(std::lround(c.x())) - rad, int(std::lround(c.y())) - rad,
                                    2 * rad + 1, 2 * rad + 1) & cv::Rect(0, 0, W, H);
      if (win.area() > 0) {
        const double face = cv::mean(N(win))[0];
        const double thr_face = 1.0 - p_.threshold_level * (1.0 - face);
        if (face < 1.0 - p_.min_contrast && std::abs(thr_face - thr) > 0.005) {
          // Region of the end: the axis from the apex to t0, widened by the radius.
          double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300;
          for (double tt : {t0 - bb - 4 * slack, t0 + slack}) {
            for (double nn : {-r, r}) {
              const Vector2d q = m0 + tt * d + (cm + nn - b.n.dot(m0)) * b.n;
              x0 = std::min(x0, q.x());
              y0 = std::min(y0, q.y());
              x1 = std::max(x1, q.x());
              y1 = std::max(y1, q.y());
            }
          }
          const cv::Rect roi = cv::Rect(cv::Point(int(std::floor(x0)) - 2, int(std::floor(y0)) - 2),
                                        cv::Point(int(std::ceil(x1)) + 3, int(std::ceil(y1)) + 3)) &
                               cv::Rect(0, 0, W, H);
          const std::vector<EdgePoint> local = crossings(N, thr_face, roi);
          Cap c2 = collect(local, t0 - bb - 2 * slack, t0 + slack);
          const double t0_old = t0, bb_old = bb, rms_old = rms;
          if (fit(c2)) {
            cap = std::move(c2);
          } else {
            t0 = t0_old;
            bb = bb_old;
            rms = rms_old;
          }
        }
      }
    }
    f.uv = m0 + t0 * d;
    f.cap_rms_px = rms;
    const double start_tol = p_.edge_start_tolerance_px + p_.edge_start_tolerance_rel * r;
    // Both edges must be seen right behind the end face: over the first 0.4 radius of the body
    // each edge pixel gives at least one crossing, so a hidden stretch shows as a shortfall (a
    // few stray crossings of another outline near the extended line do not make up for it).
    auto edges_reach_end = [&](double t_end) {
      const double lo = t_end + 0.05 * r + 1.0, hi = t_end + 0.4 * r + 2.0;
      for (const auto* v : {&b.p1, &b.p2}) {
        int n = 0;
        for (int k : *v) {
          const double t = tcoord(E[k].x);
          n += t >= lo && t <= hi;
        }
        if (n < 0.5 * (hi - lo)) return false;
      }
      return true;
    };
    const double length = std::max(t1max, t2max) - t0;
    const double r_exp = p_.expected_radius_px[o], l_max = p_.max_length_px[o];
    if (cap.nmin > -0.4 * r || cap.nmax < 0.4 * r) {
      f.reason = "end face outline incomplete (cut by the image border or hidden)";
    } else if (bb < -std::max(2.0, 0.05 * r) || bb > 1.05 * r + 2.0) {
      f.reason = "end face outline is not a half-ellipse of the edge radius";
    } else if (rms > std::max(p_.max_cap_rms_px, p_.max_cap_rms_rel * r)) {
      f.reason = "end face fit residual " + num(rms) + " px too large (hidden or merged outline?)";
    } else if (t1 - t0 > start_tol || t2 - t0 > start_tol || !edges_reach_end(t0)) {
      f.reason = "a long edge stops short of the end face (end hidden by the other silhouette?)";
    } else if (b.rms > p_.max_edge_rms_px) {
      f.reason = "long edges residual " + num(b.rms) + " px too large";
    } else if (r_exp > 0 && std::abs(r - r_exp) > p_.radius_tolerance * r_exp) {
      f.reason = "radius " + num(r) + " px differs from the expected " + num(r_exp) +
                 " px (merged with the other silhouette?)";
    } else if (l_max > 0 && length > l_max) {
      f.reason = "body " + num(length) + " px longer than max_length_px " + num(l_max) +
                 " (merged with the other silhouette?)";
    } else {
      f.reliable = true;
    }
    return f;
  };

  // --- Identity (a, b) and direction ------------------------------------------------------------
  auto by_prior = [&](const Band& b, int o) {
    const Vector2d pr(std::cos(p_.prior_alpha_rad[o]), std::sin(p_.prior_alpha_rad[o]));
    if (b.dsign != 0) return measure(b, o, double(b.dsign));
    return measure(b, o, pr.dot(b.e) >= 0 ? 1.0 : -1.0);
  };
  auto prior_dir = [&](int o) {
    return Vector2d(std::cos(p_.prior_alpha_rad[o]), std::sin(p_.prior_alpha_rad[o]));
  };
  // Identity from the held ends: each band whose free end is known points its d the way of a's
  // or b's prior; decided when one assignment agrees clearly better (by > 0.5 in the sum of
  // cosines; priors opposite by default, so one known band suffices).
  auto by_holders = [&](std::array<int, 2>& w) {
    if (!p_.holders_visible) return false;
    auto agree = [&](int k, int o) {
      return bands[k].dsign == 0 ? 0.0 : (double(bands[k].dsign) * bands[k].e).dot(prior_dir(o));
    };
    if (bands.size() == 2) {
      const double s01 = agree(0, 0) + agree(1, 1), s10 = agree(0, 1) + agree(1, 0);
      if (std::abs(s01 - s10) <= 0.5) return false;
      w = s01 > s10 ? std::array<int, 2>{0, 1} : std::array<int, 2>{1, 0};
      return true;
    }
    if (bands.size() == 1 && bands[0].dsign != 0) {
      const double s0 = agree(0, 0), s1 = agree(0, 1);
      if (std::abs(s0 - s1) <= 0.5) return false;
      w = s0 > s1 ? std::array<int, 2>{0, -1} : std::array<int, 2>{-1, 0};
      return true;
    }
    return false;
  };
  const bool hint = previous && (previous->object[0].reliable || previous->object[1].reliable);
  auto by_hint = [&](const Band& b, int o, double& cost) {
    const ObjectFeatures& pv = previous->object[o];
    if (!pv.reliable) {
      cost = 0;
      return by_prior(b, o);
    }
    // Direction from the previous α (the two choices differ by π); the match cost mainly from the
    // band's geometry, as the new end face may be hidden now: distance of the previous end face
    // from the band's axis and beyond its ends, in radii, plus the turn of the axis.
    const Vector2d dp(std::cos(pv.alpha_rad), std::sin(pv.alpha_rad));
    const double sign = b.dsign != 0 ? double(b.dsign) : dp.dot(b.e) >= 0 ? 1.0 : -1.0;
    const Vector2d d = sign * b.e;
    const double r = std::max(b.radius(), 1.0);
    double tmin = 1e300, tmax = -1e300;
    for (const auto* v : {&b.p1, &b.p2}) {
      for (int k : *v) {
        const double t = d.dot(E[k].x - b.centre);
        tmin = std::min(tmin, t);
        tmax = std::max(tmax, t);
      }
    }
    const double t = d.dot(pv.uv - b.centre);
    const double across = std::abs(b.n.dot(pv.uv) - b.cmid());
    const double beyond = std::max({0.0, tmin - r - t, t - tmax});
    ObjectFeatures f = measure(b, o, sign);
    // Plus the distance of the new end face where it was measured reliably (capped): it tells
    // apart nearly collinear bodies; a hidden end face says nothing.
    cost = (across + beyond) / r + 4.0 * (1.0 - d.dot(dp)) +
           (f.reliable ? std::min((f.uv - pv.uv).norm() / r, 4.0) : 0.0);
    return f;
  };
  std::array<int, 2> who = {-1, -1};  // band of object a, b
  bool ambiguous = false;
  if (by_holders(who)) {
    // decided by the held ends (over a hint too: tracking can carry a swap along, holders cannot)
  } else if (bands.size() == 2) {
    if (hint) {
      double c00, c11, c01, c10;
      by_hint(bands[0], 0, c00);
      by_hint(bands[1], 1, c11);
      by_hint(bands[0], 1, c01);
      by_hint(bands[1], 0, c10);
      who = c00 + c11 <= c01 + c10 ? std::array<int, 2>{0, 1} : std::array<int, 2>{1, 0};
    } else {
      // A silhouette looks the same from both ends, so without a hint the identities rest on the
      // set-up: the holders sit on the sides given by prior_alpha_rad, and the free ends face
      // each other. Of the two assignments, exactly one can put a's free end before b's along
      // h = (prior direction of b − that of a); if neither does (the ends passed each other in
      // this view, at different depths), either assignment fits and both are flagged.
      const Vector2d pa(std::cos(p_.prior_alpha_rad[0]), std::sin(p_.prior_alpha_rad[0]));
      const Vector2d pb(std::cos(p_.prior_alpha_rad[1]), std::sin(p_.prior_alpha_rad[1]));
      const Vector2d h = (pb - pa).norm() > 1e-6 ? Vector2d((pb - pa).normalized()) : Vector2d::UnitX();
      auto free_end = [&](const Band& b, const Vector2d& prior) {
        const Vector2d d = prior.dot(b.e) >= 0 ? b.e : Vector2d(-b.e);
        double tmin = 1e300;
        Vector2d q = b.centre;
        for (const auto* v : {&b.p1, &b.p2}) {
          for (int k : *v) {
            const double t = d.dot(E[k].x - b.centre);
            if (t < tmin) {
              tmin = t;
              q = E[k].x;
            }
          }
        }
        return q;
      };
      const double g01 = (free_end(bands[1], pb) - free_end(bands[0], pa)).dot(h);
      const double g10 = (free_end(bands[0], pb) - free_end(bands[1], pa)).dot(h);
      who = g01 >= g10 ? std::array<int, 2>{0, 1} : std::array<int, 2>{1, 0};
      ambiguous = std::max(g01, g10) <= p_.identity_margin_px;
    }
  } else if (bands.size() == 1) {
    // One body alone: nothing in the frame says which it is. Without a hint it is placed by the
    // side of the image it lies on, and flagged.
    int o = bands[0].centre.x() <= 0.5 * (W - 1) ? 0 : 1;
    ambiguous = !hint;
    if (hint) {
      double c0, c1;
      by_hint(bands[0], 0, c0);
      by_hint(bands[0], 1, c1);
      if (previous->object[0].reliable && previous->object[1].reliable) o = c0 <= c1 ? 0 : 1;
      else o = previous->object[0].reliable ? (c0 < 2.0 ? 0 : 1) : (c1 < 2.0 ? 1 : 0);
    }
    who[o] = 0;
  }
  auto fill = [&](std::array<ObjectFeatures, 2>& dst, const std::array<int, 2>& w) {
    for (int o = 0; o < 2; ++o) {
      if (w[o] < 0) {
        dst[o] = ObjectFeatures{};
        dst[o].reason = "not found: no pair of parallel long edges with the body between";
        continue;
      }
      double c;
      dst[o] = hint ? by_hint(bands[w[o]], o, c) : by_prior(bands[w[o]], o);
      if (ambiguous && dst[o].reliable) {  // passed its own checks; only the identity is open
        dst[o].reliable = false;
        dst[o].reason = kAmbiguous;
      }
    }
  };
  fill(out.object, who);
  if (ambiguous) {
    out.identity_ambiguous = true;
    fill(out.swapped, {who[1], who[0]});
  }
  return out;
}

int resolve_identities(Features& cam1, Features& cam2, const VerticalCalibration& cal) {
  if (!cam1.identity_ambiguous && !cam2.identity_ambiguous) return 0;
  for (int i = 0; i < 2; ++i) {
    if (!(cal.px_per_um[i] > 0) || !std::isfinite(cal.px_per_um[i]) || !std::isfinite(cal.v0_px[i])) {
      throw std::invalid_argument("VerticalCalibration of camera " + std::to_string(i + 1) +
                                  ": px_per_um must be > 0 and finite, v0_px finite; got " +
                                  num(cal.px_per_um[i]) + ", " + num(cal.v0_px[i]));
    }
  }
  if (!(cal.max_mismatch_um > 0) || !(cal.min_margin_um >= 0)) {
    throw std::invalid_argument("VerticalCalibration: max_mismatch_um must be > 0 and min_margin_um >= 0, got " +
                                num(cal.max_mismatch_um) + ", " + num(cal.min_margin_um));
  }
  std::array<Features*, 2> f = {&cam1, &cam2};
  auto usable = [](const ObjectFeatures& o) { return o.reliable || o.reason == kAmbiguous; };
  // Options per view: as given, or swapped where the view is ambiguous.
  struct Combo {
    int s1, s2;
    double cost;
    int n;
  };
  std::vector<Combo> combos;
  for (int s1 = 0; s1 < (cam1.identity_ambiguous ? 2 : 1); ++s1) {
    for (int s2 = 0; s2 < (cam2.identity_ambiguous ? 2 : 1); ++s2) {
      const auto& o1 = s1 ? cam1.swapped : cam1.object;
      const auto& o2 = s2 ? cam2.swapped : cam2.object;
      Combo c{s1, s2, 0.0, 0};
      for (int o = 0; o < 2; ++o) {
        if (!usable(o1[o]) || !usable(o2[o])) continue;
        const double z1 = (cal.v0_px[0] - o1[o].uv.y()) / cal.px_per_um[0];
        const double z2 = (cal.v0_px[1] - o2[o].uv.y()) / cal.px_per_um[1];
        c.cost = std::max(c.cost, std::abs(z1 - z2));
        ++c.n;
      }
      if (c.n > 0) combos.push_back(c);
    }
  }
  if (combos.empty()) return 0;
  std::sort(combos.begin(), combos.end(), [](const Combo& x, const Combo& y) {
    return x.n != y.n ? x.n > y.n : x.cost < y.cost;
  });
  const Combo& best = combos[0];
  if (best.cost > cal.max_mismatch_um) return 0;
  for (std::size_t k = 1; k < combos.size(); ++k) {
    if (combos[k].n == best.n && combos[k].cost - best.cost < cal.min_margin_um) return 0;
  }
  int resolved = 0;
  const std::array<int, 2> pick = {best.s1, best.s2};
  for (int i = 0; i < 2; ++i) {
    if (!f[i]->identity_ambiguous) continue;
    if (pick[i]) std::swap(f[i]->object, f[i]->swapped);
    for (auto& o : f[i]->object) {
      if (o.reason == kAmbiguous) {
        o.reliable = true;
        o.reason.clear();
      }
    }
    f[i]->identity_ambiguous = false;
    ++resolved;
  }
  return resolved;
}

}  // namespace neuroservo::vision
