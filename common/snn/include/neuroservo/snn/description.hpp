#pragma once
// Declarative network description (docs/snn.md): a network is data — YAML or JSON — not code,
// so the `compact` and `paper` presets of SPEC §4 are files in common/snn/presets/.
#include "neuroservo/snn/coding.hpp"

#include <nlohmann/json.hpp>

#include <string>
#include <vector>

namespace neuroservo::snn {

enum class LayerType { input, dense, conv2d, avgpool2d, lsm, gate };
enum class Sign { free, excitatory, inhibitory };

/// One value carried by a slice of a population (input or output).
struct CodingDesc {
  std::string name;
  double lo = 0, hi = 1;
  int neurons = 1;
  static const io::Table<CodingDesc>& table();  ///< name, lo, hi, neurons declared once
};

/// A connection into a layer from an earlier layer (or the input).
struct ConnectionDesc {
  std::string from;
  int slice_begin = 0, slice_end = -1;  ///< neurons [begin, end) of the source; -1 = to the end
  Sign sign = Sign::free;               ///< sign-constrained: W = +|theta| or -|theta|
  bool trainable = true;
  bool has_constant = false;            ///< init every weight to `constant` instead of randomly
  double constant = 0;
  double init_gain = 1.0;               ///< random init: uniform, variance gain^2 / fan_in
  /// layer, sign, trainable, constant, init_gain of a `from` entry, declared once.
  static const io::Table<ConnectionDesc>& table();
};

struct LayerDesc {
  std::string name;
  LayerType type = LayerType::dense;
  std::vector<ConnectionDesc> from;
  int size = 0;                 ///< dense, gate: neurons
  std::vector<int> shape;       ///< resolved output shape {C, H, W}
  LifParams lif;
  bool bias = true;
  double bias_init = 0;
  // conv2d / avgpool2d
  int channels = 0, kernel = 1, stride = 1, padding = 0;
  // lsm (Maass et al. 2002 style reservoir on a 3-D grid)
  std::vector<int> grid;                 ///< {X, Y, Z}
  double lambda = 2.0;                   ///< connection length scale (grid units)
  double inhibitory_fraction = 0.2;
  double recurrent_gain = 1.0;           ///< recurrent weight scale
  double input_gain = 1.0;               ///< input weight scale (variance gain^2 / fan_in)
  std::uint64_t seed = 1;                ///< reservoir seed (fixed weights)
  // gate: a comparison neuron that inhibits whole blocks while it fires
  std::vector<std::string> inhibits;
  double strength = 10.0;
  long neurons() const { return long(shape[0]) * shape[1] * shape[2]; }
};

struct NetworkDesc {
  std::string name;
  std::string module;  ///< the brain module it serves (cerebellum, pfc_predict, ...)
  std::string preset;  ///< compact | paper | custom
  int steps = 50;      ///< T
  std::uint64_t seed = 1;  ///< weight-initialisation seed
  std::vector<int> input_shape;
  std::vector<CodingDesc> input_coding;   ///< optional
  std::vector<LayerDesc> layers;          ///< in evaluation order; layers[0] is the input
  std::string output;                     ///< output layer name
  std::vector<CodingDesc> output_coding;  ///< required: the loss is on decoded outputs
  nlohmann::json source;                  ///< the description as given (stored in model files)

  int index_of(const std::string& layer) const;  ///< throws if unknown
  const LayerDesc& output_layer() const { return layers[index_of(output)]; }
};

/// Parses and validates a description through io::ConfigReader (shapes are inferred; unknown keys
/// are rejected; errors are io::ConfigError naming the origin and the full key path, e.g.
/// "cerebellum.yaml: key 'layers[2].k_r' must be in [0, 1), got 1.5"). `source` is not set.
NetworkDesc parse_description(io::ConfigReader& cfg);
/// The same from JSON (e.g. a model file's stored description); `source` = j.
NetworkDesc parse_description(const nlohmann::json& j,
                              const std::string& origin = "network description");
NetworkDesc load_description(const std::string& path);  ///< .yaml / .yml / .json
nlohmann::json yaml_to_json(const std::string& yaml_text);
/// Directory of the shipped presets: presets/ of the neuroservo home (io::home(); common/snn/presets
/// in a source tree), e.g. presets_dir() + "/cerebellum_compact.yaml".
std::string presets_dir();

/// Dense cost of a layer in the cost model of eqs. 5-6 (operations per window of T steps):
/// dense ((M N + N) + M) T with M inputs and N neurons; conv F^2 K^2 C_in C_out T.
double cost_model(const NetworkDesc& d, int layer);

const char* to_string(LayerType t);

}  // namespace neuroservo::snn
