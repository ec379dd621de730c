#include "neuroservo/sim/render.hpp"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <memory>
#include <random>
#include <stdexcept>
#include <string>

namespace neuroservo::sim {

namespace detail {

constexpr int kTile = 16;           // output pixels per tile side (also the blur-pyramid factor cap)
constexpr double kMaxSigmaPx = 48;  // cap on the blur σ [output px]

/// Convex polygon in image coordinates as half-planes n·x <= c.
struct ConvexPolygon {
  std::vector<Eigen::Vector2d> v;
  std::vector<Eigen::Vector3d> h;  // (nx, ny, c)
  double xmin = 0, xmax = 0, ymin = 0, ymax = 0;

  /// max_i (n_i·x − c_i): < 0 inside; > r means the disc of radius r about x is outside.
  double support_gap(double x, double y) const {
    double s = -std::numeric_limits<double>::infinity();
    for (const auto& e : h) s = std::max(s, e.x() * x + e.y() * y - e.z());
    return s;
  }
};

/// Builds the half-planes of the convex hull of pts (cv::convexHull on float copies selects the
/// vertices; the double coordinates are kept). Returns false for a degenerate (area-less) hull.
bool make_polygon(const std::vector<Eigen::Vector2d>& pts, ConvexPolygon& P) {
  std::vector<cv::Point2f> f(pts.size());
  for (std::size_t i = 0; i < pts.size(); ++i) f[i] = cv::Point2f(float(pts[i].x()), float(pts[i].y()));
  std::vector<int> idx;
  cv::convexHull(f, idx, false, false);
  if (idx.size() < 3) return false;
  P.v.clear();
  for (int i : idx) P.v.push_back(pts[i]);
  double area2 = 0;
  const std::size_t n = P.v.size();
  for (std::size_t i = 0; i < n; ++i) {
    const auto& a = P.v[i];
    const auto& b = P.v[(i + 1) % n];
    area2 += a.x() * b.y() - b.x() * a.y();
  }
  if (std::abs(area2) < 1e-9) return false;
  const double orient = area2 > 0 ? 1.0 : -1.0;
  P.h.clear();
  P.xmin = P.ymin = std::numeric_limits<double>::infinity();
  P.xmax = P.ymax = -std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < n; ++i) {
    const auto& a = P.v[i];
    const auto& b = P.v[(i + 1) % n];
    const Eigen::Vector2d e = b - a;
    const double len = e.norm();
    if (len < 1e-12) continue;
    const Eigen::Vector2d nrm = orient * Eigen::Vector2d(e.y(), -e.x()) / len;
    P.h.emplace_back(nrm.x(), nrm.y(), nrm.dot(a));
    P.xmin = std::min(P.xmin, a.x());
    P.xmax = std::max(P.xmax, a.x());
    P.ymin = std::min(P.ymin, a.y());
    P.ymax = std::max(P.ymax, a.y());
  }
  return P.h.size() >= 3;
}

/// acc += weight · (area fraction of each pixel inside P), over the ROI whose top-left output
/// pixel is (ox, oy); acc's size is a multiple of kTile. In a boundary tile only the edges whose
/// bounding boxes meet the tile are intersected: for convex P and a convex tile Q meeting P,
/// P ∩ Q = Q ∩ (half-planes of the edges meeting Q) — leaving an inside point of Q requires
/// crossing one of them — and extra edges are harmless since P lies in every half-plane.
void add_coverage(const ConvexPolygon& P, int ox, int oy, int k, float weight, cv::Mat& acc) {
  const int T = kTile, S = T * k;
  const int tx0 = std::max(0, int(std::floor((P.xmin - ox) / T)));
  const int ty0 = std::max(0, int(std::floor((P.ymin - oy) / T)));
  const int tx1 = std::min(acc.cols / T - 1, int(std::floor((P.xmax - ox + 1) / T)));
  const int ty1 = std::min(acc.rows / T - 1, int(std::floor((P.ymax - oy + 1) / T)));
  if (tx0 > tx1 || ty0 > ty1) return;
  const double rad = T * std::sqrt(0.5) + 1e-6;  // tile half-diagonal
  const std::size_t n = P.v.size();
  cv::Mat ss(S, S, CV_8U), small;
  std::vector<Eigen::Vector3d> local;
  for (int ty = ty0; ty <= ty1; ++ty) {
    for (int tx = tx0; tx <= tx1; ++tx) {
      const int x0 = ox + tx * T, y0 = oy + ty * T;
      const double g = P.support_gap(x0 + 0.5 * (T - 1), y0 + 0.5 * (T - 1));
      if (g > rad) continue;
      cv::Mat tile = acc(cv::Rect(tx * T, ty * T, T, T));
      if (g < -rad) {
        tile += weight;
        continue;
      }
      // Tile area [x0 − ½, x0 + T − ½] × [y0 − ½, y0 + T − ½], padded a little.
      const double bx0 = x0 - 0.5 - 1e-6, bx1 = x0 + T - 0.5 + 1e-6;
      const double by0 = y0 - 0.5 - 1e-6, by1 = y0 + T - 0.5 + 1e-6;
      local.clear();
      for (std::size_t i = 0; i < P.h.size(); ++i) {
        const auto& a = P.v[i];
        const auto& b = P.v[(i + 1) % n];
        if (std::max(a.x(), b.x()) < bx0 || std::min(a.x(), b.x()) > bx1 ||
            std::max(a.y(), b.y()) < by0 || std::min(a.y(), b.y()) > by1) {
          continue;
        }
        local.push_back(P.h[i]);
      }
      if (local.empty()) {  // no edge in the tile: wholly inside or outside
        if (g < 0) tile += weight;
        continue;
      }
      ss.setTo(0);
      for (int r = 0; r < S; ++r) {
        const double y = y0 + (r + 0.5) / k - 0.5;
        double xl = -std::numeric_limits<double>::infinity();
        double xr = std::numeric_limits<double>::infinity();
        bool empty = false;
        for (const auto& e : local) {
          const double rhs = e.z() - e.y() * y;
          if (std::abs(e.x()) < 1e-12) {
            empty = empty || rhs < 0;
          } else if (e.x() > 0) {
            xr = std::min(xr, rhs / e.x());
          } else {
            xl = std::max(xl, rhs / e.x());
          }
        }
        if (empty || !(xl <= xr)) continue;
        // Sample c of this tile row is centred at x0 + (c + 0.5)/k − 0.5.
        const double clo = std::ceil((xl - x0 + 0.5) * k - 0.5);
        const double chi = std::floor((xr - x0 + 0.5) * k - 0.5);
        // Reject empty, NaN and wholly-outside spans in double: converting an out-of-range value
        // to int is undefined (it gave INT_MIN and a fill far before the row, seen when b's yaw
        // moved a nearly vertical edge: |e.x| just above 1e-12 makes xl/xr huge).
        if (!(clo <= chi) || clo > double(S - 1) || chi < 0.0) continue;
        const int c0 = int(std::max(0.0, clo));
        const int c1 = int(std::min(double(S - 1), chi));
        std::fill(ss.ptr<uchar>(r) + c0, ss.ptr<uchar>(r) + c1 + 1, uchar(255));
      }
      cv::resize(ss, small, cv::Size(T, T), 0, 0, cv::INTER_AREA);
      for (int y = 0; y < T; ++y) {
        float* a = tile.ptr<float>(y);
        const uchar* s = small.ptr<uchar>(y);
        for (int x = 0; x < T; ++x) a[x] += weight * (s[x] * (1.0f / 255.0f));
      }
    }
  }
}

/// Gaussian blur of σ output pixels; large σ are blurred on an INTER_AREA-reduced copy (factor f,
/// a power of two dividing the ROI, f <= σ/2) and brought back with INTER_LINEAR, the box and tent
/// of the two resizes (variance f²/4) being taken out of the σ used on the small copy.
void blur(const cv::Mat& src, cv::Mat& dst, double sigma) {
  if (sigma < 0.2) {
    src.copyTo(dst);
    return;
  }
  int f = 1;
  while (2 * f <= sigma / 2 && 2 * f <= kTile && src.cols % (2 * f) == 0 && src.rows % (2 * f) == 0) f *= 2;
  if (f == 1) {
    cv::GaussianBlur(src, dst, cv::Size(0, 0), sigma, sigma, cv::BORDER_REPLICATE | cv::BORDER_ISOLATED);
    return;
  }
  cv::Mat small;
  cv::resize(src, small, cv::Size(src.cols / f, src.rows / f), 0, 0, cv::INTER_AREA);
  const double s = std::sqrt(sigma * sigma - 0.25 * f * f) / f;
  cv::GaussianBlur(small, small, cv::Size(0, 0), s, s, cv::BORDER_REPLICATE | cv::BORDER_ISOLATED);
  cv::resize(small, dst, src.size(), 0, 0, cv::INTER_LINEAR);
}

/// Ellipse (projected disc) vertices: centre c, disc basis n1, n2 (⊥ d), radius R.
void disc_points(const Camera& cam, const Eigen::Vector3d& c, const Eigen::Vector3d& n1,
                 const Eigen::Vector3d& n2, double R, int N, std::vector<Eigen::Vector2d>& out) {
  const Eigen::Vector2d cc = cam.project(c);
  const Eigen::Vector2d a = cam.jacobian() * n1 * R, b = cam.jacobian() * n2 * R;
  for (int j = 0; j < N; ++j) {
    const double th = 2.0 * std::numbers::pi * j / N;
    out.push_back(cc + std::cos(th) * a + std::sin(th) * b);
  }
}

/// Half-extent (u, v) of the projected disc of radius R with normal d: R·sqrt(|J_i|² − (J_i·d)²).
Eigen::Vector2d disc_half_extent(const Camera& cam, const Eigen::Vector3d& d, double R) {
  const auto& J = cam.jacobian();
  Eigen::Vector2d h;
  for (int i = 0; i < 2; ++i) {
    h[i] = R * std::sqrt(std::max(0.0, J.row(i).squaredNorm() - std::pow(J.row(i).dot(d), 2)));
  }
  return h;
}

/// Pool of N(0, 1) samples for the sensor noise, drawn once with cv::RNG (fixed seed). Each frame
/// row adds a window of the pool starting at an offset drawn from std::mt19937_64(seed, camera):
/// one random draw per row instead of one per pixel (a full-resolution frame needs 5 M samples,
/// ~17 ms with cv::randn, measured here). The price: noise values recur, shifted, wherever two
/// rows' windows of the 2²² pool overlap (about 0.1 % of row pairs); the pixel statistics are
/// those of N(0, σ²).
const std::vector<float>& noise_pool() {
  static const std::vector<float> pool = [] {
    std::vector<float> p(std::size_t(1) << 22);
    cv::Mat m(1, int(p.size()), CV_32F, p.data());
    cv::RNG rng(0x5eed5eedULL);
    rng.fill(m, cv::RNG::NORMAL, 0.0, 1.0);
    return p;
  }();
  return pool;
}

}  // namespace detail

Renderer::Renderer(const RenderConfig& cfg) : cfg_(cfg) { validate(cfg_, "RenderConfig"); }

void Renderer::set_holders(const Holders& h) {
  if (!(h.radius_rel > 0.0 && h.radius_rel <= 1.0)) {
    throw std::invalid_argument("Renderer::Holders.radius_rel must be in (0, 1], got " +
                                std::to_string(h.radius_rel));
  }
  holders_ = h;
}

cv::Mat Renderer::background(int w, int h) const {
  cv::Mat bg(h, w, CV_32F);
  const double cx = 0.5 * (w - 1), cy = 0.5 * (h - 1);
  const double hx = std::max(0.5 * w, 0.5), hy = std::max(0.5 * h, 0.5);
  for (int y = 0; y < h; ++y) {
    float* row = bg.ptr<float>(y);
    const double vn = (y - cy) / hy;
    for (int x = 0; x < w; ++x) {
      const double un = (x - cx) / hx;
      const double rho2 = 0.5 * (un * un + vn * vn);
      row[x] = float(cfg_.background_dn * (1.0 - cfg_.vignetting * rho2) *
                     (1.0 + cfg_.gradient.x() * un + cfg_.gradient.y() * vn));
    }
  }
  return bg;
}

Renderer::Frame& Renderer::frame_for(int w, int h) {
  for (auto& f : cache_) {
    if (f.width == w && f.height == h) return f;
  }
  Frame f;
  f.width = w;
  f.height = h;
  f.bg = background(w, h);
  f.work = f.bg.clone();
  cache_.push_back(std::move(f));
  return cache_.back();
}

/// A w×h view into buf, growing buf when needed: keeps the memory between frames (page faults on
/// fresh buffers took ~10 % of the render time in perf).
static cv::Mat view(cv::Mat& buf, int w, int h) {
  if (buf.cols < w || buf.rows < h) {
    buf.create(std::max(h, buf.rows), std::max(w, buf.cols), CV_32F);
  }
  return buf(cv::Rect(0, 0, w, h));
}

cv::Mat Renderer::render(const Rig& rig, int camera, std::uint64_t seed) {
  cv::Mat out;
  render(rig, camera, seed, out);
  return out;
}

void Renderer::render(const Rig& rig, int camera, std::uint64_t seed, cv::Mat& out) {
  const Camera& cam = rig.camera(camera);
  const int W = cam.width(), H = cam.height();
  Frame& fr = frame_for(W, H);
  for (const cv::Rect& r : fr.dirty) fr.bg(r).copyTo(fr.work(r));  // undo the last frame's objects
  fr.dirty.clear();
  const double k_um = cam.px_per_um();
  const Eigen::Vector3d w = cam.view_axis();
  const int ss = cfg_.supersample;
  const int T = detail::kTile;

  // Parts drawn: both bodies, then (Holders) each object's holder, a coaxial rod of its own radius
  // from the held end outwards, long enough to leave the image (semi-infinite bodies have none:
  // they leave the image themselves).
  struct Part {
    geometry::Cylinder cyl;
    bool faces = false;  // end faces in their own grey (bodies only)
  };
  std::vector<Part> parts;
  for (int o = 0; o < 2; ++o) parts.push_back({rig.cylinder(o), true});
  if (holders_.draw) {
    for (int o = 0; o < 2; ++o) {
      const geometry::Cylinder body = rig.cylinder(o);
      if (!std::isfinite(body.length)) continue;
      geometry::Cylinder h;
      const Eigen::Vector3d d = body.d.normalized();
      const bool far = rig.object(o).held == HeldEnd::far_end;
      h.d = far ? d : Eigen::Vector3d(-d);
      h.p = far ? Eigen::Vector3d(body.p + body.length * d) : body.p;
      h.radius = holders_.radius_rel * body.radius;
      h.length = std::numeric_limits<double>::infinity();
      parts.push_back({h, false});
    }
  }
  for (const Part& part : parts) {
    const geometry::Cylinder& cyl = part.cyl;
    const Eigen::Vector3d d = cyl.d.normalized();
    const double R = cyl.radius;
    const Eigen::Vector2d p_img = cam.project(cyl.p);
    const Eigen::Vector2d a_img = cam.jacobian() * d;  // image px per µm along the axis
    // Length drawn: the real one, or (semi-infinite) enough to leave the image.
    double L = cyl.length;
    if (!std::isfinite(L)) {
      const double reach = std::hypot(double(W), double(H)) +
                           (p_img - cam.principal_point()).norm() + 2 * R * k_um + 16;
      L = std::min(reach / std::max(a_img.norm(), 1e-9), 1e7);
    }
    // Disc basis: n1 ⊥ d and ⊥ w gives the silhouette's tangent points at θ = 0, π.
    Eigen::Vector3d n1 = d.cross(w);
    n1 = n1.norm() > 1e-9 ? n1.normalized() : cam.right_axis();
    const Eigen::Vector3d n2 = d.cross(n1).normalized();
    const double R_px = R * k_um;
    // Vertices so that the inscribed polygon stays within 0.002 px of the ellipse.
    int N = int(std::ceil(std::numbers::pi / std::sqrt(2.0 * 0.002 / std::max(R_px, 0.01))));
    N = std::clamp(N + (N % 2), 16, 4096);  // even: θ = 0 and π are vertices

    std::vector<Eigen::Vector2d> near_disc, far_disc;
    detail::disc_points(cam, cyl.p, n1, n2, R, N, near_disc);
    detail::disc_points(cam, cyl.p + L * d, n1, n2, R, N, far_disc);
    std::vector<Eigen::Vector2d> all = near_disc;
    all.insert(all.end(), far_disc.begin(), far_disc.end());
    detail::ConvexPolygon sil;
    if (!detail::make_polygon(all, sil)) continue;

    // Blur σ along the body: σ(t) for axial coordinate t in [0, L].
    const double dep0 = cam.depth(cyl.p), ddep = w.dot(d);
    const double psf = cfg_.psf_sigma_px / cam.config().downscale;
    auto sigma_at = [&](double t) {
      const double s = cam.defocus_sigma_px(dep0 + t * ddep);
      return std::min(std::sqrt(psf * psf + s * s), detail::kMaxSigmaPx);
    };
    double smin = std::min(sigma_at(0), sigma_at(L)), smax = std::max(sigma_at(0), sigma_at(L));
    if (ddep != 0.0) {
      const double tz = -dep0 / ddep;  // focal-plane crossing
      if (tz > 0 && tz < L) smin = std::min(smin, sigma_at(tz));
    }

    // ROI: polygon bounds + blur margin, clipped to the image + margin, size a multiple of a tile.
    const int margin = int(std::ceil(3.0 * smax)) + 2;
    const int x0 = std::max(int(std::floor(sil.xmin)) - margin, -margin);
    const int y0 = std::max(int(std::floor(sil.ymin)) - margin, -margin);
    const int x1 = std::min(int(std::ceil(sil.xmax)) + margin, W - 1 + margin);
    const int y1 = std::min(int(std::ceil(sil.ymax)) + margin, H - 1 + margin);
    if (x0 > x1 || y0 > y1) continue;
    const int rw = ((x1 - x0 + 1 + T - 1) / T) * T, rh = ((y1 - y0 + 1 + T - 1) / T) * T;
    const cv::Rect roi_img = cv::Rect(x0, y0, rw, rh) & cv::Rect(0, 0, W, H);
    if (roi_img.empty()) continue;

    // Opacity A = (1 − t_body)·body − (t_face − t_body)·faces (linear, so the blur commutes).
    cv::Mat A = view(A_buf_, rw, rh);
    A.setTo(0);
    detail::add_coverage(sil, x0, y0, ss, float(1.0 - cfg_.body_transmission), A);
    if (cfg_.draw_end_faces && part.faces) {
      const float fw = float(cfg_.end_face_transmission - cfg_.body_transmission);
      detail::ConvexPolygon face;
      // The face at p (outward normal −d) faces the camera when d·w > 0; the far face when < 0.
      if (ddep > 1e-3 && detail::make_polygon(near_disc, face)) {
        detail::add_coverage(face, x0, y0, ss, -fw, A);
      }
      if (ddep < -1e-3 && std::isfinite(cyl.length) && detail::make_polygon(far_disc, face)) {
        detail::add_coverage(face, x0, y0, ss, -fw, A);
      }
    }

    // Blur stack. Level j is read only where a pixel's σ lies within [σ_{j−1}, σ_{j+1}], i.e. near
    // the part of the body whose depth gives those σ; it is blurred only over that part's bounding
    // box plus its blur reach (rect[j]; zero outside), so the stack costs about two blurs of the
    // body, not nlev.
    int nlev = 1;
    if (smax - smin > 0.2) {
      nlev = std::min(cfg_.max_blur_levels, int(std::ceil((smax - smin) / 0.5)) + 1);
    }
    std::vector<double> sig(nlev);
    std::vector<cv::Rect> rect(nlev);
    if (B_buf_.size() < std::size_t(nlev)) B_buf_.resize(nlev);
    std::vector<cv::Mat> B(nlev);
    for (int j = 0; j < nlev; ++j) {
      sig[j] = nlev == 1 ? 0.5 * (smin + smax) : smin + (smax - smin) * j / (nlev - 1);
    }
    const cv::Rect roi_rel(0, 0, rw, rh);
    auto blur_into = [&](int j, const cv::Rect& out_rect) {
      // Source: the output rect plus the blur reach, aligned to tiles for the pyramid factor.
      const int m = int(std::ceil(3.0 * sig[j])) + 2;
      const int sx0 = std::max(0, (out_rect.x - m) / T * T);
      const int sy0 = std::max(0, (out_rect.y - m) / T * T);
      const int sx1 = std::min(rw, (out_rect.br().x + m + T - 1) / T * T);
      const int sy1 = std::min(rh, (out_rect.br().y + m + T - 1) / T * T);
      const cv::Rect src_rect(sx0, sy0, sx1 - sx0, sy1 - sy0);
      detail::blur(A(src_rect), tmp_, sig[j]);
      B[j] = view(B_buf_[j], out_rect.width, out_rect.height);
      tmp_(out_rect - src_rect.tl()).copyTo(B[j]);
      rect[j] = out_rect;
    };
    if (nlev == 1) {
      blur_into(0, roi_rel);
    } else {
      constexpr int kSamples = 256;
      const Eigen::Vector2d hd = detail::disc_half_extent(cam, d, R);
      for (int j = 0; j < nlev; ++j) {
        const double lo = j > 0 ? sig[j - 1] : -1.0, hi = j + 1 < nlev ? sig[j + 1] : 1e300;
        double tlo = std::numeric_limits<double>::infinity(), thi = -tlo;
        for (int i = 0; i <= kSamples; ++i) {
          const double t = L * i / kSamples, st = sigma_at(t);
          if (st >= lo && st <= hi) {
            tlo = std::min(tlo, std::max(0.0, t - L / kSamples));
            thi = std::max(thi, std::min(L, t + L / kSamples));
          }
        }
        if (!(tlo <= thi)) continue;
        const Eigen::Vector2d c0 = cam.project(cyl.p + tlo * d), c1 = cam.project(cyl.p + thi * d);
        const int reach = int(std::ceil(3.0 * (j + 1 < nlev ? sig[j + 1] : sig[j]))) + 2;
        const cv::Rect out_rect =
            cv::Rect(cv::Point(int(std::floor(std::min(c0.x(), c1.x()) - hd.x())) - reach - x0,
                               int(std::floor(std::min(c0.y(), c1.y()) - hd.y())) - reach - y0),
                     cv::Point(int(std::ceil(std::max(c0.x(), c1.x()) + hd.x())) + reach + 1 - x0,
                               int(std::ceil(std::max(c0.y(), c1.y()) + hd.y())) + reach + 1 - y0)) &
            roi_rel;
        if (!out_rect.empty()) blur_into(j, out_rect);
      }
    }
    // Opacity O = Σ_j hat(q(t) − j)·B_j over each level's rect, with q the level coordinate
    // (σ(t) − σ_min)/(σ_max − σ_min)·(nlev − 1) tabulated along the axis, t the axial coordinate
    // of the body point a pixel projects onto (clamped to [0, L]).
    const cv::Rect roi_in = roi_img - cv::Point(x0, y0);  // image part of the ROI, ROI coordinates
    cv::Mat O;
    if (nlev == 1) {
      O = B[0](roi_in);
    } else {
      constexpr int kQ = 4096;
      std::vector<float> qtab(kQ + 1);
      for (int i = 0; i <= kQ; ++i) {
        qtab[i] = float(std::clamp((sigma_at(L * i / kQ) - smin) / (smax - smin) * (nlev - 1), 0.0,
                                   double(nlev - 1)));
      }
      O = view(O_buf_, rw, rh);
      O.setTo(0);
      const double a2 = a_img.squaredNorm();
      const bool along_view = !(a2 > 1e-18);
      const double tx = along_view ? 0.0 : a_img.x() / a2 / L * kQ;  // table index per px in x
      const double ty = along_view ? 0.0 : a_img.y() / a2 / L * kQ;
      const double t_end = (ddep >= 0 ? 0.0 : double(kQ));
      for (int j = 0; j < nlev; ++j) {
        const cv::Rect r = rect[j] & roi_in;
        if (r.empty()) continue;
        for (int ry = r.y; ry < r.y + r.height; ++ry) {
          const float* b = B[j].ptr<float>(ry - rect[j].y) - rect[j].x;
          float* op = O.ptr<float>(ry);
          const double yy = ry + y0 - p_img.y();
          double idx = along_view ? t_end : (r.x + x0 - p_img.x()) * tx + yy * ty;
          for (int rx = r.x; rx < r.x + r.width; ++rx, idx += tx) {
            const int i = int(std::clamp(idx, 0.0, double(kQ)) + 0.5);
            const float wgt = 1.0f - std::abs(qtab[i] - float(j));
            if (wgt > 0.0f) op[rx] += wgt * b[rx];
          }
        }
      }
      O = O(roi_in);
    }
    // work ·= clamp(1 − O, 0, 1)
    cv::Mat trans = view(T_buf_, roi_in.width, roi_in.height);
    cv::subtract(cv::Scalar(1.0), O, trans);
    cv::threshold(trans, trans, 1.0, 1.0, cv::THRESH_TRUNC);
    cv::max(trans, 0.0, trans);
    cv::Mat dst = fr.work(roi_img);
    cv::multiply(dst, trans, dst);
    fr.dirty.push_back(roi_img);
  }

  out.create(H, W, CV_8U);
  if (cfg_.noise_sigma_dn <= 0.0) {
    fr.work.convertTo(out, CV_8U);
    return;
  }
  // Noise + rounding in one pass per row, leaving the work frame clean for the next call.
  const auto& pool = detail::noise_pool();
  std::seed_seq sq{std::uint32_t(seed), std::uint32_t(seed >> 32), std::uint32_t(camera)};
  std::mt19937_64 gen(sq);
  const std::uint64_t span = pool.size() - std::size_t(W);
  cv::Mat row = view(tmp_, W, 1);
  for (int y = 0; y < H; ++y) {
    const cv::Mat n(1, W, CV_32F, const_cast<float*>(pool.data() + (gen() % span)));
    cv::scaleAdd(n, cfg_.noise_sigma_dn, fr.work.row(y), row);
    cv::Mat dst = out.row(y);
    row.convertTo(dst, CV_8U);
  }
}

cv::Mat render(const Rig& rig, int camera, std::uint64_t seed) {
  thread_local std::unique_ptr<Renderer> r;
  const RenderConfig& c = rig.config().render;
  const auto same = [](const RenderConfig& a, const RenderConfig& b) {
    return a.supersample == b.supersample && a.background_dn == b.background_dn &&
           a.vignetting == b.vignetting && a.gradient == b.gradient &&
           a.body_transmission == b.body_transmission &&
           a.end_face_transmission == b.end_face_transmission &&
           a.draw_end_faces == b.draw_end_faces && a.noise_sigma_dn == b.noise_sigma_dn &&
           a.psf_sigma_px == b.psf_sigma_px && a.max_blur_levels == b.max_blur_levels;
  };
  if (!r || !same(r->config(), c)) r = std::make_unique<Renderer>(c);
  return r->render(rig, camera, seed);
}

}  // namespace neuroservo::sim
