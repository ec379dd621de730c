#include "neuroservo/snn/description.hpp"

#include <yaml-cpp/yaml.h>

#include <fstream>
#include <set>
#include <sstream>
#include <stdexcept>

#include <neuroservo/io/home.hpp>

namespace neuroservo::snn {

using nlohmann::json;

std::string presets_dir() { return io::resolve_data("presets"); }

const char* to_string(LayerType t) {
  switch (t) {
    case LayerType::input: return "input";
    case LayerType::dense: return "dense";
    case LayerType::conv2d: return "conv2d";
    case LayerType::avgpool2d: return "avgpool2d";
    case LayerType::lsm: return "lsm";
    case LayerType::gate: return "gate";
  }
  return "?";
}

namespace {

[[noreturn]] void fail(const std::string& where, const std::string& what) {
  throw std::invalid_argument("network description: " + where + ": " + what);
}

void check_keys(const json& j, const std::string& where, const std::set<std::string>& allowed) {
  if (!j.is_object()) fail(where, "must be a mapping");
  for (auto it = j.begin(); it != j.end(); ++it)
    if (!allowed.count(it.key())) {
      std::string list;
      for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
      fail(where, "unknown field '" + it.key() + "' (allowed: " + list + ")");
    }
}

template <class T>
T get(const json& j, const char* key, T def, const std::string& where) {
  if (!j.contains(key)) return def;
  try {
    return j.at(key).get<T>();
  } catch (const json::exception&) {
    fail(where, std::string("field '") + key + "' has the wrong type");
  }
}

int positive(const json& j, const char* key, int def, const std::string& where) {
  const int v = get<int>(j, key, def, where);
  if (v < 1) fail(where, std::string(key) + " = " + std::to_string(v) + " must be >= 1");
  return v;
}

std::vector<CodingDesc> parse_coding(const json& j, const std::string& where) {
  std::vector<CodingDesc> out;
  if (!j.is_array()) fail(where, "coding must be a list");
  for (size_t i = 0; i < j.size(); ++i) {
    const std::string w = where + ".coding[" + std::to_string(i) + "]";
    check_keys(j[i], w, {"name", "lo", "hi", "neurons"});
    CodingDesc c;
    c.name = get<std::string>(j[i], "name", "v" + std::to_string(i), w);
    c.lo = get<double>(j[i], "lo", 0, w);
    c.hi = get<double>(j[i], "hi", 1, w);
    c.neurons = positive(j[i], "neurons", 1, w);
    if (!(c.hi > c.lo)) fail(w, "needs hi > lo");
    out.push_back(c);
  }
  return out;
}

Sign parse_sign(const std::string& s, const std::string& where) {
  if (s == "free") return Sign::free;
  if (s == "excitatory") return Sign::excitatory;
  if (s == "inhibitory") return Sign::inhibitory;
  fail(where, "sign '" + s + "' is not one of free, excitatory, inhibitory");
}

LayerType parse_type(const std::string& s, const std::string& where) {
  for (LayerType t : {LayerType::dense, LayerType::conv2d, LayerType::avgpool2d, LayerType::lsm,
                      LayerType::gate})
    if (s == to_string(t)) return t;
  fail(where, "type '" + s + "' is not one of dense, conv2d, avgpool2d, lsm, gate");
}

json yaml_node_to_json(const YAML::Node& n) {
  switch (n.Type()) {
    case YAML::NodeType::Null:
    case YAML::NodeType::Undefined: return nullptr;
    case YAML::NodeType::Sequence: {
      json a = json::array();
      for (const auto& e : n) a.push_back(yaml_node_to_json(e));
      return a;
    }
    case YAML::NodeType::Map: {
      json o = json::object();
      for (const auto& kv : n) o[kv.first.as<std::string>()] = yaml_node_to_json(kv.second);
      return o;
    }
    case YAML::NodeType::Scalar: {
      const std::string s = n.Scalar();
      if (n.Tag() == "!") return s;  // quoted
      if (s == "true" || s == "True") return true;
      if (s == "false" || s == "False") return false;
      if (s == "null" || s == "~") return nullptr;
      try {
        size_t pos = 0;
        const long long v = std::stoll(s, &pos);
        if (pos == s.size()) return v;
      } catch (...) {
      }
      try {
        size_t pos = 0;
        const double v = std::stod(s, &pos);
        if (pos == s.size()) return v;
      } catch (...) {
      }
      return s;
    }
  }
  return nullptr;
}

}  // namespace

json yaml_to_json(const std::string& text) {
  try {
    return yaml_node_to_json(YAML::Load(text));
  } catch (const YAML::Exception& e) {
    throw std::invalid_argument(std::string("network description: YAML error: ") + e.what());
  }
}

int NetworkDesc::index_of(const std::string& layer) const {
  for (size_t i = 0; i < layers.size(); ++i)
    if (layers[i].name == layer) return int(i);
  throw std::invalid_argument("network description: no layer named '" + layer + "'");
}

NetworkDesc parse_description(const json& j) {
  NetworkDesc d;
  d.source = j;
  check_keys(j, "network", {"name", "module", "preset", "T", "seed", "input", "defaults", "layers",
                            "output"});
  d.name = get<std::string>(j, "name", "network", "network");
  d.module = get<std::string>(j, "module", d.name, "network");
  d.preset = get<std::string>(j, "preset", "custom", "network");
  d.steps = positive(j, "T", 50, "network");
  d.seed = get<std::uint64_t>(j, "seed", 1, "network");

  LifParams defaults;
  double default_gain = 1.0;
  if (j.contains("defaults")) {
    const json& dj = j["defaults"];
    check_keys(dj, "defaults", {"k_r", "v_th", "surrogate", "surrogate_width", "surrogate_slope",
                                "init_gain"});
    defaults.k_r = get<float>(dj, "k_r", defaults.k_r, "defaults");
    defaults.v_th = get<float>(dj, "v_th", defaults.v_th, "defaults");
    defaults.surrogate.kind =
        Surrogate::parse_kind(get<std::string>(dj, "surrogate", "rectangular", "defaults"));
    defaults.surrogate.width = get<float>(dj, "surrogate_width", 1.0f, "defaults");
    defaults.surrogate.slope = get<float>(dj, "surrogate_slope", 4.0f, "defaults");
    default_gain = get<double>(dj, "init_gain", 1.0, "defaults");
    defaults.validate("defaults");
  }

  if (!j.contains("input")) fail("network", "missing 'input'");
  const json& ij = j["input"];
  check_keys(ij, "input", {"size", "shape", "coding"});
  LayerDesc in;
  in.name = "input";
  in.type = LayerType::input;
  if (ij.contains("shape")) {
    in.shape = get<std::vector<int>>(ij, "shape", {}, "input");
    if (in.shape.size() != 3 || in.shape[0] < 1 || in.shape[1] < 1 || in.shape[2] < 1)
      fail("input", "shape must be [C, H, W] with positive entries");
  } else {
    in.shape = {positive(ij, "size", 1, "input"), 1, 1};
  }
  if (ij.contains("coding")) {
    d.input_coding = parse_coding(ij["coding"], "input");
    long n = 0;
    for (const auto& c : d.input_coding) n += c.neurons;
    if (n != in.neurons())
      fail("input", "coding uses " + std::to_string(n) + " neurons but the input has " +
                        std::to_string(in.neurons()));
  }
  d.input_shape = in.shape;
  d.layers.push_back(in);

  if (!j.contains("layers") || !j["layers"].is_array() || j["layers"].empty())
    fail("network", "'layers' must be a non-empty list");
  std::set<std::string> names{"input"};
  for (size_t li = 0; li < j["layers"].size(); ++li) {
    const json& lj = j["layers"][li];
    std::string where = "layers[" + std::to_string(li) + "]";
    LayerDesc L;
    L.name = get<std::string>(lj, "name", "", where);
    if (L.name.empty()) fail(where, "missing 'name'");
    where += " '" + L.name + "'";
    if (names.count(L.name)) fail(where, "duplicate layer name");
    L.type = parse_type(get<std::string>(lj, "type", "dense", where), where);
    std::set<std::string> keys{"name", "type", "from", "k_r", "v_th", "surrogate",
                               "surrogate_width", "surrogate_slope", "bias", "bias_init",
                               "init_gain"};
    switch (L.type) {
      case LayerType::dense: keys.insert("size"); break;
      case LayerType::gate: keys.insert({"size", "inhibits", "strength"}); break;
      case LayerType::conv2d: keys.insert({"channels", "kernel", "stride", "padding"}); break;
      case LayerType::avgpool2d: keys = {"name", "type", "from", "kernel", "stride"}; break;
      case LayerType::lsm:
        keys.insert({"grid", "lambda", "inhibitory_fraction", "recurrent_gain", "input_gain",
                     "seed"});
        break;
      default: break;
    }
    check_keys(lj, where, keys);
    L.lif = defaults;
    L.lif.k_r = get<float>(lj, "k_r", defaults.k_r, where);
    L.lif.v_th = get<float>(lj, "v_th", defaults.v_th, where);
    if (lj.contains("surrogate"))
      L.lif.surrogate.kind = Surrogate::parse_kind(get<std::string>(lj, "surrogate", "", where));
    L.lif.surrogate.width = get<float>(lj, "surrogate_width", defaults.surrogate.width, where);
    L.lif.surrogate.slope = get<float>(lj, "surrogate_slope", defaults.surrogate.slope, where);
    L.lif.validate(where);
    L.bias = get<bool>(lj, "bias", L.type != LayerType::lsm, where);
    L.bias_init = get<double>(lj, "bias_init", 0.0, where);
    const double gain = get<double>(lj, "init_gain", default_gain, where);

    // Sources: default is the previous layer.
    json fj = lj.contains("from") ? lj["from"] : json(d.layers.back().name);
    if (!fj.is_array()) fj = json::array({fj});
    for (size_t ci = 0; ci < fj.size(); ++ci) {
      const std::string cw = where + ".from[" + std::to_string(ci) + "]";
      ConnectionDesc c;
      c.init_gain = gain;
      if (fj[ci].is_string()) {
        c.from = fj[ci].get<std::string>();
      } else {
        check_keys(fj[ci], cw, {"layer", "slice", "sign", "trainable", "constant", "init_gain"});
        c.from = get<std::string>(fj[ci], "layer", "", cw);
        if (fj[ci].contains("slice")) {
          auto s = get<std::vector<int>>(fj[ci], "slice", {}, cw);
          if (s.size() != 2) fail(cw, "slice must be [begin, end)");
          c.slice_begin = s[0];
          c.slice_end = s[1];
        }
        c.sign = parse_sign(get<std::string>(fj[ci], "sign", "free", cw), cw);
        c.trainable = get<bool>(fj[ci], "trainable", true, cw);
        if (fj[ci].contains("constant")) {
          c.has_constant = true;
          c.constant = get<double>(fj[ci], "constant", 0, cw);
        }
        c.init_gain = get<double>(fj[ci], "init_gain", gain, cw);
      }
      if (!names.count(c.from))
        fail(cw, "source '" + c.from + "' is not the input or an earlier layer");
      const LayerDesc& src = d.layers[d.index_of(c.from)];
      if (c.slice_end < 0) c.slice_end = int(src.neurons());
      if (c.slice_begin < 0 || c.slice_begin >= c.slice_end || c.slice_end > src.neurons())
        fail(cw, "slice [" + std::to_string(c.slice_begin) + ", " + std::to_string(c.slice_end) +
                     ") is outside the source's " + std::to_string(src.neurons()) + " neurons");
      if (c.has_constant && c.sign != Sign::free)
        fail(cw, "a constant connection cannot also be sign-constrained");
      L.from.push_back(c);
    }
    if (L.from.empty()) fail(where, "needs at least one source in 'from'");

    const auto& src0 = d.layers[d.index_of(L.from[0].from)];
    auto single_spatial_source = [&] {
      if (L.from.size() != 1) fail(where, "takes exactly one source");
      const auto& c = L.from[0];
      if (c.slice_begin != 0 || c.slice_end != src0.neurons() || c.sign != Sign::free ||
          c.has_constant)
        fail(where, "its source cannot have slice, sign or constant");
    };
    switch (L.type) {
      case LayerType::dense:
      case LayerType::gate:
        L.size = positive(lj, "size", 1, where);
        L.shape = {L.size, 1, 1};
        if (L.type == LayerType::gate) {
          L.inhibits = get<std::vector<std::string>>(lj, "inhibits", {}, where);
          if (L.inhibits.empty()) fail(where, "a gate must name the layers it inhibits");
          L.strength = get<double>(lj, "strength", 10.0, where);
          if (!(L.strength > 0)) fail(where, "strength must be > 0");
        }
        break;
      case LayerType::conv2d: {
        single_spatial_source();
        L.channels = positive(lj, "channels", 1, where);
        L.kernel = positive(lj, "kernel", 3, where);
        L.stride = positive(lj, "stride", 1, where);
        L.padding = get<int>(lj, "padding", 0, where);
        if (L.padding < 0) fail(where, "padding must be >= 0");
        const int ho = (src0.shape[1] + 2 * L.padding - L.kernel) / L.stride + 1;
        const int wo = (src0.shape[2] + 2 * L.padding - L.kernel) / L.stride + 1;
        if (src0.shape[1] + 2 * L.padding < L.kernel || src0.shape[2] + 2 * L.padding < L.kernel)
          fail(where, "kernel is larger than the padded input");
        L.shape = {L.channels, ho, wo};
        break;
      }
      case LayerType::avgpool2d: {
        single_spatial_source();
        L.kernel = positive(lj, "kernel", 2, where);
        L.stride = positive(lj, "stride", L.kernel, where);
        if (src0.shape[1] < L.kernel || src0.shape[2] < L.kernel)
          fail(where, "kernel is larger than the input");
        L.shape = {src0.shape[0], (src0.shape[1] - L.kernel) / L.stride + 1,
                   (src0.shape[2] - L.kernel) / L.stride + 1};
        L.bias = false;
        break;
      }
      case LayerType::lsm: {
        L.grid = get<std::vector<int>>(lj, "grid", {}, where);
        if (L.grid.size() != 3 || L.grid[0] < 1 || L.grid[1] < 1 || L.grid[2] < 1)
          fail(where, "grid must be [X, Y, Z] with positive entries");
        L.lambda = get<double>(lj, "lambda", 2.0, where);
        if (!(L.lambda > 0)) fail(where, "lambda must be > 0");
        L.inhibitory_fraction = get<double>(lj, "inhibitory_fraction", 0.2, where);
        if (!(L.inhibitory_fraction >= 0 && L.inhibitory_fraction <= 1))
          fail(where, "inhibitory_fraction must be in [0, 1]");
        L.recurrent_gain = get<double>(lj, "recurrent_gain", 1.0, where);
        L.input_gain = get<double>(lj, "input_gain", 1.0, where);
        L.seed = get<std::uint64_t>(lj, "seed", 1, where);
        L.shape = {L.grid[0] * L.grid[1] * L.grid[2], 1, 1};
        for (auto& c : L.from)
          if (c.sign != Sign::free || c.has_constant)
            fail(where, "LSM input weights are random and fixed: no sign or constant");
        break;
      }
      default: break;
    }
    names.insert(L.name);
    d.layers.push_back(L);
  }
  // Gates must precede the blocks they inhibit (they are evaluated first within a step).
  for (size_t i = 0; i < d.layers.size(); ++i)
    for (const auto& t : d.layers[i].inhibits) {
      int k = -1;
      for (size_t m = 0; m < d.layers.size(); ++m)
        if (d.layers[m].name == t) k = int(m);
      if (k <= int(i))
        fail("layer '" + d.layers[i].name + "'",
             "inhibits '" + t + "', which must be a later layer");
      if (d.layers[k].type == LayerType::avgpool2d)
        fail("layer '" + d.layers[i].name + "'", "cannot inhibit a pooling layer");
    }

  if (!j.contains("output")) fail("network", "missing 'output'");
  const json& oj = j["output"];
  check_keys(oj, "output", {"layer", "coding"});
  d.output = get<std::string>(oj, "layer", d.layers.back().name, "output");
  if (!names.count(d.output)) fail("output", "no layer named '" + d.output + "'");
  if (!oj.contains("coding")) fail("output", "missing 'coding' (the loss is on decoded values)");
  d.output_coding = parse_coding(oj["coding"], "output");
  long n = 0;
  for (const auto& c : d.output_coding) n += c.neurons;
  const auto& ol = d.output_layer();
  if (ol.type == LayerType::avgpool2d || ol.type == LayerType::input)
    fail("output", "the output layer must be a spiking layer");
  if (n != ol.neurons())
    fail("output", "coding uses " + std::to_string(n) + " neurons but layer '" + d.output +
                       "' has " + std::to_string(ol.neurons()));
  return d;
}

NetworkDesc load_description(const std::string& path) {
  std::ifstream f(path);
  if (!f) throw std::invalid_argument("network description: cannot open '" + path + "'");
  std::stringstream ss;
  ss << f.rdbuf();
  const bool is_json = path.size() >= 5 && path.substr(path.size() - 5) == ".json";
  try {
    return parse_description(is_json ? json::parse(ss.str()) : yaml_to_json(ss.str()));
  } catch (const json::exception& e) {
    throw std::invalid_argument("network description: '" + path + "': " + e.what());
  }
}

double cost_model(const NetworkDesc& d, int li) {
  const LayerDesc& L = d.layers.at(li);
  const double T = d.steps;
  switch (L.type) {
    case LayerType::input: return 0;
    case LayerType::conv2d: {
      const auto& s = d.layers[d.index_of(L.from[0].from)].shape;
      const double f2 = double(L.shape[1]) * L.shape[2];
      return f2 * L.kernel * L.kernel * s[0] * L.channels * T;
    }
    case LayerType::avgpool2d: return double(L.neurons()) * L.kernel * L.kernel * T;
    default: {
      double m = 0;
      for (const auto& c : L.from) m += c.slice_end - c.slice_begin;
      const double n = double(L.neurons());
      if (L.type == LayerType::lsm) m += n;  // the recurrent synapses act as inputs too
      return ((m * n + n) + m) * T;
    }
  }
}

}  // namespace neuroservo::snn
