#pragma once
/// @file config.hpp
/// Strict reading of YAML configuration (yaml-cpp). Every key read is recorded; `finish()` rejects
/// keys nobody read (typos do not pass silently). Errors name the file, the full key path and the
/// allowed values, e.g. "rig.yaml: key 'rig.mode': must be one of [lockstep, realtime], got 'fast'".
#include <yaml-cpp/yaml.h>

#include <functional>
#include <optional>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace neuroservo::io {

/// Thrown for every configuration problem; what() names the key.
class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class ConfigReader {
 public:
  /// `origin`: file name (or "<string>") used in messages; `path`: key prefix ("" at the root).
  ConfigReader(YAML::Node node, std::string origin, std::string path = "");
  static ConfigReader from_file(const std::string& file);
  static ConfigReader from_string(const std::string& yaml, std::string origin = "<string>");

  bool has(const std::string& key) const;
  /// The raw YAML under `key` (marked as read), for sections parsed by their own library.
  std::optional<YAML::Node> raw(const std::string& key) { return lookup(key); }
  /// Sub-section `key` (an empty map when absent and `optional`).
  ConfigReader section(const std::string& key, bool optional = true);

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
  /// A number with bounds: lo <= value <= hi.
  double get_in(const std::string& key, double fallback, double lo, double hi);
  /// A number > lo (strict) and <= hi.
  double get_positive(const std::string& key, double fallback);
  /// A string that must be one of `allowed`.
  std::string get_choice(const std::string& key, const std::string& fallback,
                         const std::vector<std::string>& allowed);
  /// A list of numbers of exactly `n` entries (n = 0: any length).
  std::vector<double> get_vector(const std::string& key, const std::vector<double>& fallback,
                                 std::size_t n = 0);

  /// Throws ConfigError naming every key of this section that was never read.
  void finish() const;
  [[noreturn]] void fail(const std::string& key, const std::string& what) const;
  std::string full_key(const std::string& key) const;
  const std::string& origin() const { return origin_; }
  const YAML::Node& node() const { return node_; }

 private:
  std::optional<YAML::Node> lookup(const std::string& key);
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
};

}  // namespace neuroservo::io
