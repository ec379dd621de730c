#pragma once
/// @file config.hpp
/// Strict reading of YAML configuration (yaml-cpp), the one reader of every configuration file.
/// Every key read is recorded; `finish()` rejects keys nobody read (typos do not pass silently)
/// and lists the keys that are read. Errors name the file, the full key path and the allowed
/// values, e.g. "rig.yaml: key 'rig.cameras[1].magnification' must be in [0.7, 4.5], got 5".
/// Parameters with a declared range are read through io/param.hpp, which uses this reader.
#include <yaml-cpp/yaml.h>

#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace neuroservo::io {

/// Thrown for every configuration problem; what() names the file and the key.
class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A parameter check that failed: what() is "<key> <problem>", e.g. "RepulsionParams.s_T must be
/// > 0 and finite, got -1". Kept apart so that ConfigReader::check can name the file's key.
class ParamError : public std::invalid_argument {
 public:
  ParamError(std::string key, std::string problem)
      : std::invalid_argument(key + " " + problem), key_(std::move(key)),
        problem_(std::move(problem)) {}
  const std::string& key() const { return key_; }
  const std::string& problem() const { return problem_; }

 private:
  std::string key_, problem_;
};

/// "owner.key", or "key" when owner is empty.
std::string join_key(const std::string& owner, const std::string& key);
/// "[i]" and "[i][j]", the key suffix of an entry (out of line: GCC 12 warns falsely, -Wrestrict
/// PR 105329, on an inlined "[" + std::to_string(i)).
std::string index_suffix(std::size_t i);
std::string index_suffix(std::size_t i, std::size_t j);
/// A number as messages print it (6 significant digits; .inf and -.inf as YAML writes them).
std::string format_number(double v);

/// The allowed values of a number (and of every entry of a vector or matrix): an interval with
/// open or closed ends. NaN is never allowed; ±infinity only with `infinite_ok`.
struct Range {
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  bool lo_open = false;
  bool hi_open = false;
  bool infinite_ok = false;

  bool contains(double v) const;
  /// "in [0.7, 4.5]", "> 0 and finite", ">= 1" (integer), "finite", "> 0 or .inf".
  std::string text(bool integer = false) const;
  /// "must be <text>, got <v>".
  std::string violation(double v, bool integer = false) const;
  /// The same range with ±infinity allowed too (e.g. a length that may be semi-infinite).
  Range or_infinite() const {
    Range r = *this;
    r.infinite_ok = true;
    return r;
  }
};
/// Any finite number.
inline Range finite() { return {}; }
/// lo <= v <= hi; either end open on request.
inline Range in(double lo, double hi, bool lo_open = false, bool hi_open = false) {
  return {lo, hi, lo_open, hi_open, false};
}
/// v > 0, finite.
inline Range positive() { return {0.0, std::numeric_limits<double>::infinity(), true, false, false}; }
/// v >= lo (default 0), finite.
inline Range at_least(double lo = 0.0) {
  return {lo, std::numeric_limits<double>::infinity(), false, false, false};
}
inline Range non_negative() { return at_least(0.0); }

/// A documented key: what a reader read, for key documentation (see io/param.hpp).
struct KeyDoc {
  std::string key;       ///< full key path, e.g. "rig.cameras[0].downscale"
  std::string type;      ///< "number", "integer", "list of 3 numbers", ...
  std::string fallback;  ///< the default, as text ("required" when there is none)
  std::string allowed;   ///< the allowed values or range
  std::string unit;
  std::string doc;
};

class ConfigReader {
 public:
  /// `origin`: file name (or "<string>") used in messages; `path`: key prefix ("" at the root).
  ConfigReader(YAML::Node node, std::string origin, std::string path = "");
  static ConfigReader from_file(const std::string& file);
  static ConfigReader from_string(const std::string& yaml, std::string origin = "<string>");

  bool has(const std::string& key) const;
  /// The raw YAML under `key` (marked as read), for values parsed by hand.
  std::optional<YAML::Node> raw(const std::string& key) { return lookup(key); }
  /// Sub-section `key` (an empty map when absent and `optional`).
  ConfigReader section(const std::string& key, bool optional = true);
  /// A list of sections under `key`, element i with the key path "key[i]". Absent: empty (or
  /// "is required" unless `optional`). `exact` > 0: the list must have that many entries.
  std::vector<ConfigReader> list(const std::string& key, bool optional = true,
                                 std::size_t exact = 0);
  /// A reader of a map found under this section by hand (e.g. the map entries of a list that
  /// also holds plain names), with the key path "<this path>.<key>" and the same documentation.
  ConfigReader nested(YAML::Node node, const std::string& key) const {
    return child(std::move(node), full_key(key));
  }

  template <class T>
  T get(const std::string& key, const T& fallback) {
    auto v = lookup(key);
    if (!v) return fallback;
    return convert<T>(*v, key);
  }
  template <class T>
  T require(const std::string& key) {
    auto v = lookup(key);
    if (!v) fail(key, "is required");
    return convert<T>(*v, key);
  }
  /// A number in `range` (integers for integral T).
  template <class T>
  T get(const std::string& key, const T& fallback, const Range& range);
  /// A number with bounds: lo <= value <= hi.
  double get_in(const std::string& key, double fallback, double lo, double hi) {
    return get<double>(key, fallback, in(lo, hi));
  }
  /// A finite number > 0.
  double get_positive(const std::string& key, double fallback) {
    return get<double>(key, fallback, positive());
  }
  /// A string that must be one of `allowed`.
  std::string get_choice(const std::string& key, const std::string& fallback,
                         const std::vector<std::string>& allowed);
  /// A list of numbers of exactly `n` entries (n = 0: any length).
  std::vector<double> get_vector(const std::string& key, const std::vector<double>& fallback,
                                 std::size_t n = 0);

  /// Runs a check of values read from this section (a Params' validate, given this section's
  /// key path as its owner) and turns its failure into a ConfigError naming the file and the key:
  /// a ParamError's key, else this section's.
  void check(const std::function<void(const std::string& owner)>& fn) const;

  /// Throws ConfigError naming every key of this section that was never read, and the keys read.
  void finish() const;
  [[noreturn]] void fail(const std::string& key, const std::string& what) const;
  std::string full_key(const std::string& key) const;
  const std::string& origin() const { return origin_; }
  const std::string& path() const { return path_; }
  const YAML::Node& node() const { return node_; }

  /// Key documentation of what was read through io/param.hpp declarations, by full key; shared by
  /// this reader and every section and list taken from it.
  void document(KeyDoc doc) const { (*docs_)[doc.key] = std::move(doc); }
  const std::map<std::string, KeyDoc>& documented() const { return *docs_; }

 private:
  std::optional<YAML::Node> lookup(const std::string& key);
  ConfigReader child(YAML::Node node, std::string path) const;
  template <class T>
  T convert(const YAML::Node& v, const std::string& key) const {
    try {
      return v.as<T>();
    } catch (const YAML::Exception&) {
      std::ostringstream os;
      os << "has the wrong type (got '" << YAML::Dump(v) << "')";
      fail(key, os.str());
    }
  }
  YAML::Node node_;
  std::string origin_;
  std::string path_;
  std::set<std::string> used_;
  std::vector<std::string> order_;  ///< keys in the order first read, for finish()'s message
  std::shared_ptr<std::map<std::string, KeyDoc>> docs_;
};

namespace detail {
/// A YAML scalar as a number of type T; nullopt when it is not one (T integral: an integer).
template <class T>
std::optional<T> scalar_as(const YAML::Node& n) {
  if (!n.IsScalar()) return std::nullopt;
  try {
    if constexpr (std::is_integral_v<T> && std::is_signed_v<T>) {
      const long long v = n.as<long long>();
      if (v < static_cast<long long>(std::numeric_limits<T>::min()) ||
          v > static_cast<long long>(std::numeric_limits<T>::max()))
        return std::nullopt;
      return static_cast<T>(v);
    } else if constexpr (std::is_integral_v<T>) {
      const std::string& s = n.Scalar();
      if (!s.empty() && s[0] == '-') return std::nullopt;
      const unsigned long long v = n.as<unsigned long long>();
      if (v > static_cast<unsigned long long>(std::numeric_limits<T>::max())) return std::nullopt;
      return static_cast<T>(v);
    } else {
      return static_cast<T>(n.as<double>());
    }
  } catch (const YAML::Exception&) {
    return std::nullopt;
  }
}
/// "must be a number, got 'x'" / "must be an integer, got 'x'".
std::string not_a_number(const YAML::Node& n, bool integer);
}  // namespace detail

namespace detail {
/// A scalar as a number of type E (type errors name the key; a whole number beyond an integer
/// type's limits is reported against `range`). Does not check `range` otherwise.
template <class E>
E parse_number(const ConfigReader& cfg, const std::string& key, const YAML::Node& n,
               const Range& range) {
  const auto x = scalar_as<E>(n);
  if (!x) {
    if constexpr (std::is_integral_v<E>) {
      if (const auto d = scalar_as<double>(n);
          d && (*d < static_cast<double>(std::numeric_limits<E>::min()) ||
                *d > static_cast<double>(std::numeric_limits<E>::max())))
        cfg.fail(key, range.violation(*d, true));
    }
    cfg.fail(key, not_a_number(n, std::is_integral_v<E>));
  }
  return *x;
}
}  // namespace detail

template <class T>
T ConfigReader::get(const std::string& key, const T& fallback, const Range& range) {
  static_assert(std::is_arithmetic_v<T> && !std::is_same_v<T, bool>);
  auto v = lookup(key);
  if (!v) return fallback;
  const T x = detail::parse_number<T>(*this, key, *v, range);
  if (!range.contains(static_cast<double>(x))) {
    fail(key, range.violation(static_cast<double>(x), std::is_integral_v<T>));
  }
  return x;
}

}  // namespace neuroservo::io
