#include "neuroservo/regions/view_tracker.hpp"

#include <Eigen/Dense>
#include <cmath>

namespace neuroservo::regions {

const io::Table<ViewTracker::Params>& ViewTracker::Params::table() {
  using P = Params;
  static const io::Table<P> t{
      "ViewTracker::Params",
      {{&P::hidden_motion, {"hidden_motion", P::kHiddenMotionValues,
                            "how a view it cannot see moves"}},
       {&P::gate_px, {"gate_px", io::in(0, 1000), "px", "innovation gate (0: off)"}},
       {&P::gate_growth_px, {"gate_growth_px", io::in(0, 1000), "px",
                             "the gate's growth per unseen step"}},
       {io::check_only, &P::max_extrapolation_steps,
        {"max_extrapolation_steps", io::in(0, 1000), "", "velocity extrapolation before a hold"}},
       {&P::view_agreement_px, {"view_agreement_px", io::in(0, 1000), "px",
                                "largest height disagreement of an object's two views (0: off)"}}}};
  return t;
}

ViewTracker::ViewTracker(const Calibration& calibration, const Params& params)
    : cal_(calibration) {
  for (int c = 0; c < 2; ++c) {
    // Least 3-D motion seen by the other camera, J_oc⁺ = J_ocᵀ(J_oc J_ocᵀ)⁻¹, as camera c sees it.
    const Eigen::Matrix<double, 2, 3> Jc = cal_.J_u.block<2, 3>(2 * c, 0);
    const Eigen::Matrix<double, 2, 3> Jo = cal_.J_u.block<2, 3>(2 * (1 - c), 0);
    transfer_[c] = Jc * Jo.transpose() * (Jo * Jo.transpose()).inverse();
  }
  set_params(params);
}

void ViewTracker::set_params(const Params& params) {
  Params::table().check(params);
  params_ = params;
}

void ViewTracker::reset() { tracks_ = {}; }

std::optional<Eigen::Vector3d> ViewTracker::moved_with_other_view(
    int idx, bool other_seen, const std::array<Eigen::Vector3d, 4>& meas) const {
  const Track& tr = tracks_[idx];
  if (!tr.last || !tr.other_at_last || !other_seen) return std::nullopt;
  Eigen::Vector3d e = *tr.last;
  e.head<2>() += transfer_[idx % 2] * (meas[idx ^ 1].head<2>() - *tr.other_at_last);
  return e;
}

std::optional<Eigen::Vector3d> ViewTracker::prediction(int idx,
                                                       const std::array<Eigen::Vector3d, 4>& meas,
                                                       const task::ViewFlags& reliable) const {
  const Track& tr = tracks_[idx];
  if (!tr.last) return std::nullopt;
  Eigen::Vector3d pred = *tr.last;
  if (params_.hidden_motion == "other_view") {
    // Seen one step ago: it moves on as it moved (the one-step velocity also has the part the
    // other camera cannot see); else as the estimate would have it.
    if (tr.age == 1 && tr.velocity) pred += *tr.velocity;
    else if (auto e = moved_with_other_view(idx, reliable[idx ^ 1], meas)) pred = *e;
    else if (tr.published) pred = *tr.published;
  } else if (tr.velocity) {
    pred += *tr.velocity * static_cast<double>(std::min(tr.age, params_.max_extrapolation_steps));
  }
  return pred;
}

task::StateX ViewTracker::track(const std::array<Eigen::Vector3d, 4>& meas, task::ViewFlags& valid) {
  const task::ViewFlags reliable = valid;
  std::array<std::optional<Eigen::Vector3d>, 4> pred;
  for (int idx = 0; idx < 4; ++idx) pred[idx] = prediction(idx, meas, reliable);
  auto innovation = [&](int idx) -> double {
    return pred[idx] ? (meas[idx].head<2>() - pred[idx]->head<2>()).norm() : INFINITY;
  };
  // Which of two disagreeing views moved off its own track: not the prediction above, which
  // moves a view with its other view, the one that may be misread.
  auto own_innovation = [&](int idx) -> double {
    const Track& tr = tracks_[idx];
    if (!tr.last) return INFINITY;
    Eigen::Vector3d e = tr.published ? *tr.published : *tr.last;
    if (tr.age == 1 && tr.velocity) e = *tr.last + *tr.velocity;
    return (meas[idx].head<2>() - e.head<2>()).norm();
  };
  if (params_.view_agreement_px > 0) {
    // z of a view (v_c = v0_c − k_c z); differences in camera 1's px.
    auto z_of = [&](int cam, double v) { return (cal_.v0_px[cam] - v) / cal_.px_per_um(cam); };
    for (int o = 0; o < 2; ++o) {
      const int i0 = task::view(o, 0), i1 = task::view(o, 1);
      if (reliable[i0] && reliable[i1]) {
        const double dz = z_of(0, meas[i0][1]) - z_of(1, meas[i1][1]);
        if (!(std::abs(dz) * cal_.px_per_um(0) > params_.view_agreement_px)) continue;
        const double e0 = own_innovation(i0), e1 = own_innovation(i1);
        // The one farther from where its track expects it; both where neither can tell.
        if (!(e0 < e1)) valid[i0] = false;
        if (!(e1 < e0)) valid[i1] = false;
        continue;
      }
      // One view reliable and new (no track), its other view unreliable now but tracked: the
      // new one must agree with the height that track holds, or it is not taken (a first
      // answer that contradicts what the other camera last saw is the misread one).
      for (const auto& [i, j] : {std::pair{i0, i1}, std::pair{i1, i0}}) {
        if (!reliable[i] || reliable[j] || tracks_[i].last || !tracks_[j].last) continue;
        const Track& tj = tracks_[j];
        const double vj = tj.published ? (*tj.published)[1] : (*tj.last)[1];
        const double dz = z_of(i % 2, meas[i][1]) - z_of(j % 2, vj);
        if (std::abs(dz) * cal_.px_per_um(0) > params_.view_agreement_px) valid[i] = false;
      }
    }
  }
  for (int idx = 0; idx < 4; ++idx) {
    if (!valid[idx] || !pred[idx] || params_.gate_px <= 0) continue;
    const double gate = params_.gate_px + params_.gate_growth_px * tracks_[idx].age;
    if (innovation(idx) > gate) valid[idx] = false;
  }
  for (int idx = 0; idx < 4; ++idx) {
    if (!valid[idx]) continue;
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
    tr.other_at_last =
        valid[idx ^ 1] ? std::optional<Eigen::Vector2d>(meas[idx ^ 1].head<2>()) : std::nullopt;
  }
  const bool other_view = params_.hidden_motion == "other_view";
  task::StateX x = task::StateX::unknown();
  for (int o = 0; o < 2; ++o) {
    for (int c = 0; c < 2; ++c) {
      const int idx = task::view(o, c);
      Track& tr = tracks_[idx];
      ++tr.age;  // now: steps since `last` as of the next call
      if (!tr.last) continue;  // never accepted: NaN
      Eigen::Vector3d e = *tr.last;
      if (!valid[idx]) {
        if (other_view) {
          if (auto moved = moved_with_other_view(idx, valid[idx ^ 1], meas)) e = *moved;
          else if (tr.published) e = *tr.published;
        } else if (tr.velocity) {
          e += *tr.velocity *
               static_cast<double>(std::min(tr.age - 1, params_.max_extrapolation_steps));
        }
      }
      x.u(o, c) = e[0];
      x.v(o, c) = e[1];
      x.alpha(o, c) = std::remainder(e[2], 2 * M_PI);
    }
  }
  return x;
}

bool ViewTracker::height_from_other_view(task::StateX& x, const task::ViewFlags& valid, int o,
                                         int c) const {
  const int oc = 1 - c;
  if (valid[task::view(o, c)] || !valid[task::view(o, oc)]) return false;
  // z = (v0_o − v_o)/k_o, v_c = v0_c − k_c z.
  const double z = (cal_.v0_px[oc] - x.v(o, oc)) / cal_.px_per_um(oc);
  x.v(o, c) = cal_.v0_px[c] - cal_.px_per_um(c) * z;
  return true;
}

void ViewTracker::published(const task::StateX& x) {
  for (int o = 0; o < 2; ++o) {
    for (int c = 0; c < 2; ++c) {
      const Eigen::Vector3d e(x.u(o, c), x.v(o, c), x.alpha(o, c));
      if (e.allFinite()) tracks_[task::view(o, c)].published = e;
    }
  }
}

}  // namespace neuroservo::regions
