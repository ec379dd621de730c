#include "neuroservo/regions/visual_cortex.hpp"

#include "checks.hpp"

#include <neuroservo/geometry/features.hpp>

#include <Eigen/Dense>
#include <cmath>
#include <stdexcept>
#include <string>

namespace neuroservo::regions {

namespace {
const Calibration& validated(const Calibration& c) {
  c.validate();
  return c;
}
}  // namespace

VisualCortexTeacher::VisualCortexTeacher(const Calibration& calibration, const Params& params)
    : cal_(validated(calibration)), tracker_(cal_, params.tracking()) {
  set_params(params);
}

ViewTracker::Params VisualCortexTeacher::Params::tracking() const {
  ViewTracker::Params t;
  t.hidden_motion = hidden_motion;
  t.max_extrapolation_steps = max_extrapolation_steps;
  t.gate_px = gate_px;
  t.gate_growth_px = gate_growth_px;
  return t;
}

const io::Table<VisualCortexTeacher::Params>& VisualCortexTeacher::Params::table() {
  using P = Params;
  const io::Table<ViewTracker::Params>& tracking = ViewTracker::Params::table();
  static const io::Table<P> t{
      "VisualCortexTeacher::Params",
      {{&P::identity_max_mismatch_um, {"identity_max_mismatch_um", io::positive(), "µm",
                                       "cross-view identity tolerance"}},
       // The extractor checks it again (vision::FeatureExtractor): its own declaration.
       {[](P& p) -> double& { return p.extractor.smooth_sigma_px; },
        {"smooth_sigma_px", io::in(0, 10), "px", "FeatureExtractor pre-smoothing"}},
       // The tracking rule's keys with its declarations (ViewTracker::Params::table()).
       {&P::hidden_motion, tracking.spec<std::string>("hidden_motion")},
       {&P::gate_px, tracking.spec<double>("gate_px")},
       {&P::gate_growth_px, tracking.spec<double>("gate_growth_px")},
       {io::check_only, &P::max_extrapolation_steps, tracking.spec<int>("max_extrapolation_steps")},
       {io::check_only, &P::min_line_sin,
        {"min_line_sin", io::in(0, 1), "", "axis line steep enough to fix u"}},
       {&P::line_alpha_gate_rad, {"line_alpha_gate_rad", io::in(0, M_PI), "rad",
                                  "a hidden view's body line agrees with its track (0: always used)"}},
       {io::check_only, &P::held_agreement_px,
        {"held_agreement_px", io::non_negative(), "px", "seen vs placed end face (0: unchecked)"}}}};
  return t;
}

void VisualCortexTeacher::set_params(const Params& params) {
  Params::table().check(params);
  std::array<vision::FeatureExtractor, 2> ex;
  for (int c = 0; c < 2; ++c) {
    vision::FeatureExtractor::Params p = params.extractor;
    if (params.use_known_geometry) {
      const double k = cal_.px_per_um(c);
      for (int o = 0; o < 2; ++o) {
        p.expected_radius_px[o] = cal_.radius_um[o] * k;
        p.max_length_px[o] = std::isfinite(cal_.length_um[o]) ? 1.05 * cal_.length_um[o] * k : 0.0;
      }
    }
    ex[c] = vision::FeatureExtractor(p);  // validates, naming the field
  }
  extractors_ = ex;
  tracker_.set_params(params.tracking());
  params_ = params;
}

void VisualCortexTeacher::reset() {
  last_ = {};
  raw_ = {};
  tracker_.reset();
}

void VisualCortexTeacher::place_hidden_end_faces(std::array<vision::Features, 2>& f) const {
  const Eigen::Matrix<double, 3, 4> J_pinv =
      (cal_.J_u.transpose() * cal_.J_u).inverse() * cal_.J_u.transpose();
  for (int o = 0; o < 2; ++o) {
    if (!std::isfinite(cal_.length_um[o])) continue;
    // α of both views from the bodies' long edges (found with the expected radius, not merged).
    bool have = true;
    Eigen::Vector4d ca;
    for (int c = 0; c < 2; ++c) {
      const auto& of = f[c].object[o];
      const double r_exp = cal_.radius_um[o] * cal_.px_per_um(c);
      have = have && !f[c].identity_ambiguous && std::abs(of.radius_px - r_exp) <= 0.1 * r_exp;
      ca.segment<2>(2 * c) = Eigen::Vector2d(std::cos(of.alpha_rad), std::sin(of.alpha_rad));
    }
    if (!have) continue;
    // d exactly: J_c·d must be parallel to view c's direction, i.e. normal to n_c = (−sin, cos):
    // d ⟂ J_1ᵀn_1 and d ⟂ J_2ᵀn_2 (eq. 10's J_u†·c is only near it: the views' projected lengths
    // differ, and that length is what places the end face here).
    const Eigen::Vector3d g1 = cal_.J_u.block<2, 3>(0, 0).transpose() * Eigen::Vector2d(-ca[1], ca[0]);
    const Eigen::Vector3d g2 = cal_.J_u.block<2, 3>(2, 0).transpose() * Eigen::Vector2d(-ca[3], ca[2]);
    const double L = cal_.length_um[o];
    auto Jof = [&](int c) { return Eigen::Matrix<double, 2, 3>(cal_.J_u.block<2, 3>(2 * c, 0)); };
    auto view_axis = [&](int c) { return geometry::view_axis(cal_.J_u, c); };
    // Centre of view c's held end for axis d: the far disc's outline depth along the axis is
    // b = r·|d·w| (w: the view axis, normal to both rows of J_c).
    auto held_centre = [&](int c, const Eigen::Vector3d& d) {
      const auto& of = f[c].object[o];
      const Eigen::Vector2d dir = ca.segment<2>(2 * c);
      return Eigen::Vector2d(of.held_mean_uv -
                             of.radius_px * std::abs(d.dot(view_axis(c))) * of.held_mean_g * dir);
    };
    const std::array<bool, 2> face_seen = {f[0].object[o].reliable, f[1].object[o].reliable};
    // Puts view c's end face at its held end − L·J_c·d (or checks a seen one against that).
    auto place = [&](int c, const Eigen::Vector3d& d) {
      auto& of = f[c].object[o];
      if (!of.held_found) return;
      const Eigen::Vector2d body = Jof(c) * d * L;
      // The views must agree on the direction (else an α is wrong): within ~2.5°.
      const Eigen::Vector2d dir = ca.segment<2>(2 * c);
      if (!(body.normalized().dot(dir) > 0.999)) return;
      const Eigen::Vector2d placed = held_centre(c, d) - body;
      if (of.reliable) {
        // Both seen: they must agree. Where they do not, the end face was most likely fitted to
        // the other body's outline (the tips touching in this view): the rigid body wins, or,
        // with held_conflict_use_held off, the view is left unreliable.
        const double tol = std::max(params_.held_agreement_px, 0.06 * of.radius_px);
        if (params_.held_agreement_px <= 0 || (placed - of.uv).norm() <= tol) return;
        if (!params_.held_conflict_use_held) {
          of.reliable = false;
          of.reason = "end face disagrees with the held end and the body's length";
          return;
        }
      }
      of.uv = placed;
      of.reliable = true;
      of.reason.clear();
    };
    Eigen::Vector3d d = g1.cross(g2);
    if (d.norm() > 0.05 * g1.norm() * g2.norm()) {
      d.normalize();
      if ((J_pinv * ca).dot(d) < 0) d = -d;
      for (int c = 0; c < 2; ++c) place(c, d);
      continue;
    }
    // A nearly level axis: both α say only that, not its heading. Where the other view sees both
    // ends, its body vector J_oc·d·L fixes d (the part along oc's view axis from |d| = 1, its sign
    // from view c's direction): place view c's hidden end face from that.
    for (int c = 0; c < 2; ++c) {
      const int oc = 1 - c;
      if (face_seen[c] || !face_seen[oc] || !f[oc].object[o].held_found || !f[c].object[o].held_found)
        continue;
      const Eigen::Matrix<double, 2, 3> J = Jof(oc);
      const Eigen::Matrix<double, 3, 2> J_plus = J.transpose() * (J * J.transpose()).inverse();
      const Eigen::Vector3d w = view_axis(oc);
      const Eigen::Vector2d dir_c = ca.segment<2>(2 * c);
      Eigen::Vector3d e = Eigen::Vector3d::Zero();
      bool ok = true;
      for (int it = 0; it < 2 && ok; ++it) {  // b depends on d: refine once
        const Eigen::Vector2d held = it == 0 ? f[oc].object[o].held_uv : held_centre(oc, e);
        const Eigen::Vector3d d0 = J_plus * ((held - f[oc].object[o].uv) / L);
        const double along = std::sqrt(std::max(0.0, 1.0 - d0.squaredNorm()));
        const Eigen::Vector3d dp = d0 + along * w, dm = d0 - along * w;
        const double sp = (Jof(c) * dp).dot(dir_c), sm = (Jof(c) * dm).dot(dir_c);
        ok = std::max(sp, sm) > 0 && d0.norm() < 1.05;
        e = (sp >= sm ? dp : dm).normalized();
      }
      if (ok) place(c, e);
    }
  }
}

VisualState VisualCortexTeacher::step(const cv::Mat& frame1, const cv::Mat& frame2) {
  std::array<vision::Features, 2> f;
  const cv::Mat* frames[2] = {&frame1, &frame2};
  for (int c = 0; c < 2; ++c) {
    const vision::Features* hint = last_[c] ? &*last_[c] : nullptr;
    f[c] = extractors_[c].extract(*frames[c], hint);
  }
  vision::VerticalCalibration vc;
  for (int c = 0; c < 2; ++c) {
    vc.v0_px[c] = cal_.v0_px[c];
    vc.px_per_um[c] = cal_.px_per_um(c);
  }
  vc.max_mismatch_um = params_.identity_max_mismatch_um;
  vision::resolve_identities(f[0], f[1], vc);
  if (params_.end_from_held_end) place_hidden_end_faces(f);
  raw_ = {f[0], f[1]};

  VisualState out;
  // Measurements (u, v, α) and the extractor's verdict, per object and camera (idx = 2o + c; the
  // same object's other view is idx ^ 1).
  std::array<Eigen::Vector3d, 4> meas;
  for (int o = 0; o < 2; ++o) {
    for (int c = 0; c < 2; ++c) {
      const auto& of = f[c].object[o];
      meas[task::view(o, c)] = Eigen::Vector3d(of.uv.x(), of.uv.y(), of.alpha_rad);
      out.valid[task::view(o, c)] = of.reliable && !f[c].identity_ambiguous;
    }
  }
  out.x = tracker_.track(meas, out.valid);
  for (int idx = 0; idx < 4; ++idx)
    if (out.valid[idx]) out.radius_px[idx] = f[idx % 2].object[idx / 2].radius_px;
  for (int o = 0; o < 2; ++o) {
    for (int c = 0; c < 2; ++c) {
      const int idx = task::view(o, c);
      if (out.valid[idx]) continue;
      // Height from the other view, if that one sees the object.
      const bool hv = tracker_.height_from_other_view(out.x, out.valid, o, c);
      const double v_other = out.x.v(o, c);
      // The body was found but its end face is hidden: its long edges still give α and the axis
      // line exactly (the end-face centre lies on it, whatever hides the face). The estimate is
      // put on that line: at the other view's height where the line is steep enough for it
      // (|sin α| >= min_line_sin), else at the foot of the extrapolated point.
      const auto& of = f[c].object[o];
      const double r_exp = cal_.radius_um[o] * cal_.px_per_um(c);  // a merged band is no axis
      if (f[c].identity_ambiguous || !(std::abs(of.radius_px - r_exp) <= 0.1 * r_exp) ||
          !std::isfinite(out.x.u(o, c)))
        continue;
      if (params_.line_alpha_gate_rad > 0 && std::isfinite(out.x.alpha(o, c)) &&
          std::abs(std::remainder(of.alpha_rad - out.x.alpha(o, c), 2 * M_PI)) >
              params_.line_alpha_gate_rad)
        continue;  // a merged band, not this body's axis: keep the moved estimate
      const Eigen::Vector2d dir(std::cos(of.alpha_rad), std::sin(of.alpha_rad));
      const Eigen::Vector2d e(out.x.u(o, c), out.x.v(o, c));
      Eigen::Vector2d q = of.uv + dir * dir.dot(e - of.uv);
      if (hv && std::abs(dir.y()) >= params_.min_line_sin) {
        q = of.uv + dir * ((v_other - of.uv.y()) / dir.y());
      }
      out.x.u(o, c) = q.x();
      out.x.v(o, c) = q.y();
      out.x.alpha(o, c) = of.alpha_rad;
    }
  }
  tracker_.published(out.x);
  // Keep a camera's result as the next hint only when its objects were found reliably; an
  // unreliable result would hand a wrong identity to the next frame.
  for (int c = 0; c < 2; ++c) {
    if (f[c].object[0].reliable || f[c].object[1].reliable) last_[c] = f[c];
  }
  return out;
}

}  // namespace neuroservo::regions
