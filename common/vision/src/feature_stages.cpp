// The steps of FeatureExtractor::extract (see detail/feature_stages.hpp). Every floating-point
// operation is in the order it had inside the one-function extract: results are bit-identical.
#include "neuroservo/vision/detail/feature_stages.hpp"

#include <opencv2/imgproc.hpp>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>
#include <sstream>

namespace neuroservo::vision::detail {

using Eigen::Vector2d;

std::string num(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

Eigen::Vector2d principal_direction(const Eigen::Matrix2d& S) {
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(S);
  return es.eigenvectors().col(1);  // largest eigenvalue: the line direction
}

Eigen::Vector2d perp(const Eigen::Vector2d& v) { return Eigen::Vector2d(-v.y(), v.x()); }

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

Tolerances tolerances(const Params& p) {
  return {p.line_inlier_px, std::cos(p.normal_tolerance_rad),
          std::size_t(std::max(8.0, 0.5 * p.min_edge_length_px))};
}

// === Step 1: background flattening =============================================================

namespace {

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

}  // namespace

cv::Mat flatten(const cv::Mat& frame, const Params& p) {
  const cv::Mat bg = fit_background(frame, p.background_degree, p.background_cells);
  cv::Mat f;
  frame.convertTo(f, CV_32F);
  if (p.smooth_sigma_px > 0) {
    cv::GaussianBlur(f, f, cv::Size(0, 0), p.smooth_sigma_px, p.smooth_sigma_px, cv::BORDER_REPLICATE);
  }
  cv::divide(f, bg, f);
  return f;
}

// === Step 2: body level and edge level =========================================================

std::optional<Levels> find_levels(const cv::Mat& flat, const Params& p) {
  const int W = flat.cols, H = flat.rows;
  std::vector<float> dark;
  for (int y = 0; y < H; y += 2) {
    const float* r = flat.ptr<float>(y);
    for (int x = 0; x < W; x += 2) {
      if (r[x] < 1.0 - p.min_contrast) dark.push_back(r[x]);
    }
  }
  if (dark.size() < 16) return std::nullopt;
  std::nth_element(dark.begin(), dark.begin() + dark.size() / 2, dark.end());
  Levels lv;
  lv.body = dark[dark.size() / 2];
  lv.edge = 1.0 - p.threshold_level * (1.0 - lv.body);
  return lv;
}

// === Step 3: sub-pixel crossings of the edge level =============================================

std::vector<EdgePoint> edge_points(const cv::Mat& N, double thr, const cv::Rect& roi) {
  std::vector<EdgePoint> E;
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

// === Step 4: sequential RANSAC for straight edges ==============================================

namespace {

/// The best line hypothesis of one RANSAC round: normal n (towards the bright side), n·x = c.
struct Hypothesis {
  int votes = 0;
  Vector2d n = Vector2d::Zero();
  double c = 0;
};

/// Hypotheses through two pool points whose gradients agree with the normal, scored on a
/// subsample of the pool (point within tolerance and gradient agreeing).
Hypothesis best_hypothesis(const std::vector<EdgePoint>& E, const std::vector<int>& pool,
                           std::mt19937_64& gen, const Params& p, const Tolerances& t) {
  constexpr std::size_t kScoreSample = 4000;  // hypotheses are scored on a subsample of the pool
  std::vector<int> sample = pool;
  if (sample.size() > kScoreSample) {
    std::shuffle(sample.begin(), sample.end(), gen);
    sample.resize(kScoreSample);
  }
  std::uniform_int_distribution<std::size_t> pick(0, pool.size() - 1);
  Hypothesis best;
  for (int it = 0; it < p.ransac_iterations; ++it) {
    const EdgePoint& A = E[pool[pick(gen)]];
    const EdgePoint& B = E[pool[pick(gen)]];
    const Vector2d dv = B.x - A.x;
    if (dv.norm() < 0.25 * p.min_edge_length_px) continue;
    Vector2d n = perp(dv).normalized();
    if (n.dot(A.g) < 0) n = -n;
    if (n.dot(A.g) < t.cos_normal || n.dot(B.g) < t.cos_normal) continue;
    const double c = n.dot(A.x);
    int cnt = 0;
    for (int i : sample) cnt += std::abs(n.dot(E[i].x) - c) < t.inlier_px && n.dot(E[i].g) > t.cos_normal;
    if (cnt > best.votes) {
      best.votes = cnt;
      best.n = n;
      best.c = c;
    }
  }
  return best;
}

/// The hypothesis refined: all pool inliers, least-squares refit, three rounds.
Line refine(const std::vector<EdgePoint>& E, const std::vector<int>& pool, const Hypothesis& h,
            const Tolerances& t) {
  Line L;
  L.n = h.n;
  L.c = h.c;
  for (int round = 0; round < 3; ++round) {
    L.pts.clear();
    for (int i : pool) {
      if (std::abs(L.n.dot(E[i].x) - L.c) < t.inlier_px && L.n.dot(E[i].g) > t.cos_normal) {
        L.pts.push_back(i);
      }
    }
    if (!fit_line(E, L)) break;
  }
  return L;
}

/// Smallest and largest position of the line's points along it.
std::pair<double, double> extent(const std::vector<EdgePoint>& E, const Line& L) {
  double smin = 1e300, smax = -1e300;
  for (int i : L.pts) {
    const double s = L.e.dot(E[i].x - L.m);
    smin = std::min(smin, s);
    smax = std::max(smax, s);
  }
  return {smin, smax};
}

/// L's points in order along it, cut where consecutive points are more than 4 px apart.
std::vector<Line> cut_at_gaps(const std::vector<EdgePoint>& E, const Line& L) {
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
  return pieces;
}

/// Where a piece of at least 40 points (in order along the line) fits two lines, split there,
/// far better than one (mean scatter > 0.15 px², two-line scatter < 1/4): the index of its first
/// point of the second line, or 0 for no cut.
std::size_t kink(const std::vector<EdgePoint>& E, const Line& q) {
  const std::size_t n = q.pts.size();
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
  return at > 0 && all / double(n) > 0.15 && best < 0.25 * all ? at : 0;
}

/// Edges that touch end to end leave no gap: a piece whose points fit two lines (split at one
/// place along it) far better than one is cut there (kept apart unless collinear).
std::vector<Line> cut_at_kinks(const std::vector<EdgePoint>& E, const std::vector<Line>& pieces) {
  std::vector<Line> cut;
  std::vector<Line> todo = pieces;
  while (!todo.empty()) {
    Line q = std::move(todo.back());
    todo.pop_back();
    const std::size_t at = q.pts.size() < 40 ? 0 : kink(E, q);
    if (at > 0) {
      Line l, r;
      l.pts.assign(q.pts.begin(), q.pts.begin() + long(at));
      r.pts.assign(q.pts.begin() + long(at), q.pts.end());
      todo.push_back(std::move(l));
      todo.push_back(std::move(r));
    } else {
      cut.push_back(std::move(q));
    }
  }
  return cut;
}

/// Pieces fitted on their own and joined again where collinear, largest first; stragglers (under
/// 8 points) join the group they lie on, if any.
std::vector<Line> join_collinear(const std::vector<EdgePoint>& E, std::vector<Line> pieces,
                                 const Params& p, const Tolerances& t) {
  std::vector<Line> groups;
  std::vector<Line> fitted, small;
  for (Line& q : pieces) {
    if (q.pts.size() >= 8 && fit_line(E, q)) fitted.push_back(std::move(q));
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
      if (!(g.n.dot(q.n) > std::cos(2.0 * p.parallel_tolerance_rad))) continue;
      std::vector<double> dist;
      for (int i : q.pts) dist.push_back(std::abs(g.n.dot(E[i].x) - g.c));
      std::nth_element(dist.begin(), dist.begin() + dist.size() / 2, dist.end());
      if (!(dist[dist.size() / 2] < 0.5)) continue;
      Line j = g;
      j.pts.insert(j.pts.end(), q.pts.begin(), q.pts.end());
      fit_line(E, j);
      g = std::move(j);
      joined = true;
      break;
    }
    if (!joined) groups.push_back(std::move(q));
  }
  for (const Line& q : small) {  // stragglers join the group they lie on, if any
    for (Line& g : groups) {
      bool fits = true;
      for (int i : q.pts) fits = fits && std::abs(g.n.dot(E[i].x) - g.c) < t.inlier_px;
      if (!fits) continue;
      g.pts.insert(g.pts.end(), q.pts.begin(), q.pts.end());
      fit_line(E, g);
      break;
    }
  }
  return groups;
}

/// Each group (largest first) takes all its inliers from the pool, no point twice, refitted
/// twice: a piece may be a short part of an edge whose other parts the compromise line missed.
void claim_inliers(const std::vector<EdgePoint>& E, const std::vector<int>& pool,
                   std::vector<Line>& groups, const Tolerances& t) {
  std::vector<char> taken(E.size(), 0);
  for (Line& g : groups) {
    for (int round = 0; round < 2; ++round) {
      std::vector<int> mine;
      for (int i : pool) {
        if (!taken[i] && std::abs(g.n.dot(E[i].x) - g.c) < t.inlier_px && g.n.dot(E[i].g) > t.cos_normal) {
          mine.push_back(i);
        }
      }
      if (mine.size() < 2) break;
      Line h = g;
      h.pts = std::move(mine);
      if (!fit_line(E, h)) break;
      g = std::move(h);
    }
    for (int i : g.pts) taken[i] = 1;
  }
}

/// The pool without the points near (2 tolerances) the RANSAC line or any of its groups.
std::vector<int> remaining(const std::vector<EdgePoint>& E, const std::vector<int>& pool,
                           const Line& L, const std::vector<Line>& groups, const Tolerances& t) {
  const double tol = t.inlier_px, cos_tol = t.cos_normal;
  std::vector<int> rest;
  rest.reserve(pool.size());
  for (int i : pool) {
    bool near = std::abs(L.n.dot(E[i].x) - L.c) < 2 * tol && L.n.dot(E[i].g) > cos_tol;
    for (const Line& g : groups) {
      near = near || (std::abs(g.n.dot(E[i].x) - g.c) < 2 * tol && g.n.dot(E[i].g) > cos_tol);
    }
    if (!near) rest.push_back(i);
  }
  return rest;
}

}  // namespace

std::vector<Line> find_lines(const std::vector<EdgePoint>& E, const Params& p) {
  const Tolerances t = tolerances(p);
  std::mt19937_64 gen(p.seed);
  std::vector<int> pool(E.size());
  for (std::size_t i = 0; i < E.size(); ++i) pool[i] = int(i);
  std::vector<Line> lines;
  int failures = 0;
  while (int(lines.size()) < p.max_lines && failures < 3 && pool.size() >= t.min_pts) {
    const Hypothesis h = best_hypothesis(E, pool, gen, p, t);
    if (h.votes < 2) {
      ++failures;
      continue;
    }
    const Line L = refine(E, pool, h, t);
    const auto [smin, smax] = extent(E, L);
    if (L.pts.size() < t.min_pts || smax - smin < p.min_edge_length_px) {
      ++failures;
      continue;
    }
    failures = 0;
    // Two nearly collinear edges (e.g. the top edges of two bodies on one line, a few px apart)
    // can win one compromise line that fits neither. So the inliers are cut into contiguous
    // pieces (gaps > 4 px), each piece is fitted on its own, and pieces are joined again only where
    // they are collinear (all points within 0.6 · tol of the joined line): the visible pieces of
    // one edge interrupted by the other body stay one line.
    std::vector<Line> groups = join_collinear(E, cut_at_kinks(E, cut_at_gaps(E, L)), p, t);
    std::sort(groups.begin(), groups.end(),
              [](const Line& x, const Line& y) { return x.pts.size() > y.pts.size(); });
    claim_inliers(E, pool, groups, t);
    pool = remaining(E, pool, L, groups, t);
    for (Line& g : groups) {
      const auto [gmin, gmax] = extent(E, g);
      if (g.pts.size() < t.min_pts || gmax - gmin < p.min_edge_length_px) continue;
      if (int(lines.size()) >= p.max_lines) break;
      g.length = gmax - gmin;
      lines.push_back(std::move(g));
    }
  }
  return lines;
}

EdgeLine edge_line(const Line& l) { return {l.m, l.e, l.n, int(l.pts.size()), l.length}; }

// === Step 5: pairs of edges, the objects =======================================================

namespace {

/// Two opposite lines taken as the edges of one body, with their points' positions along li.
struct EdgePair {
  int i, j;
  double w;              // distance between the lines
  Vector2d mid0;         // li's mean point moved onto the mid-line
  std::vector<double> si, sj;  // positions of li's and lj's points along li
  double lo_all, hi_all;       // their range
};

/// The pair (i, j) if the lines face each other with the dark side between them, a body's width
/// apart.
std::optional<EdgePair> edge_pair(const std::vector<EdgePoint>& E, const std::vector<Line>& lines,
                                  std::size_t i, std::size_t j, const Params& p) {
  const double cos_par = std::cos(p.parallel_tolerance_rad);
  const Line &Li = lines[i], &Lj = lines[j];
  if (!(Li.n.dot(Lj.n) < -cos_par)) return std::nullopt;
  // Each edge lies on the dark side of the other.
  const double di = Li.c - Li.n.dot(Lj.m), dj = Lj.c - Lj.n.dot(Li.m);
  if (!(di > 0 && dj > 0)) return std::nullopt;
  const double w = 0.5 * (di + dj);
  if (w < 2 * p.min_radius_px || w > 2 * p.max_radius_px) return std::nullopt;
  // Positions of both edges' points along Li.
  EdgePair q{int(i), int(j), w, Li.m - 0.5 * w * Li.n, std::vector<double>(Li.pts.size()),
             std::vector<double>(Lj.pts.size()), 1e300, -1e300};
  for (std::size_t k = 0; k < Li.pts.size(); ++k) {
    q.si[k] = Li.e.dot(E[Li.pts[k]].x - Li.m);
    q.lo_all = std::min(q.lo_all, q.si[k]);
    q.hi_all = std::max(q.hi_all, q.si[k]);
  }
  for (std::size_t k = 0; k < Lj.pts.size(); ++k) {
    q.sj[k] = Li.e.dot(E[Lj.pts[k]].x - Li.m);
    q.lo_all = std::min(q.lo_all, q.sj[k]);
    q.hi_all = std::max(q.hi_all, q.sj[k]);
  }
  return q;
}

/// Dark runs of the pair's mid-line (sampled every px along li): collinear edges of two separate
/// bodies (e.g. the tips facing each other on one line) are split where the mid-line turns bright
/// between them, while a body crossing the band (dark) keeps both pieces of an edge together.
std::vector<std::pair<double, double>> dark_runs(const EdgeMap& m, const Line& Li, const EdgePair& q) {
  const cv::Mat& N = m.flat;
  const int W = N.cols, H = N.rows;
  const double thr = m.levels.edge;
  auto sample_dark = [&](const Vector2d& x) {
    const int u = int(std::lround(x.x())), v = int(std::lround(x.y()));
    if (u < 0 || v < 0 || u >= W || v >= H) return false;
    return N.at<float>(v, u) < thr;
  };
  std::vector<std::pair<double, double>> runs;
  double run0 = 0;
  bool in_run = false;
  for (double s = q.lo_all; s <= q.hi_all + 1.0; s += 1.0) {
    const bool dk = s <= q.hi_all && sample_dark(q.mid0 + s * Li.e);
    if (dk && !in_run) run0 = s;
    if (!dk && in_run) runs.emplace_back(run0, s - 1.0);
    in_run = dk;
  }
  return runs;
}

/// The pair's points within the dark run [r0, r1] (± 2 px) as a band, if both edges have enough
/// points there and overlap along it for most of their length.
std::optional<Band> band_on_run(const std::vector<Line>& lines, const EdgePair& q, double r0,
                                double r1, const Params& p, const Tolerances& t) {
  const Line &Li = lines[q.i], &Lj = lines[q.j];
  Band b;
  b.li = q.i;
  b.lj = q.j;
  double a1 = 1e300, b1 = -1e300, a2 = 1e300, b2 = -1e300;
  for (std::size_t k = 0; k < q.si.size(); ++k) {
    if (q.si[k] < r0 - 2 || q.si[k] > r1 + 2) continue;
    b.p1.push_back(Li.pts[k]);
    a1 = std::min(a1, q.si[k]);
    b1 = std::max(b1, q.si[k]);
  }
  for (std::size_t k = 0; k < q.sj.size(); ++k) {
    if (q.sj[k] < r0 - 2 || q.sj[k] > r1 + 2) continue;
    b.p2.push_back(Lj.pts[k]);
    a2 = std::min(a2, q.sj[k]);
    b2 = std::max(b2, q.sj[k]);
  }
  if (b.p1.size() < t.min_pts || b.p2.size() < t.min_pts) return std::nullopt;
  const double lo = std::max(a1, a2), hi = std::min(b1, b2);
  if (hi - lo < std::max(p.min_edge_length_px, 0.5 * std::min(b1 - a1, b2 - a2))) return std::nullopt;
  b.run = {r0, r1};
  b.rad0 = 0.5 * q.w;
  b.axis0 = q.mid0;
  b.dir0 = Li.e;
  b.score = int(b.p1.size() + b.p2.size());
  b.centre = q.mid0 + 0.5 * (lo + hi) * Li.e;
  return b;
}

/// Candidate objects: every dark run of every facing pair of lines.
std::vector<Band> candidates(const EdgeMap& m, const std::vector<Line>& lines, const Params& p) {
  const Tolerances t = tolerances(p);
  std::vector<Band> cands;
  for (std::size_t i = 0; i < lines.size(); ++i) {
    for (std::size_t j = i + 1; j < lines.size(); ++j) {
      const std::optional<EdgePair> q = edge_pair(m.points, lines, i, j, p);
      if (!q) continue;
      for (const auto& [r0, r1] : dark_runs(m, lines[i], *q)) {
        if (r1 - r0 < p.min_edge_length_px) continue;
        if (std::optional<Band> b = band_on_run(lines, *q, r0, r1, p, t)) cands.push_back(std::move(*b));
      }
    }
  }
  return cands;
}

/// A holder is a narrower rod coaxial with its object: its two edges form a band of their own,
/// which must not be taken for an object (it can outscore a partly hidden body).
void drop_holders(std::vector<Band>& cands, const Params& p) {
  const double cos_coax = std::cos(2.0 * p.parallel_tolerance_rad);
  std::vector<Band> kept;
  for (const Band& c : cands) {
    bool holder = false;
    for (const Band& b : cands) {
      if (&b == &c || !(c.rad0 < p.holder_max_radius_rel * b.rad0)) continue;
      const Vector2d nb = perp(b.dir0);
      holder = holder || (std::abs(c.dir0.dot(b.dir0)) > cos_coax &&
                          std::abs(nb.dot(c.axis0 - b.axis0)) < 0.3 * b.rad0);
    }
    if (!holder) kept.push_back(c);
  }
  cands.swap(kept);
}

/// Both edges fitted with one direction (principal direction of the pooled scatter), the offsets
/// of each, and the RMS of the points about them.
void fit_parallel(const std::vector<EdgePoint>& E, const std::vector<Line>& lines, Band& b) {
  Vector2d m1 = Vector2d::Zero(), m2 = Vector2d::Zero();
  for (int k : b.p1) m1 += E[k].x;
  for (int k : b.p2) m2 += E[k].x;
  m1 /= double(b.p1.size());
  m2 /= double(b.p2.size());
  Eigen::Matrix2d S = Eigen::Matrix2d::Zero();
  for (int k : b.p1) S += (E[k].x - m1) * (E[k].x - m1).transpose();
  for (int k : b.p2) S += (E[k].x - m2) * (E[k].x - m2).transpose();
  b.e = principal_direction(S);
  b.n = perp(b.e);
  if (b.n.dot(lines[b.li].n) < 0) b.n = -b.n;
  b.c1 = b.n.dot(m1);
  b.c2 = b.n.dot(m2);
  double ss = 0;
  for (int k : b.p1) ss += std::pow(b.n.dot(E[k].x) - b.c1, 2);
  for (int k : b.p2) ss += std::pow(b.n.dot(E[k].x) - b.c2, 2);
  b.rms = std::sqrt(ss / double(b.p1.size() + b.p2.size()));
}

/// Stretches apart from the rest (past a gap > 4 px) that do not run along the edge (own
/// direction off by more than 2 · parallel_tolerance_rad, or under 5 points) are where another
/// outline merely crosses the edge line, e.g. the other body's edges where the tips touch:
/// kept, they would stretch the band over the other body. Pieces of the edge itself (beyond a
/// body crossing it) run along it and stay.
void drop_crossing_stretches(const std::vector<EdgePoint>& E, const Band& b, std::vector<int>& v,
                             const Params& p) {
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
  const double cos_run = std::cos(2.0 * p.parallel_tolerance_rad);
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
      if (!(std::abs(principal_direction(S).dot(b.e)) > cos_run)) continue;
    }
    for (std::size_t k = runs[q].first; k <= runs[q].second; ++k) r.push_back(o[k].second);
  }
  if (r.size() >= 2) v.swap(r);
}

/// Joint fit: one direction for both edges (orthographic: the edges are exactly parallel). The
/// edge points are collected again from all crossings near the two edges within the band's dark
/// run: a collinear edge of the other object may have claimed some of them in the RANSAC.
void joint_fit(const std::vector<EdgePoint>& E, const std::vector<Line>& lines, Band& b,
               const Params& p) {
  const Tolerances t = tolerances(p);
  const double tol = t.inlier_px, cos_tol = t.cos_normal;
  fit_parallel(E, lines, b);
  const Line& Li = lines[b.li];
  std::vector<int> q1, q2;
  for (std::size_t k = 0; k < E.size(); ++k) {
    const double s = Li.e.dot(E[k].x - Li.m);
    if (s < b.run.first - 2 || s > b.run.second + 2) continue;
    const double nx = b.n.dot(E[k].x), ng = b.n.dot(E[k].g);
    if (std::abs(nx - b.c1) < tol && ng > cos_tol) q1.push_back(int(k));
    if (std::abs(nx - b.c2) < tol && -ng > cos_tol) q2.push_back(int(k));
  }
  if (q1.size() >= t.min_pts && q2.size() >= t.min_pts) {
    b.p1.swap(q1);
    b.p2.swap(q2);
    fit_parallel(E, lines, b);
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
  drop_crossing_stretches(E, b, b.p1, p);
  drop_crossing_stretches(E, b, b.p2, p);
  fit_parallel(E, lines, b);
}

/// q lies between b's edges and within the extent of its points along them.
bool inside(const std::vector<EdgePoint>& E, const Band& b, const Vector2d& q) {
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
}

}  // namespace

std::vector<Band> find_objects(const EdgeMap& m, const std::vector<Line>& lines, const Params& p) {
  std::vector<Band> cands = candidates(m, lines, p);
  if (p.holders_visible) drop_holders(cands, p);
  std::sort(cands.begin(), cands.end(), [](const Band& x, const Band& y) { return x.score > y.score; });
  std::vector<Band> bands;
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
    joint_fit(m.points, lines, c, p);
    for (const Band& b : bands) clash = clash || inside(m.points, b, c.centre) || inside(m.points, c, b.centre);
    if (clash) continue;
    bands.push_back(c);
  }
  return bands;
}

// === Step 6: end face of a band, for object o and one orientation of d (+e or −e) ===============

namespace {

/// Axis coordinates of a band for one orientation of d: t along d from m0 (a point on the axis),
/// n across, from the mid-line.
struct Axis {
  Vector2d d, m0;
  const Band& b;
  double r, cm;
  double t(const Vector2d& x) const { return d.dot(x - m0); }
  double n(const Vector2d& x) const { return b.n.dot(x) - cm; }
};

/// Ranges of t of the two long edges' points.
struct EdgeSpan {
  double t1 = 1e300, t2 = 1e300, t1max = -1e300, t2max = -1e300;
};

EdgeSpan edge_span(const std::vector<EdgePoint>& E, const Axis& ax) {
  EdgeSpan s;
  for (int k : ax.b.p1) {
    s.t1 = std::min(s.t1, ax.t(E[k].x));
    s.t1max = std::max(s.t1max, ax.t(E[k].x));
  }
  for (int k : ax.b.p2) {
    s.t2 = std::min(s.t2, ax.t(E[k].x));
    s.t2max = std::max(s.t2max, ax.t(E[k].x));
  }
  return s;
}

/// Both long edges are seen over t in [lo, hi]: each edge pixel gives at least one crossing, so a
/// hidden stretch shows as a shortfall (a few stray crossings of another outline near the
/// extended line do not make up for it).
bool edges_cover(const std::vector<EdgePoint>& E, const Axis& ax, double lo, double hi) {
  for (const auto* v : {&ax.b.p1, &ax.b.p2}) {
    int n = 0;
    for (int k : *v) {
      const double t = ax.t(E[k].x);
      n += t >= lo && t <= hi;
    }
    if (n < 0.5 * (hi - lo)) return false;
  }
  return true;
}

/// Held end (with holders in view): the far disc's outline beside the holder (0.6 r < |n| <
/// 0.9 r, outward gradient along +d) is the half-ellipse t = t0 + b·sqrt(1 − (n/r)²); its t0
/// is the far disc's centre. A rigid body: where the end face is hidden, the far end and the
/// known length still place it (VisualCortexTeacher does, with d from both views).
void find_held_end(const std::vector<EdgePoint>& E, const Axis& ax, double t_far, const Params& p,
                   ObjectFeatures& f) {
  const double r = ax.r, slack = 2.0 * p.line_inlier_px;
  std::vector<Eigen::Vector2d> tg;
  int neg = 0, pos = 0;
  for (const EdgePoint& q : E) {
    const double t = ax.t(q.x), n = ax.n(q.x);
    if (t < t_far - slack || t > t_far + 1.05 * r + slack) continue;
    if (std::abs(n) < 0.6 * r || std::abs(n) > 0.9 * r || ax.d.dot(q.g) < 0.3) continue;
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
  if (ok && bf > -std::max(2.0, 0.05 * r) && bf < 1.05 * r + 2.0 &&
      rmsf <= std::max(p.max_cap_rms_px, p.max_cap_rms_rel * r) &&
      edges_cover(E, ax, t0f - 0.4 * r - 2.0, t0f - 0.05 * r - 1.0)) {
    double tbar = 0, gbar = 0;
    int n = 0;
    for (std::size_t k = 0; k < tg.size(); ++k) {
      if (!use[k]) continue;
      tbar += tg[k].x();
      gbar += tg[k].y();
      ++n;
    }
    f.held_uv = ax.m0 + t0f * ax.d;
    f.held_mean_uv = ax.m0 + (tbar / n) * ax.d;
    f.held_mean_g = gbar / n;
    f.held_found = true;
  }
}

/// Outline points of the end: (t, g = sqrt(1 − (n/r)²)) and the range of n they cover.
struct Cap {
  std::vector<Eigen::Vector2d> tg;
  double nmin = 1e300, nmax = -1e300;
};

/// Outline points within the strip |n| < 0.85 r, in the t window [tlo, thi], before t_ref (the
/// middle of the edges), gradient not into the body.
Cap collect_outline(const std::vector<EdgePoint>& pts, const Axis& ax, double t_ref, double tlo,
                    double thi) {
  const double r = ax.r;
  Cap c;
  for (const EdgePoint& q : pts) {
    const double t = ax.t(q.x), n = ax.n(q.x);
    if (t >= t_ref || t < tlo || t > thi || std::abs(n) >= 0.85 * r) continue;
    if (-ax.d.dot(q.g) < -0.2) continue;  // gradient into the body: not this end's outline
    c.tg.emplace_back(t, std::sqrt(std::max(0.0, 1.0 - (n / r) * (n / r))));
    c.nmin = std::min(c.nmin, n);
    c.nmax = std::max(c.nmax, n);
  }
  return c;
}

/// The end face t = t0 − b·g: apex offset t0 (the centre on the axis), depth b, RMS residual.
struct HalfEllipse {
  double t0 = 0, b = 0, rms = 0;
};

/// Linear least squares for t = t0 − b·g, one refit without points beyond 3 RMS. False (h then
/// undefined) for fewer than 8 points or a singular system.
bool fit_half_ellipse(const Cap& c, HalfEllipse& h) {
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
    h.t0 = sol[0];
    h.b = sol[1];
    double ss = 0;
    for (std::size_t k = 0; k < c.tg.size(); ++k) {
      if (use[k]) ss += std::pow(c.tg[k].x() - h.t0 + h.b * c.tg[k].y(), 2);
    }
    h.rms = std::sqrt(ss / n);
    const double cut = std::max(3.0 * h.rms, 0.5);
    for (std::size_t k = 0; k < c.tg.size(); ++k) {
      use[k] = std::abs(c.tg[k].x() - h.t0 + h.b * c.tg[k].y()) < cut;
    }
  }
  return true;
}

/// A visible end face may have its own grey (its outline then lies at the 50 % level between
/// background and face, not body): re-extract the outline at the level read inside the face, and
/// keep that fit where it succeeds.
void retrace_face(const EdgeMap& m, const Axis& ax, double t_ref, const Params& p, Cap& cap,
                  HalfEllipse& h) {
  const cv::Mat& N = m.flat;
  const int W = N.cols, H = N.rows;
  const double thr = m.levels.edge, r = ax.r, cm = ax.cm, slack = 2.0 * p.line_inlier_px;
  const Vector2d &d = ax.d, &m0 = ax.m0, &bn = ax.b.n;
  const Vector2d c = m0 + h.t0 * d;
  const int rad = int(std::clamp(0.25 * std::min(h.b, r), 1.0, 8.0));
  const cv::Rect win = cv::Rect(int(std::lround(c.x())) - rad, int(std::lround(c.y())) - rad,
                                2 * rad + 1, 2 * rad + 1) & cv::Rect(0, 0, W, H);
  if (win.area() <= 0) return;
  const double face = cv::mean(N(win))[0];
  const double thr_face = 1.0 - p.threshold_level * (1.0 - face);
  if (!(face < 1.0 - p.min_contrast && std::abs(thr_face - thr) > 0.005)) return;
  // Region of the end: the axis from the apex to t0, widened by the radius.
  double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300;
  for (double tt : {h.t0 - h.b - 4 * slack, h.t0 + slack}) {
    for (double nn : {-r, r}) {
      const Vector2d q = m0 + tt * d + (cm + nn - bn.dot(m0)) * bn;
      x0 = std::min(x0, q.x());
      y0 = std::min(y0, q.y());
      x1 = std::max(x1, q.x());
      y1 = std::max(y1, q.y());
    }
  }
  const cv::Rect roi = cv::Rect(cv::Point(int(std::floor(x0)) - 2, int(std::floor(y0)) - 2),
                                cv::Point(int(std::ceil(x1)) + 3, int(std::ceil(y1)) + 3)) &
                       cv::Rect(0, 0, W, H);
  const std::vector<EdgePoint> local = edge_points(N, thr_face, roi);
  Cap c2 = collect_outline(local, ax, t_ref, h.t0 - h.b - 2 * slack, h.t0 + slack);
  HalfEllipse h2 = h;
  if (fit_half_ellipse(c2, h2)) {
    cap = std::move(c2);
    h = h2;
  }
}

/// Why the measured object is not reliable; empty when it passes every check.
std::string unreliable_reason(const std::vector<EdgePoint>& E, const Axis& ax, const EdgeSpan& s,
                              const Cap& cap, const HalfEllipse& h, int o, const Params& p) {
  const double r = ax.r, t0 = h.t0, bb = h.b, rms = h.rms;
  const Band& b = ax.b;
  const double start_tol = p.edge_start_tolerance_px + p.edge_start_tolerance_rel * r;
  // Both edges must be seen right behind the end face: over the first 0.4 radius of the body.
  auto edges_reach_end = [&](double t_end) {
    return edges_cover(E, ax, t_end + 0.05 * r + 1.0, t_end + 0.4 * r + 2.0);
  };
  const double length = std::max(s.t1max, s.t2max) - t0;
  const double r_exp = p.expected_radius_px[o], l_max = p.max_length_px[o];
  if (cap.nmin > -0.4 * r || cap.nmax < 0.4 * r) {
    return "end face outline incomplete (cut by the image border or hidden)";
  } else if (bb < -std::max(2.0, 0.05 * r) || bb > 1.05 * r + 2.0) {
    return "end face outline is not a half-ellipse of the edge radius";
  } else if (rms > std::max(p.max_cap_rms_px, p.max_cap_rms_rel * r)) {
    return "end face fit residual " + num(rms) + " px too large (hidden or merged outline?)";
  } else if (s.t1 - t0 > start_tol || s.t2 - t0 > start_tol || !edges_reach_end(t0)) {
    return "a long edge stops short of the end face (end hidden by the other silhouette?)";
  } else if (b.rms > p.max_edge_rms_px) {
    return "long edges residual " + num(b.rms) + " px too large";
  } else if (r_exp > 0 && std::abs(r - r_exp) > p.radius_tolerance * r_exp) {
    return "radius " + num(r) + " px differs from the expected " + num(r_exp) +
           " px (merged with the other silhouette?)";
  } else if (l_max > 0 && length > l_max) {
    return "body " + num(length) + " px longer than max_length_px " + num(l_max) +
           " (merged with the other silhouette?)";
  }
  return {};
}

}  // namespace

ObjectFeatures measure_end_face(const EdgeMap& m, const Band& b, int o, double sign, const Params& p) {
  const std::vector<EdgePoint>& E = m.points;
  ObjectFeatures f;
  const Vector2d d = sign * b.e;
  const double r = b.radius(), cm = b.cmid();
  f.radius_px = r;
  f.alpha_rad = std::atan2(d.y(), d.x());
  if (f.alpha_rad == -std::numbers::pi) f.alpha_rad = std::numbers::pi;
  f.edge_rms_px = b.rms;
  f.edge_points = int(b.p1.size() + b.p2.size());
  const Vector2d m0 = b.centre - (b.n.dot(b.centre) - cm) * b.n;  // on the axis
  const Axis ax{d, m0, b, r, cm};
  const EdgeSpan s = edge_span(E, ax);
  const double t_ref = 0.5 * (std::max(s.t1, s.t2) + std::min(s.t1max, s.t2max));
  if (p.holders_visible && (b.dsign == 0 || std::abs(double(b.dsign) - sign) < 0.5)) {
    find_held_end(E, ax, std::max(s.t1max, s.t2max), p, f);
  }
  f.uv = m0 + std::min(s.t1, s.t2) * d;  // provisional: where the edges start
  // Apex: the boundary point on the axis nearest the body, on the end-face side.
  double t_apex = -1e300;
  for (const EdgePoint& q : E) {
    const double t = ax.t(q.x);
    if (t < t_ref && std::abs(ax.n(q.x)) < 0.3 * r) t_apex = std::max(t_apex, t);
  }
  if (t_apex == -1e300) {
    f.reason = "end face not found (out of view?)";
    return f;
  }
  const double slack = 2.0 * p.line_inlier_px;
  Cap cap = collect_outline(E, ax, t_ref, t_apex - slack, t_apex + 1.05 * r + slack);
  HalfEllipse h;
  if (!fit_half_ellipse(cap, h)) {
    f.reason = "end face: too few outline points";
    return f;
  }
  if (h.b > 4.0) retrace_face(m, ax, t_ref, p, cap, h);
  f.uv = m0 + h.t0 * d;
  f.cap_rms_px = h.rms;
  f.reason = unreliable_reason(E, ax, s, cap, h, o, p);
  f.reliable = f.reason.empty();
  return f;
}

// === Step 7: identity (a, b) and direction =====================================================

namespace {

/// Probes beyond one end of a band: on the axis and ±0.2 r beside it, 1.15 r to 1.65 r beyond the
/// last edge points (past any end-face outline); "background" is a flattened level above
/// 1 − 0.15 · contrast.
struct EndProbe {
  const cv::Mat& flat;
  const Band& b;
  Vector2d m0;
  double r, bright;
  /// 1: background beyond the end at t_end (out = +1: the high end, −1: the low end), 0: not,
  /// −1: cannot tell (out of the image, or mixed).
  int beyond(double t_end, double out) const {
    const int W = flat.cols, H = flat.rows;
    int in = 0, lit = 0, total = 0;
    for (int j = 0; j < 6; ++j) {
      for (double nn : {-0.2, 0.0, 0.2}) {
        ++total;
        const Vector2d q = m0 + (t_end + out * (1.15 + 0.1 * j) * r + out * 2.0) * b.e + nn * r * b.n;
        const int x = int(std::lround(q.x())), y = int(std::lround(q.y()));
        if (x < 0 || y < 0 || x >= W || y >= H) continue;
        ++in;
        lit += flat.at<float>(y, x) > bright;
      }
    }
    if (3 * in < 2 * total) return -1;
    if (5 * lit >= 4 * in) return 1;
    if (5 * lit <= in) return 0;
    return -1;
  }
};

Vector2d prior_dir(int o, const Params& p) {
  return Vector2d(std::cos(p.prior_alpha_rad[o]), std::sin(p.prior_alpha_rad[o]));
}

/// Identity from the held ends: each band whose free end is known points its d the way of a's
/// or b's prior; decided when one assignment agrees clearly better (by > 0.5 in the sum of
/// cosines; priors opposite by default, so one known band suffices).
bool by_holders(const std::vector<Band>& bands, const Params& p, std::array<int, 2>& w) {
  if (!p.holders_visible) return false;
  auto agree = [&](int k, int o) {
    return bands[k].dsign == 0 ? 0.0 : (double(bands[k].dsign) * bands[k].e).dot(prior_dir(o, p));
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
}

/// Two bands without a hint. A silhouette looks the same from both ends, so the identities rest
/// on the set-up: the holders sit on the sides given by prior_alpha_rad, and the free ends face
/// each other. Of the two assignments, exactly one can put a's free end before b's along
/// h = (prior direction of b − that of a); if neither does (the ends passed each other in this
/// view, at different depths), either assignment fits and both are flagged.
Identities by_facing_free_ends(const std::vector<EdgePoint>& E, const std::vector<Band>& bands,
                               const Params& p) {
  const Vector2d pa(std::cos(p.prior_alpha_rad[0]), std::sin(p.prior_alpha_rad[0]));
  const Vector2d pb(std::cos(p.prior_alpha_rad[1]), std::sin(p.prior_alpha_rad[1]));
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
  Identities id;
  id.band = g01 >= g10 ? std::array<int, 2>{0, 1} : std::array<int, 2>{1, 0};
  id.ambiguous = std::max(g01, g10) <= p.identity_margin_px;
  return id;
}

}  // namespace

void find_free_ends(const EdgeMap& m, std::vector<Band>& bands, const Params& p) {
  // With holders in view, the end of a band that is followed by background along its axis is the
  // free end (a held end always has its holder, or the other body, beyond it).
  if (!p.holders_visible) return;
  const std::vector<EdgePoint>& E = m.points;
  const double bright = 1.0 - 0.15 * (1.0 - m.levels.body);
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
    const EndProbe probe{m.flat, b, m0, r, bright};
    const int lo = probe.beyond(tlo, -1.0), hi = probe.beyond(thi, 1.0);
    if (lo == 1 && hi != 1) b.dsign = 1;        // free end at the low end: d = +e
    else if (hi == 1 && lo != 1) b.dsign = -1;  // free end at the high end: d = −e
  }
}

const Features* tracking_hint(const Features* previous) {
  return previous && (previous->object[0].reliable || previous->object[1].reliable) ? previous
                                                                                     : nullptr;
}

ObjectFeatures measure_by_prior(const EdgeMap& m, const Band& b, int o, const Params& p) {
  const Vector2d pr(std::cos(p.prior_alpha_rad[o]), std::sin(p.prior_alpha_rad[o]));
  if (b.dsign != 0) return measure_end_face(m, b, o, double(b.dsign), p);
  return measure_end_face(m, b, o, pr.dot(b.e) >= 0 ? 1.0 : -1.0, p);
}

HintMatch measure_by_hint(const EdgeMap& m, const Band& b, int o, const Features& hint,
                          const Params& p) {
  const std::vector<EdgePoint>& E = m.points;
  const ObjectFeatures& pv = hint.object[o];
  if (!pv.reliable) return {measure_by_prior(m, b, o, p), 0.0};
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
  HintMatch match{measure_end_face(m, b, o, sign, p), 0.0};
  const ObjectFeatures& f = match.features;
  // Plus the distance of the new end face where it was measured reliably (capped): it tells
  // apart nearly collinear bodies; a hidden end face says nothing.
  match.cost = (across + beyond) / r + 4.0 * (1.0 - d.dot(dp)) +
               (f.reliable ? std::min((f.uv - pv.uv).norm() / r, 4.0) : 0.0);
  return match;
}

Identities assign_identities(const EdgeMap& m, const std::vector<Band>& bands, const Features* hint,
                             const Params& p) {
  Identities id;
  if (by_holders(bands, p, id.band)) {
    // decided by the held ends (over a hint too: tracking can carry a swap along, holders cannot)
  } else if (bands.size() == 2) {
    if (hint) {
      const double c00 = measure_by_hint(m, bands[0], 0, *hint, p).cost;
      const double c11 = measure_by_hint(m, bands[1], 1, *hint, p).cost;
      const double c01 = measure_by_hint(m, bands[0], 1, *hint, p).cost;
      const double c10 = measure_by_hint(m, bands[1], 0, *hint, p).cost;
      id.band = c00 + c11 <= c01 + c10 ? std::array<int, 2>{0, 1} : std::array<int, 2>{1, 0};
    } else {
      id = by_facing_free_ends(m.points, bands, p);
    }
  } else if (bands.size() == 1) {
    // One body alone: nothing in the frame says which it is. Without a hint it is placed by the
    // side of the image it lies on, and flagged.
    int o = bands[0].centre.x() <= 0.5 * (m.flat.cols - 1) ? 0 : 1;
    id.ambiguous = !hint;
    if (hint) {
      const double c0 = measure_by_hint(m, bands[0], 0, *hint, p).cost;
      const double c1 = measure_by_hint(m, bands[0], 1, *hint, p).cost;
      if (hint->object[0].reliable && hint->object[1].reliable) o = c0 <= c1 ? 0 : 1;
      else o = hint->object[0].reliable ? (c0 < 2.0 ? 0 : 1) : (c1 < 2.0 ? 1 : 0);
    }
    id.band[o] = 0;
  }
  return id;
}

std::array<ObjectFeatures, 2> measure_objects(const EdgeMap& m, const std::vector<Band>& bands,
                                              const std::array<int, 2>& band, bool ambiguous,
                                              const Features* hint, const Params& p) {
  std::array<ObjectFeatures, 2> dst;
  for (int o = 0; o < 2; ++o) {
    if (band[o] < 0) {
      dst[o].reason = "not found: no pair of parallel long edges with the body between";
      continue;
    }
    const Band& b = bands[band[o]];
    dst[o] = hint ? measure_by_hint(m, b, o, *hint, p).features : measure_by_prior(m, b, o, p);
    if (ambiguous && dst[o].reliable) {  // passed its own checks; only the identity is open
      dst[o].reliable = false;
      dst[o].reason = kAmbiguous;
    }
  }
  return dst;
}

}  // namespace neuroservo::vision::detail
