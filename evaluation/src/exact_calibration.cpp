#include "neuroservo/evaluation/exact_calibration.hpp"

namespace neuroservo::evaluation {

regions::Calibration exact_calibration(const sim::Rig& rig, std::string source) {
  const sim::Truth t = rig.truth();
  regions::Calibration c;
  c.J_u = t.J_u;
  c.J_alpha = t.J_alpha;
  for (int o = 0; o < 2; ++o) {
    c.radius_um[o] = rig.object(o).radius_um;
    c.length_um[o] = rig.object(o).length_um;
    c.v0_px[o] = rig.camera(o).principal_point().y();
  }
  c.source = std::move(source);
  return c;
}

}  // namespace neuroservo::evaluation
