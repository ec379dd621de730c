#include "neuroservo/io/config.hpp"

#include <cmath>
#include <fstream>

namespace neuroservo::io {

ConfigReader::ConfigReader(YAML::Node node, std::string origin, std::string path)
    : node_(std::move(node)), origin_(std::move(origin)), path_(std::move(path)) {
  if (node_ && !node_.IsNull() && !node_.IsMap()) {
    throw ConfigError(origin_ + ": " + (path_.empty() ? "the document" : "key '" + path_ + "'") +
                      " must be a map of keys");
  }
}

ConfigReader ConfigReader::from_file(const std::string& file) {
  std::ifstream in(file);
  if (!in) throw ConfigError("cannot open config file '" + file + "'");
  try {
    return ConfigReader(YAML::LoadFile(file), file);
  } catch (const YAML::Exception& e) {
    throw ConfigError(file + ": YAML syntax error: " + e.what());
  }
}

ConfigReader ConfigReader::from_string(const std::string& yaml, std::string origin) {
  try {
    YAML::Node node = YAML::Load(yaml);
    return ConfigReader(std::move(node), origin);
  } catch (const YAML::Exception& e) {
    throw ConfigError(origin + ": YAML syntax error: " + e.what());
  }
}

std::string ConfigReader::full_key(const std::string& key) const {
  return path_.empty() ? key : path_ + "." + key;
}

void ConfigReader::fail(const std::string& key, const std::string& what) const {
  throw ConfigError(origin_ + ": key '" + full_key(key) + "' " + what);
}

bool ConfigReader::has(const std::string& key) const {
  return node_ && node_.IsMap() && node_[key].IsDefined() && !node_[key].IsNull();
}

std::optional<YAML::Node> ConfigReader::lookup(const std::string& key) {
  used_.insert(key);
  if (!has(key)) return std::nullopt;
  return node_[key];
}

ConfigReader ConfigReader::section(const std::string& key, bool optional) {
  auto v = lookup(key);
  if (!v) {
    if (!optional) fail(key, "is required");
    return ConfigReader(YAML::Node(YAML::NodeType::Map), origin_, full_key(key));
  }
  if (!v->IsMap()) fail(key, "must be a map of keys");
  return ConfigReader(*v, origin_, full_key(key));
}

double ConfigReader::get_in(const std::string& key, double fallback, double lo, double hi) {
  const double v = get<double>(key, fallback);
  if (!(v >= lo && v <= hi)) {
    std::ostringstream os;
    os << "must be in [" << lo << ", " << hi << "], got " << v;
    fail(key, os.str());
  }
  return v;
}

double ConfigReader::get_positive(const std::string& key, double fallback) {
  const double v = get<double>(key, fallback);
  if (!(v > 0.0) || !std::isfinite(v)) {
    std::ostringstream os;
    os << "must be a finite number > 0, got " << v;
    fail(key, os.str());
  }
  return v;
}

std::string ConfigReader::get_choice(const std::string& key, const std::string& fallback,
                                     const std::vector<std::string>& allowed) {
  const auto v = get<std::string>(key, fallback);
  for (const auto& a : allowed) {
    if (a == v) return v;
  }
  std::string list;
  for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
  fail(key, "must be one of [" + list + "], got '" + v + "'");
}

std::vector<double> ConfigReader::get_vector(const std::string& key,
                                             const std::vector<double>& fallback, std::size_t n) {
  auto v = get<std::vector<double>>(key, fallback);
  if (n != 0 && v.size() != n) {
    fail(key, "must be a list of " + std::to_string(n) + " numbers, got " +
                  std::to_string(v.size()));
  }
  for (double x : v) {
    if (!std::isfinite(x)) fail(key, "must contain finite numbers only");
  }
  return v;
}

void ConfigReader::finish() const {
  if (!node_ || !node_.IsMap()) return;
  std::string unknown;
  for (const auto& kv : node_) {
    const auto k = kv.first.as<std::string>();
    if (!used_.count(k)) unknown += (unknown.empty() ? "'" : ", '") + full_key(k) + "'";
  }
  if (!unknown.empty()) throw ConfigError(origin_ + ": unknown key(s) " + unknown);
}

}  // namespace neuroservo::io
