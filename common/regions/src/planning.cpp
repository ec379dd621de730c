#include "neuroservo/regions/planning.hpp"

#include "checks.hpp"

#include <neuroservo/control/saturation.hpp>
#include <neuroservo/geometry/features.hpp>

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace neuroservo::regions {

Eigen::Matrix2d alpha_jacobian(const Eigen::Matrix<double, 4, 3>& J_u, const Eigen::Vector3d& d) {
  if (!d.allFinite() || d.norm() < 1e-12)
    throw std::invalid_argument("alpha_jacobian: axis d must be finite and non-zero");
  const Eigen::Vector3d n = d.normalized();
  const double yaw = std::atan2(n.y(), n.x());
  const double pitch = std::asin(std::clamp(n.z(), -1.0, 1.0));
  const double cy = std::cos(yaw), sy = std::sin(yaw), cp = std::cos(pitch), sp = std::sin(pitch);
  Eigen::Matrix<double, 3, 2> dd;  // ∂d/∂(yaw, pitch)
  dd << -cp * sy, -sp * cy, cp * cy, -sp * sy, 0.0, cp;
  Eigen::Matrix2d J;
  for (int i = 0; i < 2; ++i) {
    const Eigen::RowVector3d ru = J_u.row(2 * i), rv = J_u.row(2 * i + 1);
    const double a = ru.dot(n), b = rv.dot(n), q = a * a + b * b;
    if (q < 1e-12 * (ru.squaredNorm() + rv.squaredNorm()))
      throw std::invalid_argument("alpha_jacobian: axis along camera " + std::to_string(i + 1) +
                                  "'s view axis (alpha undefined)");
    J.row(i) = ((a * rv - b * ru) / q) * dd;
  }
  return J;
}

PlanningTeacher::PlanningTeacher(const Calibration& calibration, const Params& params)
    : cal_(calibration) {
  cal_.validate();
  set_params(params);
}

const io::Table<PlanningParams>& PlanningParams::table() {
  using P = PlanningParams;
  const io::Range steps = io::in(0, 10000);
  const auto& task_table = task::TaskParams::table();
  static const io::Table<P> t{
      "PlanningTeacher::Params",
      {{&P::saturation, {"saturation", P::kSaturationValues, "how eq. 19 bounds tau_p1 + tau_p2"}},
       {&P::blind_policy, {"blind_policy", P::kBlindPolicyValues,
                           "attraction of an object a camera does not see"}},
       {&P::hidden_partner, {"hidden_partner", P::kHiddenPartnerValues,
                             "attraction while the other object is seen by no camera"}},
       {&P::hidden_partner_band_um, {"hidden_partner_band_um", io::in(0, 1e6), "µm",
                                     "hidden_partner applies within s_T + this"}},
       {&P::max_blind_steps, {"max_blind_steps", steps, "",
                              "no attraction for an object unreliable longer"}},
       {&P::stall_steps, {"stall_steps", steps, "",
                          "retreat when an object is seen by no camera longer (0: never)"}},
       {&P::retreat_steps, {"retreat_steps", io::in(1, 10000), "", "steps a retreat lasts"}},
       {&P::retreat_drive, {"retreat_drive", io::in(0, 1e6), "", "drive of each object while retreating"}},
       {&P::max_retreats, {"max_retreats", steps, "",
                           "retreats in a row before both objects are seen again"}},
       {&P::retreat_along, {"retreat_along", P::kRetreatAlongValues, "retreat direction"}},
       {&P::boundary_attraction, {"boundary_attraction", P::kBoundaryAttractionValues,
                                  "attraction near the other object"}},
       {&P::boundary_band_um, {"boundary_band_um", io::in(0, 1e6), "µm",
                               "near: within s_T + this of a predicted distance"}},
       {io::check_only, &P::s_T, task_table.spec<double>("s_T")},  // set from task/goal
       {io::check_only, &P::tau_max, task_table.spec<double>("tau_max")},
       {io::check_only, &P::alpha_jacobian, {"alpha_jacobian", P::kAlphaJacobianValues,
                                             "which angle Jacobian eq. 16 uses"}},
       {io::check_only, &P::damping, {"damping", io::in(0, 10), "rad/rad",
                                      "damped inverse of the angle Jacobian"}}}};
  return t;
}

void PlanningTeacher::set_params(const Params& params) {
  Params::table().check(params);
  // The translation rows of eq. 16 depend on ᶜᵘJ_w only; the rotation block the library would
  // use is replaced in step(), so any rank-2 ᶜᵅJ_w does for its construction.
  control::ImageJacobians J;
  J.Ju = cal_.J_u;
  J.Jalpha = Eigen::Matrix2d::Identity();
  control::PredictiveParams pp = params.gains.predictive_params({params.s_T, params.tau_max}, params.R_m);
  // Both validate the gains (naming the field) before anything changes.
  control::AttractionPlanner att(params.gains.attraction_params(J));
  control::PredictiveRepulsion pred(pp);
  attraction_.emplace(std::move(att));
  predictive_.emplace(std::move(pred));
  params_ = params;
}

std::vector<control::PredictedDistance> PlanningTeacher::predictions(const SummaryOut& summary) {
  std::vector<control::PredictedDistance> out;
  if (summary.members < 1) return out;
  for (std::size_t j = 0; j < summary.mean.size() && j < summary.sigma.size(); ++j)
    out.push_back(control::PredictedDistance::from_vector(summary.mean[j], summary.sigma[j]));
  return out;
}

void PlanningTeacher::set_task(const task::TaskParams& task) {
  task.validate("task/goal");
  Params p = params_;
  p.s_T = task.s_T;
  p.tau_max = task.tau_max;
  set_params(p);
}

PlanStepMemory::Step PlanStepMemory::begin(std::uint64_t k, const task::StateX& x,
                                           const task::ViewFlags& valid) {
  x_by_step_.erase(x_by_step_.lower_bound(k), x_by_step_.end());
  Step st{x, Blind{0, 0, 0, 0, 0}};
  if (k > 0) {
    auto it = x_by_step_.find(k - 1);
    if (it != x_by_step_.end()) st.x_prev = it->second;
  }
  x_by_step_[k] = x;
  while (x_by_step_.size() > kKept) x_by_step_.erase(x_by_step_.begin());
  blind_by_step_.erase(blind_by_step_.lower_bound(k), blind_by_step_.end());
  if (k > 0) {
    auto it = blind_by_step_.find(k - 1);
    if (it != blind_by_step_.end()) st.blind = it->second;
  }
  Blind& blind = st.blind;
  for (int o = 0; o < 2; ++o) {
    blind[o] = (valid[2 * o] && valid[2 * o + 1]) ? 0 : blind[o] + 1;
    blind[2 + o] = (valid[2 * o] || valid[2 * o + 1]) ? 0 : blind[2 + o] + 1;
  }
  if (blind[2] == 0 && blind[3] == 0) blind[4] = 0;
  return st;
}

void PlanStepMemory::end(std::uint64_t k, const Blind& blind) {
  blind_by_step_[k] = blind;
  while (blind_by_step_.size() > kKept) blind_by_step_.erase(blind_by_step_.begin());
}

AttractionRules::AttractionRules(const Eigen::Matrix<double, 4, 3>& J_u) : J_u_(J_u) {
  both_seen_ = geometry::view_axis(J_u, 0).cross(geometry::view_axis(J_u, 1));
  // Parallel view axes (a stereo pair): every direction of their common image plane is seen by
  // both; take camera 1's v.
  if (both_seen_.norm() < 1e-9) both_seen_ = J_u.row(1).transpose();
  both_seen_.normalize();
}

void AttractionRules::reset() {
  memory_.clear();
  retreat_from_.reset();
  retreating_ = false;
  suspended_ = {};
}

task::StateX AttractionRules::begin(std::uint64_t k, const task::StateX& x,
                                    const task::ViewFlags& valid) {
  auto st = memory_.begin(k, x, valid);
  blind_ = st.blind;
  return st.x_prev;
}

void AttractionRules::apply(std::uint64_t k, Eigen::VectorXd& tau_p1, const task::StateX& x,
                            const std::optional<SummaryOut>& summary,
                            const task::ViewFlags& valid, const PlanningParams& p,
                            const OneCamera& one_camera) {
  auto& blind = blind_;
  std::array<bool, 2> unseen{};
  for (int o = 0; o < 2; ++o)
    unseen[o] = !valid[task::view(o, task::kCamera1)] && !valid[task::view(o, task::kCamera2)];
  bool hold_near = false;  // PlanningParams::hidden_partner
  if (p.hidden_partner == "hold" && (unseen[0] || unseen[1])) {
    double r = geometry::relative_position(J_u_, x.segment<4>(0), x.segment<4>(4)).norm();
    if (summary && summary->members > 0)
      for (const auto& m : summary->mean)
        if (m.allFinite()) r = std::min(r, m.norm());
    hold_near = !(r > p.s_T + p.hidden_partner_band_um);  // NaN: near
  }
  for (int o = 0; o < 2; ++o) {
    const bool seen1 = valid[task::view(o, task::kCamera1)];
    const bool seen2 = valid[task::view(o, task::kCamera2)];
    if (p.blind_policy == "observed") {
      suspended_[o] = unseen[o];
      if (seen1 != seen2) {  // one camera sees o
        const int c = seen1 ? 0 : 1;
        tau_p1.segment<3>(3 * o) = one_camera(o, c, tau_p1.segment<3>(3 * o));
      }
      if (!seen1 || !seen2) tau_p1.segment<2>(6 + 2 * o).setZero();
    } else {
      suspended_[o] = blind[o] > p.max_blind_steps;
    }
    if (hold_near && unseen[1 - o]) suspended_[o] = true;
    if (suspended_[o]) {
      tau_p1.segment<3>(3 * o).setZero();
      tau_p1.segment<2>(6 + 2 * o).setZero();
    }
  }
  // A blind stall: retreat (see PlanningParams::stall_steps). Keyed by step, so a re-published
  // step is answered the same; a step before the retreat began is a new episode.
  if (retreat_from_ && k < *retreat_from_) retreat_from_.reset();
  auto in_retreat = [&] {
    return retreat_from_ && k < *retreat_from_ + static_cast<std::uint64_t>(p.retreat_steps);
  };
  if (!in_retreat() && p.stall_steps > 0 && blind[4] < p.max_retreats &&
      std::max(blind[2], blind[3]) > p.stall_steps) {
    retreat_from_ = k;
    ++blind[4];
  }
  retreating_ = in_retreat();
  if (retreating_) {
    blind[2] = blind[3] = 0;  // the next stall is counted from the end of this retreat
    tau_p1.setZero();
    // s = p_b − p_a: the summary's s̄, else eq. 9 from x_t (see PlanningParams::retreat_along).
    const bool have_summary = summary && summary->members > 0 && !summary->mean.empty() &&
                              summary->mean[0].allFinite();
    const Eigen::Vector3d s_dir =
        have_summary ? summary->mean[0]
                     : geometry::relative_position(J_u_, x.segment<4>(0), x.segment<4>(4));
    Eigen::Vector3d dir;
    if (p.retreat_along == "both_views") {
      dir = (s_dir.dot(both_seen_) >= 0 ? 1.0 : -1.0) * both_seen_;  // r does not shrink
    } else {
      dir = s_dir.norm() > 0 ? Eigen::Vector3d(s_dir.normalized()) : both_seen_;
    }
    const Eigen::Vector3d away = p.R_m.inverse() * (p.retreat_drive * dir);
    tau_p1.segment<3>(0) = -away;
    tau_p1.segment<3>(3) = away;
  }
  // PlanningParams::boundary_attraction: near the other object, no attraction toward it.
  if (!retreating_ && p.boundary_attraction == "tangential" && summary)
    tangential_boundary_attraction(tau_p1, *summary, p.s_T, p.boundary_band_um, p.R_m);
  memory_.end(k, blind);
}

void tangential_boundary_attraction(Eigen::VectorXd& tau_p1, const SummaryOut& summary,
                                    double s_T, double band_um, const Eigen::Matrix3d& R_m) {
  if (summary.members <= 0 || summary.mean.empty() || !summary.mean[0].allFinite() ||
      summary.mean[0].norm() <= 0)
    return;
  bool near = false;
  for (const auto& m : summary.mean) near = near || (m.allFinite() && m.norm() <= s_T + band_um);
  if (!near) return;
  // s = p_b − p_a: a approaches b along +ŝ, b approaches a along −ŝ (Cartesian frame).
  const Eigen::Vector3d s_hat = summary.mean[0].normalized();
  const Eigen::Matrix3d R_inv = R_m.inverse();
  for (int o = 0; o < 2; ++o) {
    const Eigen::Vector3d toward = o == 0 ? s_hat : Eigen::Vector3d(-s_hat);
    Eigen::Vector3d c = R_m * tau_p1.segment<3>(3 * o);
    const double in = c.dot(toward);
    if (in > 0) {
      c -= in * toward;
      tau_p1.segment<3>(3 * o) = R_inv * c;
    }
  }
}

control::PlannerOutput PlanningTeacher::step(std::uint64_t k, const task::StateX& x,
                                             const task::StateX& x_d,
                                             const std::optional<SummaryOut>& summary,
                                             const task::ViewFlags& valid) {
  if (!x.allFinite()) throw std::invalid_argument("PlanningTeacher::step: x_t is not finite");
  if (!x_d.allFinite()) throw std::invalid_argument("PlanningTeacher::step: x_d is not finite");
  const task::StateX x_prev = rules_.begin(k, x, valid);

  const Eigen::VectorXd xv = x, xpv = x_prev, xdv = x_d;
  control::PlannerOutput out;
  out.tau_p1 = attraction_->evaluate(xpv, xv, xdv);  // translation rows used as they are
  // Rotation block of eq. 16 per object, with the damped inverse of ᶜᵅJ_w (see header).
  const auto& g = params_.gains;
  for (int o = 0; o < 2; ++o) {
    Eigen::Matrix2d Ja = cal_.J_alpha[o];
    if (params_.alpha_jacobian == "current") {
      const Eigen::Vector2d al = x.angles(o);
      Eigen::Vector3d d;
      try {
        d = geometry::axis_direction_exact(cal_.J_u, al);
      } catch (const std::invalid_argument&) {
        d = geometry::axis_direction(cal_.J_u, al);
      }
      Ja = alpha_jacobian(cal_.J_u, d);
    }
    auto wrap = [](Eigen::Vector2d v) {
      for (int i = 0; i < 2; ++i) v[i] = std::remainder(v[i], 2 * M_PI);
      return v;
    };
    const Eigen::Vector2d e_p = wrap(x_prev.angles(o) - x.angles(o));
    const Eigen::Vector2d e_i = wrap(x_d.angles(o) - x.angles(o));
    const Eigen::Vector2d v = g.K_ap[2 + o] * e_p + g.K_ai[2 + o] * e_i;
    const double l2 = params_.damping * params_.damping;
    const Eigen::Matrix2d JJt = Ja * Ja.transpose() + l2 * Eigen::Matrix2d::Identity();
    Eigen::Vector2d rot;
    if (JJt.determinant() > 1e-18) {
      rot = Ja.transpose() * JJt.ldlt().solve(v);
    } else {
      rot.setZero();  // λ = 0 at an exact singularity: no rotation command rather than Inf
    }
    out.tau_p1.segment<2>(6 + 2 * o) = rot;
  }
  rules_.apply(k, out.tau_p1, x, summary, valid, params_,
               [&](int o, int c, const Eigen::Vector3d&) -> Eigen::Vector3d {
                 // eq. 16 on camera c's two rows only (minimum norm: no motion along the unseen
                 // direction)
                 const Eigen::Vector2d e = g.K_ap[o] * (x_prev.uv(o, c) - x.uv(o, c)) +
                                           g.K_ai[o] * (x_d.uv(o, c) - x.uv(o, c));
                 const Eigen::Matrix<double, 2, 3> Jc = cal_.J_u.block<2, 3>(2 * c, 0);
                 return Jc.transpose() * (Jc * Jc.transpose()).ldlt().solve(e);
               });
  const auto preds = summary ? predictions(*summary) : std::vector<control::PredictedDistance>{};
  out.tau_p2 = predictive_->drive(preds);
  if (params_.saturation == "joint") {
    out.tau_p = control::saturate_norm(out.tau_p1 + out.tau_p2, params_.tau_max);
  } else if (params_.saturation == "attraction_first") {
    out.tau_p = control::saturate_norm(control::saturate_norm(out.tau_p1, params_.tau_max) + out.tau_p2,
                                       params_.tau_max);
  } else {  // priority
    const Eigen::VectorXd rep = control::saturate_norm(out.tau_p2, params_.tau_max);
    const double left = std::max(0.0, params_.tau_max - rep.norm());
    out.tau_p = rep + (left > 0.0 ? control::saturate_norm(out.tau_p1, left)
                                  : Eigen::VectorXd::Zero(out.tau_p1.size()).eval());
  }
  return out;
}

}  // namespace neuroservo::regions
