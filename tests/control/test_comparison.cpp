// Paper §V-D / SPEC §6: against the spring-damper baseline (ref. [6]), the predictive system
// (planner τ_p with predictive repulsion, plus the reactive τ_r) intrudes less deeply. The PFC
// predictor is stood in for by constant-velocity extrapolation of s with σ = 0 (γ = 1), so this
// checks the controllers, not a learned predictor.
#include <gtest/gtest.h>

#include <iostream>

#include "neuroservo/control/gains.hpp"
#include "neuroservo/control/saturation.hpp"
#include <neuroservo/control/axis.hpp>

using namespace neuroservo::control;

namespace {
/// Minimum distance while a is driven at `speed` µm/s along +x towards b (offset 100 µm in y),
/// as a persistent attraction would; the gateway saturates the sum as SPEC §3 says.
double min_distance(const ControlGains& g, const neuroservo::task::TaskParams& task, double speed,
                    bool predictive) {
  RepulsionController rep(g.repulsion_params(task));
  BaselineSpringDamper base(g.baseline_params(task));
  const PredictiveRepulsion pred(g.predictive_params(task));
  const AxisParams axis;
  AxisState ax[6];
  ax[3].q = 1500.0;
  ax[4].q = 100.0;
  Eigen::Vector3d s_prev = Eigen::Vector3d::Zero();
  double r_min = 1e300;
  for (int t = 0; t < 200; ++t) {
    const Eigen::Vector3d s(ax[3].q - ax[0].q, ax[4].q - ax[1].q, ax[5].q - ax[2].q);
    r_min = std::min(r_min, s.norm());
    Eigen::VectorXd attraction = Eigen::VectorXd::Zero(kDriveSize);
    attraction(0) = speed;
    Eigen::VectorXd tau;
    if (!predictive) {
      tau = saturate_norm(attraction + base.step(s), task.tau_max);
    } else {
      std::vector<PredictedDistance> preds;
      if (t > 0) {
        for (int j = 1; j <= 3; ++j) {
          preds.push_back(PredictedDistance::from_vector(s + j * (s - s_prev), 0.0));
        }
      }
      const Eigen::VectorXd tau_p = saturate_norm(attraction + pred.drive(preds), task.tau_max);
      tau = saturate_norm(tau_p + rep.step(s), task.tau_max);
    }
    s_prev = s;
    for (int i = 0; i < 6; ++i) ax[i] = step_axis(axis, ax[i], tau(i), g.dt);
  }
  return r_min;
}
}  // namespace

TEST(Comparison, PredictiveSystemIntrudesLessThanBaseline) {
  const ControlGains g =
      load_gains(std::string(NEUROSERVO_SOURCE_DIR) + "/config/control/gains.yaml");
  const neuroservo::task::TaskParams task;  // the teacher rig's task (s_T 400 um, tau_max 2000)
  for (double speed : {200.0, 400.0, 800.0}) {
    const double base = min_distance(g, task, speed, false);
    const double ours = min_distance(g, task, speed, true);
    std::cout << "speed " << speed << " um/s: min r baseline " << base << " um, predictive "
              << ours << " um\n";
    EXPECT_LT(base, task.s_T) << speed;  // the scenario does intrude
    EXPECT_GT(ours, base) << "speed " << speed << ": baseline " << base << " ours " << ours;
  }
}
