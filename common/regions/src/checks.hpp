#pragma once
// Private to neuroservo::regions: parameter checks shared by the region classes.
#include <cmath>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include <neuroservo/snn/description.hpp>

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

/// Index of `name` in `names`, -1 if absent.
inline int index_of(std::span<const std::string_view> names, std::string_view name) {
  for (size_t i = 0; i < names.size(); ++i)
    if (names[i] == name) return int(i);
  return -1;
}

/// Throws std::runtime_error naming `where` unless d's output coding has exactly the values
/// `names`, each once, in any order: "unknown <what> output 'x'", "output 'x' twice",
/// "lacks the output 'x'".
inline void require_outputs(const snn::NetworkDesc& d, std::span<const std::string_view> names,
                            const std::string& what, const std::string& where) {
  std::vector<int> seen(names.size(), 0);
  for (const snn::CodingDesc& c : d.output_coding) {
    const int i = index_of(names, c.name);
    if (i < 0) throw std::runtime_error(where + ": unknown " + what + " output '" + c.name + "'");
    if (seen[size_t(i)]++) throw std::runtime_error(where + ": output '" + c.name + "' twice");
  }
  for (size_t i = 0; i < names.size(); ++i)
    if (!seen[i])
      throw std::runtime_error(where + ": lacks the output '" + std::string(names[i]) + "'");
}

/// An angle wrapped to (−π, π].
inline double wrap_pi(double a) {
  a = std::remainder(a, 2.0 * M_PI);  // [−π, π]
  return a <= -M_PI ? a + 2.0 * M_PI : a;
}

}  // namespace neuroservo::regions::detail
