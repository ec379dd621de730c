#pragma once
/// @file vh_data.hpp
/// What `train vh` and `eval perception --module vh` read from a vh set besides its columns: the
/// calibration it was made with (root attributes J_u, radius_um, length_um: the simulator's exact
/// model), which the calibrated input stage applies and a model records.
#include "h5_read.hpp"

#include <neuroservo/regions/calibration.hpp>

namespace neuroservo::cli {

inline regions::Calibration vh_calibration(const h5::In& f) {
  regions::Calibration c;
  const std::vector<double> J = f.attr_doubles("J_u", 12), R = f.attr_doubles("radius_um", 2),
                            L = f.attr_doubles("length_um", 2);
  for (int r = 0; r < 4; ++r)
    for (int k = 0; k < 3; ++k) c.J_u(r, k) = J[size_t(3 * r + k)];
  c.radius_um = {R[0], R[1]};
  c.length_um = {L[0], L[1]};
  c.source = "dataset " + f.path();
  return c;
}

/// A vh set's module attribute must be "vh" (an error names the file and what it is).
inline void require_vh(const h5::In& f, const std::string& option) {
  const std::string m = f.attr_string("module");
  if (m != "vh")
    throw std::runtime_error(option + " '" + f.path() + "' is a '" + m +
                             "' dataset; vh needs a 'vh' one (neuroservo dataset --module vh)");
}

}  // namespace neuroservo::cli
