#pragma once
/// @file plan_data.hpp
/// What `neuroservo train pfc_plan` and `eval control --module pfc_plan` read from a plan.h5 set
/// besides its columns: the rig's exact calibration and the teacher the labels came from, so
/// that training and evaluation compute eq. 16's target the same way.
#include <yaml-cpp/yaml.h>

#include <optional>

#include "h5_read.hpp"
#include <neuroservo/control/gains.hpp>
#include <neuroservo/evaluation/exact_calibration.hpp>
#include <neuroservo/io/config.hpp>
#include <neuroservo/regions/planning.hpp>
#include <neuroservo/sim/config.hpp>
#include <neuroservo/sim/rig.hpp>

namespace neuroservo::cli::plan_data {

/// The exact calibration of the rig the set was made on (its rig_config attribute).
inline regions::Calibration calibration(const h5::In& f) {
  YAML::Node rig_node = YAML::Load(f.attr_string("rig_config"));
  io::ConfigReader rr(rig_node, f.path() + ":rig_config", "");
  return evaluation::exact_calibration(sim::Rig(sim::read_rig_config(rr)));
}

/// PlanningTeacher with the set's gains and task, its rules off (all views seen, no stall
/// retreat, "full" boundary attraction): eq. 16 alone.
inline regions::PlanningTeacher eq16_teacher(const h5::In& f) {
  regions::PlanningTeacher::Params p;
  p.gains = control::parse_gains(f.attr_string("gains_yaml"), f.path() + ":gains_yaml");
  p.s_T = f.attr_double("s_T_um");
  p.tau_max = f.attr_double("tau_max");
  p.stall_steps = 0;
  p.boundary_attraction = "full";
  return regions::PlanningTeacher(calibration(f), p);
}

/// Eq. 16's τ_p1 for (x_t, x_{t−1}, x_d).
inline Eigen::VectorXd eq16(regions::PlanningTeacher& t, const task::StateX& x,
                            const task::StateX& x_prev, const task::StateX& x_d) {
  t.reset();
  t.step(0, x_prev, x_d, std::nullopt);
  return t.step(1, x, x_d, std::nullopt).tau_p1;
}

inline task::StateX state_row(const h5::Array& a, std::size_t i) {
  task::StateX x;
  for (int j = 0; j < 12; ++j) x[j] = a.at(i, std::size_t(j));
  return x;
}

inline regions::SummaryOut summary_row(const h5::Array& mean, const h5::Array& sigma,
                                       const h5::Array& members, std::size_t i) {
  regions::SummaryOut s;
  s.members = int(members.at(i));
  s.horizon = int(sigma.row_size());
  for (int j = 0; j < s.horizon; ++j) {
    s.mean.emplace_back(mean.at(i, 3 * j), mean.at(i, 3 * j + 1), mean.at(i, 3 * j + 2));
    s.sigma.push_back(sigma.at(i, std::size_t(j)));
  }
  s.complete = true;
  return s;
}

inline Eigen::VectorXd row10(const h5::Array& a, std::size_t i) {
  Eigen::VectorXd v(10);
  for (int j = 0; j < 10; ++j) v[j] = a.at(i, std::size_t(j));
  return v;
}

}  // namespace neuroservo::cli::plan_data
