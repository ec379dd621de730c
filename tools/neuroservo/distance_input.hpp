#pragma once
/// @file distance_input.hpp
/// One input line of `neuroservo distance` (JSON, units µm) as two cylinders. Kept apart from the
/// sub-command so the fuzz target (tests/fuzz/fuzz_distance.cpp) reads lines exactly as it does.
#include <nlohmann/json.hpp>

#include <cmath>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>

#include "neuroservo/geometry/distance.hpp"

namespace neuroservo::cli::distance {

/// A malformed input line; the message names the offending key.
struct BadInput : std::runtime_error {
  using std::runtime_error::runtime_error;
};

namespace detail {
using nlohmann::json;

inline double number(const json& j, const std::string& name) {
  if (!j.is_number()) throw BadInput(name + ": must be a number, got " + std::string(j.type_name()));
  const double v = j.get<double>();
  if (!std::isfinite(v)) throw BadInput(name + ": must be finite");
  return v;
}

inline Eigen::Vector3d vec3(const json& j, const std::string& name) {
  if (!j.is_array() || j.size() != 3) throw BadInput(name + ": must be an array of 3 numbers");
  return {number(j[0], name + "[0]"), number(j[1], name + "[1]"), number(j[2], name + "[2]")};
}

inline geometry::Cylinder cylinder(const json& root, const std::string& name) {
  if (!root.contains(name)) throw BadInput("missing key \"" + name + "\"");
  const json& j = root[name];
  if (!j.is_object()) throw BadInput(name + ": must be an object {p, d, R[, L]}");
  static const std::set<std::string> known = {"p", "d", "R", "L"};
  for (const auto& [k, v] : j.items())
    if (!known.count(k)) throw BadInput(name + ": unknown key \"" + k + "\" (allowed: p, d, R, L)");
  for (const char* k : {"p", "d", "R"})
    if (!j.contains(k)) throw BadInput("missing key \"" + name + "." + k + "\"");
  geometry::Cylinder c;
  c.p = vec3(j["p"], name + ".p");
  const Eigen::Vector3d d = vec3(j["d"], name + ".d");
  if (!(d.norm() > 1e-12)) throw BadInput(name + ".d: must be non-zero");
  c.d = d.normalized();
  c.radius = number(j["R"], name + ".R");
  if (!(c.radius > 0.0)) throw BadInput(name + ".R: must be > 0 µm");
  if (j.contains("L")) {
    c.length = number(j["L"], name + ".L");
    if (!(c.length > 0.0)) throw BadInput(name + ".L: must be > 0 µm (omit it for semi-infinite)");
  }
  return c;
}
}  // namespace detail

struct Pair {
  geometry::Cylinder a, b;
};

/// Parses one line {"a": {...}, "b": {...}[, "id": ...]}; throws BadInput naming what is wrong.
/// `id` receives the line's "id" as soon as the line is a JSON object, so an error can echo it.
inline Pair parse_line(const std::string& line, std::optional<nlohmann::json>& id) {
  using nlohmann::json;
  if (line.find_first_not_of(" \t\r") == std::string::npos) throw BadInput("empty line");
  json j;
  try {
    j = json::parse(line);
  } catch (const json::exception& e) {  // parse_error, and out_of_range for a number beyond double
    throw BadInput(std::string("not valid JSON (") + e.what() + ")");
  }
  if (!j.is_object()) throw BadInput("must be a JSON object with keys \"a\" and \"b\"");
  if (j.contains("id")) id = j["id"];
  return {detail::cylinder(j, "a"), detail::cylinder(j, "b")};
}

}  // namespace neuroservo::cli::distance
