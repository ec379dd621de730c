#include "neuroservo/task/task.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace neuroservo::task {

void TaskParams::validate(const std::string& where) const {
  auto check = [&](const char* name, double v) {
    if (!std::isfinite(v) || !(v > 0)) {
      std::ostringstream os;
      os << where << "." << name << ": must be finite and > 0, got " << v;
      throw std::invalid_argument(os.str());
    }
  };
  check("s_T", s_T);
  check("tau_max", tau_max);
}

}  // namespace neuroservo::task
