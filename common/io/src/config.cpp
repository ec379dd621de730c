#include "neuroservo/io/config.hpp"

#include <cmath>
#include <fstream>

namespace neuroservo::io {

std::string join_key(const std::string& owner, const std::string& key) {
  if (owner.empty()) return key;
  if (key.empty()) return owner;
  return key[0] == '[' ? owner + key : owner + "." + key;
}

std::string index_suffix(std::size_t i) {
  std::string s(1, '[');
  s += std::to_string(i);
  s += ']';
  return s;
}

std::string index_suffix(std::size_t i, std::size_t j) { return index_suffix(i) + index_suffix(j); }

std::string format_number(double v) {
  if (std::isnan(v)) return ".nan";
  if (std::isinf(v)) return v > 0 ? ".inf" : "-.inf";
  std::ostringstream os;
  os << v;
  return os.str();
}

bool Range::contains(double v) const {
  if (std::isnan(v)) return false;
  if (!infinite_ok && !std::isfinite(v)) return false;
  if (lo_open ? !(v > lo) : !(v >= lo)) return false;
  if (hi_open ? !(v < hi) : !(v <= hi)) return false;
  return true;
}

std::string Range::text(bool integer) const {
  const bool has_lo = std::isfinite(lo), has_hi = std::isfinite(hi);
  if (has_lo && has_hi) {
    return std::string("in ") + (lo_open ? "(" : "[") + format_number(lo) + ", " +
           format_number(hi) + (hi_open ? ")" : "]");
  }
  // Integers are finite anyway; a real number with one bound says whether infinity passes.
  const std::string tail = integer ? "" : infinite_ok ? " (.inf allowed)" : " and finite";
  if (has_lo) return (lo_open ? "> " : ">= ") + format_number(lo) + tail;
  if (has_hi) return (hi_open ? "< " : "<= ") + format_number(hi) + tail;
  if (integer) return "an integer";
  return infinite_ok ? "a number (.inf allowed)" : "finite";
}

std::string Range::violation(double v, bool integer) const {
  return "must be " + text(integer) + ", got " + format_number(v);
}

namespace detail {
std::string not_a_number(const YAML::Node& n, bool integer) {
  std::string got = n.IsScalar() ? n.Scalar() : YAML::Dump(n);
  return std::string("must be ") + (integer ? "an integer" : "a number") + ", got '" + got + "'";
}
}  // namespace detail

ConfigReader::ConfigReader(YAML::Node node, std::string origin, std::string path)
    : node_(std::move(node)), origin_(std::move(origin)), path_(std::move(path)),
      docs_(std::make_shared<std::map<std::string, KeyDoc>>()) {
  if (node_ && !node_.IsNull() && !node_.IsMap()) {
    throw ConfigError(origin_ + ": " + (path_.empty() ? "the document" : "key '" + path_ + "'") +
                      " must be a map of keys");
  }
}

ConfigReader ConfigReader::child(YAML::Node node, std::string path) const {
  ConfigReader c(std::move(node), origin_, std::move(path));
  c.docs_ = docs_;
  return c;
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

std::string ConfigReader::full_key(const std::string& key) const { return join_key(path_, key); }

void ConfigReader::fail(const std::string& key, const std::string& what) const {
  throw ConfigError(origin_ + ": key '" + full_key(key) + "' " + what);
}

bool ConfigReader::has(const std::string& key) const {
  return node_ && node_.IsMap() && node_[key].IsDefined() && !node_[key].IsNull();
}

std::optional<YAML::Node> ConfigReader::lookup(const std::string& key) {
  if (used_.insert(key).second) order_.push_back(key);
  if (!has(key)) return std::nullopt;
  return node_[key];
}

ConfigReader ConfigReader::section(const std::string& key, bool optional) {
  auto v = lookup(key);
  if (!v) {
    if (!optional) fail(key, "is required");
    return child(YAML::Node(YAML::NodeType::Map), full_key(key));
  }
  if (!v->IsMap()) fail(key, "must be a map of keys");
  return child(*v, full_key(key));
}

std::vector<ConfigReader> ConfigReader::list(const std::string& key, bool optional,
                                             std::size_t exact) {
  auto v = lookup(key);
  std::vector<ConfigReader> out;
  if (!v) {
    if (!optional) fail(key, "is required");
    return out;
  }
  const std::string shape =
      exact ? "must be a list of exactly " + std::to_string(exact) + " maps" : "must be a list of maps";
  if (!v->IsSequence()) fail(key, shape);
  if (exact && v->size() != exact) fail(key, shape + ", got " + std::to_string(v->size()));
  for (std::size_t i = 0; i < v->size(); ++i) {
    out.push_back(child((*v)[i], full_key(key) + index_suffix(i)));
  }
  return out;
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

void ConfigReader::check(const std::function<void(const std::string& owner)>& fn) const {
  try {
    fn(path_);
  } catch (const ParamError& e) {
    throw ConfigError(origin_ + ": key '" + e.key() + "' " + e.problem());
  } catch (const ConfigError&) {
    throw;
  } catch (const std::invalid_argument& e) {
    throw ConfigError(origin_ + ": " + (path_.empty() ? "" : "key '" + path_ + "': ") + e.what());
  }
}

namespace {
/// A map key as text: a plain name as it is, any other key (a list or map used as a key, YAML's
/// "? ..." form) in flow style. Such a key is never read, so finish() names it as unknown.
std::string key_text(const YAML::Node& k) {
  if (k.IsScalar()) return k.Scalar();
  YAML::Emitter e;
  e.SetSeqFormat(YAML::Flow);
  e.SetMapFormat(YAML::Flow);
  e << k;
  return e.c_str();
}
}  // namespace

void ConfigReader::finish() const {
  if (!node_ || !node_.IsMap()) return;
  std::string unknown;
  for (const auto& kv : node_) {
    const auto k = key_text(kv.first);
    if (!used_.count(k)) unknown += (unknown.empty() ? "'" : ", '") + full_key(k) + "'";
  }
  if (unknown.empty()) return;
  std::string allowed;
  for (const auto& k : order_) allowed += (allowed.empty() ? "" : ", ") + k;
  throw ConfigError(origin_ + ": unknown key(s) " + unknown +
                    (allowed.empty() ? "; no keys are read here" : "; allowed keys: " + allowed));
}

}  // namespace neuroservo::io
