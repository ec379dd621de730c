#pragma once
// Private to neuroservo::regions: parameter checks shared by the region classes.
#include <stdexcept>
#include <string>
#include <vector>

namespace neuroservo::regions::detail {

/// Throws std::invalid_argument "<name> must be one of [a, b], got 'v'" unless value is allowed.
inline void require_one_of(const std::string& name, const std::string& value,
                           const std::vector<std::string>& allowed) {
  for (const auto& a : allowed)
    if (a == value) return;
  std::string list;
  for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
  throw std::invalid_argument(name + " must be one of [" + list + "], got '" + value + "'");
}

}  // namespace neuroservo::regions::detail
