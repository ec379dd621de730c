#include "neuroservo/vision/features.hpp"

#include "neuroservo/vision/detail/feature_stages.hpp"

#include <algorithm>
#include <cmath>
#include <optional>
#include <stdexcept>

namespace neuroservo::vision {

namespace {

using detail::num;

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

/// Both objects unreliable for one reason (nothing to measure in the frame).
Features& unreliable(Features& out, const std::string& why) {
  for (auto& o : out.object) {
    o.reliable = false;
    o.reason = why;
  }
  return out;
}

}  // namespace

cv::Mat FeatureExtractor::flatten(const cv::Mat& frame) const {
  check_frame(frame);
  return detail::flatten(frame, p_);
}

Features FeatureExtractor::extract(const cv::Mat& frame, const Features* previous) const {
  // The steps of features.hpp's pipeline, each a function of detail/feature_stages.hpp.
  Features out;
  detail::EdgeMap m;
  m.flat = flatten(frame);  // 1. background flattening
  const std::optional<detail::Levels> levels = detail::find_levels(m.flat, p_);  // 2. threshold
  if (!levels) return unreliable(out, "no dark silhouette in the frame");
  m.levels = *levels;
  out.body_level = m.levels.body;
  const cv::Rect all(0, 0, m.flat.cols, m.flat.rows);
  m.points = detail::edge_points(m.flat, m.levels.edge, all);  // 3. sub-pixel edge points
  if (m.points.size() < 8) return unreliable(out, "no silhouette edges in the frame");
  const std::vector<detail::Line> lines = detail::find_lines(m.points, p_);  // 4. lines
  for (const detail::Line& l : lines) out.lines.push_back(detail::edge_line(l));
  std::vector<detail::Band> bands = detail::find_objects(m, lines, p_);  // 5. objects
  // 7. identity and direction, measuring the end faces (6) of the assignment it settles on.
  detail::find_free_ends(m, bands, p_);
  const Features* hint = detail::tracking_hint(previous);
  const detail::Identities id = detail::assign_identities(m, bands, hint, p_);
  out.object = detail::measure_objects(m, bands, id.band, id.ambiguous, hint, p_);
  if (id.ambiguous) {
    out.identity_ambiguous = true;
    out.swapped = detail::measure_objects(m, bands, {id.band[1], id.band[0]}, true, hint, p_);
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
  auto usable = [](const ObjectFeatures& o) { return o.reliable || o.reason == detail::kAmbiguous; };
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
      if (o.reason == detail::kAmbiguous) {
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
