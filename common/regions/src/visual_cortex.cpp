#include "neuroservo/regions/visual_cortex.hpp"

#include "checks.hpp"

#include <neuroservo/geometry/features.hpp>

#include <Eigen/Dense>
#include <cmath>
#include <stdexcept>
#include <string>

namespace neuroservo::regions {

VisualCortexTeacher::VisualCortexTeacher(const Calibration& calibration, const Params& params)
    : cal_(calibration) {
  cal_.validate();
  set_params(params);
}

const io::Table<VisualCortexTeacher::Params>& VisualCortexTeacher::Params::table() {
  using P = Params;
  static const io::Table<P> t{
      "VisualCortexTeacher::Params",
      {{&P::identity_max_mismatch_um, {"identity_max_mismatch_um", io::positive(), "µm",
                                       "cross-view identity tolerance"}},
       // The extractor checks it again (vision::FeatureExtractor): its own declaration.
       {[](P& p) -> double& { return p.extractor.smooth_sigma_px; },
        {"smooth_sigma_px", io::in(0, 10), "px", "FeatureExtractor pre-smoothing"}},
       {&P::hidden_motion, {"hidden_motion", P::kHiddenMotionValues,
                            "how a view it cannot see moves"}},
       {&P::gate_px, {"gate_px", io::in(0, 1000), "px", "innovation gate (0: off)"}},
       {&P::gate_growth_px, {"gate_growth_px", io::in(0, 1000), "px",
                             "the gate's growth per unseen step"}},
       {io::check_only, &P::max_extrapolation_steps,
        {"max_extrapolation_steps", io::in(0, 1000), "", "velocity extrapolation before a hold"}},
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
  for (int c = 0; c < 2; ++c) {
    // Least 3-D motion seen by the other camera, J_oc⁺ = J_ocᵀ(J_oc J_ocᵀ)⁻¹, as camera c sees it.
    const Eigen::Matrix<double, 2, 3> Jc = cal_.J_u.block<2, 3>(2 * c, 0);
    const Eigen::Matrix<double, 2, 3> Jo = cal_.J_u.block<2, 3>(2 * (1 - c), 0);
    transfer_[c] = Jc * Jo.transpose() * (Jo * Jo.transpose()).inverse();
  }
  params_ = params;
}

void VisualCortexTeacher::reset() {
  last_ = {};
  raw_ = {};
  tracks_ = {};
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
  const bool other_view = params_.hidden_motion == "other_view";
  // Measurements (u, v, α) and the extractor's verdict, per object and camera (idx = 2o + c; the
  // same object's other view is idx ^ 1).
  std::array<Eigen::Vector3d, 4> meas;
  std::array<bool, 4> reliable{};
  for (int o = 0; o < 2; ++o) {
    for (int c = 0; c < 2; ++c) {
      const auto& of = f[c].object[o];
      meas[task::view(o, c)] = Eigen::Vector3d(of.uv.x(), of.uv.y(), of.alpha_rad);
      reliable[task::view(o, c)] = of.reliable && !f[c].identity_ambiguous;
    }
  }
  // hidden_motion "other_view": where view idx would be now, moved as its other view moved since
  // idx was last measured (when that view is seen now, per `other_seen`).
  auto moved_with_other_view = [&](int idx, bool other_seen) -> std::optional<Eigen::Vector3d> {
    const Track& tr = tracks_[idx];
    if (!tr.last || !tr.other_at_last || !other_seen) return std::nullopt;
    Eigen::Vector3d e = *tr.last;
    e.head<2>() += transfer_[idx % 2] * (meas[idx ^ 1].head<2>() - *tr.other_at_last);
    return e;
  };
  for (int idx = 0; idx < 4; ++idx) {
    out.valid[idx] = reliable[idx];
    const Track& tr = tracks_[idx];
    if (out.valid[idx] && tr.last && params_.gate_px > 0) {
      Eigen::Vector3d pred = *tr.last;
      if (other_view) {
        // Seen one step ago: it moves on as it moved (the one-step velocity also has the part
        // the other camera cannot see); else as the estimate would have it.
        if (tr.age == 1 && tr.velocity) pred += *tr.velocity;
        else if (auto e = moved_with_other_view(idx, reliable[idx ^ 1])) pred = *e;
        else if (tr.published) pred = *tr.published;
      } else if (tr.velocity) {
        pred += *tr.velocity * static_cast<double>(std::min(tr.age, params_.max_extrapolation_steps));
      }
      const double gate = params_.gate_px + params_.gate_growth_px * tr.age;
      if ((meas[idx].head<2>() - pred.head<2>()).norm() > gate) out.valid[idx] = false;
    }
  }
  for (int idx = 0; idx < 4; ++idx) {
    if (!out.valid[idx]) continue;
    Track& tr = tracks_[idx];
    const Eigen::Vector3d& m = meas[idx];
    if (tr.last && tr.age == 1) {
      // Image velocity, smoothed over consecutive measurements (one step's difference is
      // noisy, and it is multiplied by up to max_extrapolation_steps).
      Eigen::Vector3d v = m - *tr.last;
      v[2] = std::remainder(v[2], 2 * M_PI);
      tr.velocity = tr.velocity ? Eigen::Vector3d(0.5 * (*tr.velocity + v)) : v;
    } else {
      tr.velocity.reset();
    }
    tr.last = m;
    tr.age = 0;
    tr.other_at_last = out.valid[idx ^ 1] ? std::optional<Eigen::Vector2d>(meas[idx ^ 1].head<2>())
                                          : std::nullopt;
    out.radius_px[idx] = f[idx % 2].object[idx / 2].radius_px;
  }
  for (int o = 0; o < 2; ++o) {
    for (int c = 0; c < 2; ++c) {
      const int idx = task::view(o, c);
      Track& tr = tracks_[idx];
      ++tr.age;  // now: steps since `last` as of the next call
      if (!tr.last) continue;  // never seen: NaN
      Eigen::Vector3d e = *tr.last;
      if (!out.valid[idx]) {
        if (other_view) {
          if (auto moved = moved_with_other_view(idx, out.valid[idx ^ 1])) e = *moved;
          else if (tr.published) e = *tr.published;
        } else if (tr.velocity) {
          e += *tr.velocity *
               static_cast<double>(std::min(tr.age - 1, params_.max_extrapolation_steps));
        }
      }
      out.x.u(o, c) = e[0];
      out.x.v(o, c) = e[1];
      out.x.alpha(o, c) = std::remainder(e[2], 2 * M_PI);
    }
  }
  for (int o = 0; o < 2; ++o) {
    for (int c = 0; c < 2; ++c) {
      const int oc = 1 - c;
      const int idx = task::view(o, c);
      if (out.valid[idx]) continue;
      const double* hv = nullptr;  // height from the other view, if that one sees the object
      double v_other = 0.0;
      if (out.valid[2 * o + oc]) {
        // z = (v0_o − v_o)/k_o, v_c = v0_c − k_c z.
        const double z = (cal_.v0_px[oc] - out.x.v(o, oc)) / cal_.px_per_um(oc);
        v_other = cal_.v0_px[c] - cal_.px_per_um(c) * z;
        hv = &v_other;
        out.x.v(o, c) = v_other;
      }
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
        q = of.uv + dir * ((*hv - of.uv.y()) / dir.y());
      }
      out.x.u(o, c) = q.x();
      out.x.v(o, c) = q.y();
      out.x.alpha(o, c) = of.alpha_rad;
    }
  }
  for (int o = 0; o < 2; ++o) {
    for (int c = 0; c < 2; ++c) {
      const int idx = task::view(o, c);
      const Eigen::Vector3d e(out.x.u(o, c), out.x.v(o, c), out.x.alpha(o, c));
      if (e.allFinite()) tracks_[idx].published = e;
    }
  }
  // Keep a camera's result as the next hint only when its objects were found reliably; an
  // unreliable result would hand a wrong identity to the next frame.
  for (int c = 0; c < 2; ++c) {
    if (f[c].object[0].reliable || f[c].object[1].reliable) last_[c] = f[c];
  }
  return out;
}

}  // namespace neuroservo::regions
