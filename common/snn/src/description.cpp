#include "neuroservo/snn/description.hpp"

#include <yaml-cpp/yaml.h>

#include <fstream>
#include <iomanip>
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

const io::Table<CodingDesc>& CodingDesc::table() {
  using C = CodingDesc;
  static const io::Table<C> t{
      "CodingDesc",
      {{&C::name, {"name", "value name (default v<index>)"}},
       {&C::lo, {"lo", io::finite(), "", "lower end of the coded range"}},
       {&C::hi, {"hi", io::finite(), "", "upper end of the coded range, > lo"}},
       {&C::neurons, {"neurons", io::at_least(1), "", "neurons coding the value"}}}};
  return t;
}

const io::Table<ConnectionDesc>& ConnectionDesc::table() {
  using C = ConnectionDesc;
  static const io::Table<C> t{
      "ConnectionDesc",
      {{&C::from, {"layer", "source: the input or an earlier layer"}},
       {&C::sign, {"sign", {"free", "excitatory", "inhibitory"},
                   "sign constraint: W = +|theta| (excitatory) or -|theta| (inhibitory)"}},
       {&C::trainable, {"trainable", "the weights learn"}},
       {&C::constant, {"constant", io::finite(), "", "every weight starts at this (not random)"}},
       {&C::init_gain, {"init_gain", io::finite(), "",
                        "random init: uniform, variance gain^2 / fan_in"}}}};
  return t;
}

namespace {

// The description's other keys, each declared once (range, doc); a layer's LIF keys are
// LifParams::table()'s.
const io::Spec<std::string> kName{"name", "network name"};
const io::Spec<std::string> kModule{"module", "the brain module it serves (default: name)"};
const io::Spec<std::string> kPreset{"preset", "compact | paper | custom"};
const io::Spec<int> kSteps{"T", io::at_least(1), "steps", "time steps per window"};
const io::Spec<std::uint64_t> kSeed{"seed", io::non_negative(), "", "weight-initialisation seed"};
const io::Spec<double> kInitGain{"init_gain", io::finite(), "",
                                 "random init: uniform, variance gain^2 / fan_in"};
const io::Spec<int> kSize{"size", io::at_least(1), "neurons", "population size"};
const io::Spec<std::vector<int>> kShape{
    "shape", io::at_least(1), "", "input image shape [C, H, W]",
    {"have 3 entries [C, H, W]", [](const std::vector<int>& v) { return v.size() == 3; }}};
const io::Spec<std::string> kLayerName{"name", "layer name, unique (required)"};
const io::Spec<std::string> kType{"type", {"dense", "conv2d", "avgpool2d", "lsm", "gate"},
                                  "layer type"};
const io::Spec<bool> kBias{"bias", "the layer has a bias (default: true except lsm)"};
const io::Spec<double> kBiasInit{"bias_init", io::finite(), "", "initial bias"};
const io::Spec<std::vector<int>> kSlice{
    "slice", io::finite(), "", "source neurons [begin, end)",
    {"be [begin, end)", [](const std::vector<int>& v) { return v.size() == 2; }}};
const io::Spec<std::vector<std::string>> kInhibits{"inhibits", "gate: the later layers it silences"};
const io::Spec<double> kStrength{"strength", io::positive(), "", "gate: inhibition strength"};
const io::Spec<int> kChannels{"channels", io::at_least(1), "", "conv2d: output channels"};
const io::Spec<int> kKernel{"kernel", io::at_least(1), "px", "conv2d / avgpool2d: kernel size"};
const io::Spec<int> kStride{"stride", io::at_least(1), "px",
                            "conv2d (default 1) / avgpool2d (default kernel): stride"};
const io::Spec<int> kPadding{"padding", io::non_negative(), "px", "conv2d: zero padding"};
const io::Spec<std::vector<int>> kGrid{
    "grid", io::at_least(1), "", "lsm: reservoir grid [X, Y, Z]",
    {"have 3 entries [X, Y, Z]", [](const std::vector<int>& v) { return v.size() == 3; }}};
const io::Spec<double> kLambda{"lambda", io::positive(), "grid units", "lsm: connection length scale"};
const io::Spec<double> kInhibitoryFraction{"inhibitory_fraction", io::in(0, 1), "",
                                           "lsm: fraction of inhibitory neurons"};
const io::Spec<double> kRecurrentGain{"recurrent_gain", io::finite(), "", "lsm: recurrent weight scale"};
const io::Spec<double> kInputGain{"input_gain", io::finite(), "", "lsm: input weight scale"};
const io::Spec<std::string> kOutputLayer{"layer", "output layer (default: the last)"};
const io::Spec<std::string> kFrom{"from",
                                  "sources: a layer name, or a list of names and {layer, slice, "
                                  "sign, trainable, constant, init_gain} maps"};

LayerType type_of(const std::string& s) {
  for (LayerType t : {LayerType::dense, LayerType::conv2d, LayerType::avgpool2d, LayerType::lsm,
                      LayerType::gate})
    if (s == to_string(t)) return t;
  return LayerType::dense;  // unreachable: kType's choices are these names
}

std::vector<CodingDesc> parse_coding(io::ConfigReader& parent) {
  std::vector<CodingDesc> out;
  auto list = parent.list("coding");
  for (std::size_t i = 0; i < list.size(); ++i) {
    CodingDesc c;
    c.name = std::string(1, 'v');
    c.name += std::to_string(i);
    CodingDesc::table().read(list[i], c);
    if (!(c.hi > c.lo))
      list[i].fail("hi", "must be > lo (" + io::format_number(c.lo) + "), got " +
                             io::format_number(c.hi));
    list[i].finish();
    out.push_back(c);
  }
  return out;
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

/// The inverse of yaml_node_to_json, so a stored (JSON) description is read like a file.
YAML::Node json_to_yaml(const json& j) {
  switch (j.type()) {
    case json::value_t::object: {
      YAML::Node n(YAML::NodeType::Map);
      for (auto it = j.begin(); it != j.end(); ++it) n[it.key()] = json_to_yaml(it.value());
      return n;
    }
    case json::value_t::array: {
      YAML::Node n(YAML::NodeType::Sequence);
      for (const auto& e : j) n.push_back(json_to_yaml(e));
      return n;
    }
    case json::value_t::string: return YAML::Node(j.get<std::string>());
    case json::value_t::boolean: return YAML::Node(j.get<bool>() ? "true" : "false");
    case json::value_t::number_integer: return YAML::Node(std::to_string(j.get<long long>()));
    case json::value_t::number_unsigned:
      return YAML::Node(std::to_string(j.get<unsigned long long>()));
    case json::value_t::number_float: {
      std::ostringstream os;
      os << std::setprecision(17) << j.get<double>();
      return YAML::Node(os.str());
    }
    default: return YAML::Node(YAML::NodeType::Null);
  }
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

NetworkDesc parse_description(io::ConfigReader& cfg) {
  NetworkDesc d;
  d.name = io::read(cfg, kName, std::string("network"));
  d.module = io::read(cfg, kModule, d.name);
  d.preset = io::read(cfg, kPreset, std::string("custom"));
  d.steps = io::read(cfg, kSteps, d.steps);
  d.seed = io::read(cfg, kSeed, d.seed);

  LifParams defaults;
  double default_gain = 1.0;
  {
    auto dc = cfg.section("defaults");
    LifParams::table().read(dc, defaults);
    default_gain = io::read(dc, kInitGain, default_gain);
    dc.finish();
  }

  auto ic = cfg.section("input", /*optional=*/false);
  LayerDesc in;
  in.name = "input";
  in.type = LayerType::input;
  const int size = io::read(ic, kSize, 1);
  in.shape = io::read(ic, kShape, std::vector<int>{size, 1, 1});
  if (ic.has("coding")) {
    d.input_coding = parse_coding(ic);
    long n = 0;
    for (const auto& c : d.input_coding) n += c.neurons;
    if (n != in.neurons())
      ic.fail("coding", "uses " + std::to_string(n) + " neurons but the input has " +
                            std::to_string(in.neurons()));
  }
  ic.finish();
  d.input_shape = in.shape;
  d.layers.push_back(in);

  auto layers = cfg.list("layers", /*optional=*/false);
  if (layers.empty()) cfg.fail("layers", "must be a non-empty list");
  std::set<std::string> names{"input"};
  for (auto& lc : layers) {
    LayerDesc L;
    L.name = io::read(lc, kLayerName, std::string());
    if (L.name.empty()) lc.fail("name", "is required");
    if (names.count(L.name)) lc.fail("name", "'" + L.name + "' is a duplicate layer name");
    L.type = type_of(io::read(lc, kType, std::string("dense")));
    L.lif = defaults;
    double gain = default_gain;
    if (L.type != LayerType::avgpool2d) {  // pooling has no neurons of its own
      LifParams::table().read(lc, L.lif);
      L.bias = io::read(lc, kBias, L.type != LayerType::lsm);
      L.bias_init = io::read(lc, kBiasInit, L.bias_init);
      gain = io::read(lc, kInitGain, gain);
    }

    // Sources: default is the previous layer; a name, or a list of names and {layer, ...} maps.
    std::vector<YAML::Node> entries;
    io::document(lc, kFrom, d.layers.back().name);
    if (const auto fn = lc.raw("from")) {
      if (fn->IsSequence()) {
        for (const auto& e : *fn) entries.push_back(e);
      } else {
        entries.push_back(*fn);
      }
    } else {
      entries.push_back(YAML::Node(d.layers.back().name));
    }
    for (std::size_t ci = 0; ci < entries.size(); ++ci) {
      const std::string ck = "from" + io::index_suffix(ci);
      ConnectionDesc c;
      c.init_gain = gain;
      if (entries[ci].IsScalar()) {
        c.from = entries[ci].Scalar();
      } else {
        if (!entries[ci].IsMap()) lc.fail(ck, "must be a layer name or a map {layer, ...}");
        auto fc = lc.nested(entries[ci], ck);
        const auto& t = ConnectionDesc::table();
        c.from = io::read(fc, t.spec<std::string>("layer"), std::string());
        if (const auto s = io::read(fc, kSlice, std::vector<int>{}); !s.empty()) {
          c.slice_begin = s[0];
          c.slice_end = s[1];
        }
        c.sign = io::read(fc, t.spec<Sign>("sign"), c.sign);
        c.trainable = io::read(fc, t.spec<bool>("trainable"), c.trainable);
        c.has_constant = fc.has("constant");
        c.constant = io::read(fc, t.spec<double>("constant"), c.constant);
        c.init_gain = io::read(fc, t.spec<double>("init_gain"), c.init_gain);
        fc.finish();
      }
      if (!names.count(c.from))
        lc.fail(ck, "source '" + c.from + "' is not the input or an earlier layer");
      const LayerDesc& src = d.layers[d.index_of(c.from)];
      if (c.slice_end < 0) c.slice_end = int(src.neurons());
      if (c.slice_begin < 0 || c.slice_begin >= c.slice_end || c.slice_end > src.neurons())
        lc.fail(ck, "slice [" + std::to_string(c.slice_begin) + ", " + std::to_string(c.slice_end) +
                        ") is outside the source's " + std::to_string(src.neurons()) + " neurons");
      if (c.has_constant && c.sign != Sign::free)
        lc.fail(ck, "a constant connection cannot also be sign-constrained");
      L.from.push_back(c);
    }
    if (L.from.empty()) lc.fail("from", "needs at least one source");

    const auto& src0 = d.layers[d.index_of(L.from[0].from)];
    auto single_spatial_source = [&] {
      if (L.from.size() != 1) lc.fail("from", "takes exactly one source for this layer type");
      const auto& c = L.from[0];
      if (c.slice_begin != 0 || c.slice_end != src0.neurons() || c.sign != Sign::free ||
          c.has_constant)
        lc.fail("from", "cannot have slice, sign or constant for this layer type");
    };
    switch (L.type) {
      case LayerType::dense:
      case LayerType::gate:
        L.size = io::read(lc, kSize, 1);
        L.shape = {L.size, 1, 1};
        if (L.type == LayerType::gate) {
          L.inhibits = io::read(lc, kInhibits, L.inhibits);
          if (L.inhibits.empty()) lc.fail("inhibits", "must name the layers the gate inhibits");
          L.strength = io::read(lc, kStrength, L.strength);
        }
        break;
      case LayerType::conv2d: {
        single_spatial_source();
        L.channels = io::read(lc, kChannels, 1);
        L.kernel = io::read(lc, kKernel, 3);
        L.stride = io::read(lc, kStride, 1);
        L.padding = io::read(lc, kPadding, 0);
        if (src0.shape[1] + 2 * L.padding < L.kernel || src0.shape[2] + 2 * L.padding < L.kernel)
          lc.fail("kernel", "is larger than the padded input");
        const int ho = (src0.shape[1] + 2 * L.padding - L.kernel) / L.stride + 1;
        const int wo = (src0.shape[2] + 2 * L.padding - L.kernel) / L.stride + 1;
        L.shape = {L.channels, ho, wo};
        break;
      }
      case LayerType::avgpool2d: {
        single_spatial_source();
        L.kernel = io::read(lc, kKernel, 2);
        L.stride = io::read(lc, kStride, L.kernel);
        if (src0.shape[1] < L.kernel || src0.shape[2] < L.kernel)
          lc.fail("kernel", "is larger than the input");
        L.shape = {src0.shape[0], (src0.shape[1] - L.kernel) / L.stride + 1,
                   (src0.shape[2] - L.kernel) / L.stride + 1};
        L.bias = false;
        break;
      }
      case LayerType::lsm: {
        L.grid = io::require(lc, kGrid);
        L.lambda = io::read(lc, kLambda, L.lambda);
        L.inhibitory_fraction = io::read(lc, kInhibitoryFraction, L.inhibitory_fraction);
        L.recurrent_gain = io::read(lc, kRecurrentGain, L.recurrent_gain);
        L.input_gain = io::read(lc, kInputGain, L.input_gain);
        L.seed = io::read(lc, kSeed, L.seed);
        L.shape = {L.grid[0] * L.grid[1] * L.grid[2], 1, 1};
        for (auto& c : L.from)
          if (c.sign != Sign::free || c.has_constant)
            lc.fail("from", "LSM input weights are random and fixed: no sign or constant");
        break;
      }
      default: break;
    }
    lc.finish();
    names.insert(L.name);
    d.layers.push_back(L);
  }
  // Gates must precede the blocks they inhibit (they are evaluated first within a step).
  for (size_t i = 0; i < d.layers.size(); ++i)
    for (const auto& t : d.layers[i].inhibits) {
      int k = -1;
      for (size_t m = 0; m < d.layers.size(); ++m)
        if (d.layers[m].name == t) k = int(m);
      const std::string key = "layers" + io::index_suffix(i - 1) + ".inhibits";  // [0] is input
      if (k <= int(i)) cfg.fail(key, "names '" + t + "', which must be a later layer");
      if (d.layers[k].type == LayerType::avgpool2d)
        cfg.fail(key, "names '" + t + "': a gate cannot inhibit a pooling layer");
    }

  auto oc = cfg.section("output", /*optional=*/false);
  d.output = io::read(oc, kOutputLayer, d.layers.back().name);
  if (!names.count(d.output)) oc.fail("layer", "names no layer: '" + d.output + "'");
  if (!oc.has("coding")) oc.fail("coding", "is required (the loss is on decoded values)");
  d.output_coding = parse_coding(oc);
  long n = 0;
  for (const auto& c : d.output_coding) n += c.neurons;
  const auto& ol = d.output_layer();
  if (ol.type == LayerType::avgpool2d || ol.type == LayerType::input)
    oc.fail("layer", "must be a spiking layer, got '" + d.output + "'");
  if (n != ol.neurons())
    oc.fail("coding", "uses " + std::to_string(n) + " neurons but layer '" + d.output + "' has " +
                          std::to_string(ol.neurons()));
  oc.finish();
  cfg.finish();
  return d;
}

NetworkDesc parse_description(const json& j, const std::string& origin) {
  io::ConfigReader cfg(json_to_yaml(j), origin);
  NetworkDesc d = parse_description(cfg);
  d.source = j;
  return d;
}

NetworkDesc load_description(const std::string& path) {
  std::ifstream f(path);
  if (!f) throw std::invalid_argument("network description: cannot open '" + path + "'");
  std::stringstream ss;
  ss << f.rdbuf();
  const bool is_json = path.size() >= 5 && path.substr(path.size() - 5) == ".json";
  json source;
  try {
    source = is_json ? json::parse(ss.str()) : yaml_to_json(ss.str());
  } catch (const json::exception& e) {
    throw std::invalid_argument("network description: '" + path + "': " + e.what());
  }
  return parse_description(source, path);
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
