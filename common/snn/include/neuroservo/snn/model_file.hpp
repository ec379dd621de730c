#pragma once
// Model files: a versioned binary container holding the network description, the trained and the
// fixed weights, coding ranges (part of the description) and training provenance, with a CRC-32.
#include "neuroservo/snn/network.hpp"

#include <nlohmann/json.hpp>

#include <string>

namespace neuroservo::snn {

constexpr int kModelFormatVersion = 1;

struct Provenance {
  std::string preset;        ///< compact | paper | custom
  std::uint64_t seed = 0;    ///< training seed
  std::string dataset_hash;  ///< dataset_hash() of the training set
  long epochs = 0;
  std::string created_utc;   ///< filled on save when empty
  std::string notes;
  /// What the run measured, e.g. the final validation errors per output in physical units and
  /// the training command; free-form JSON object (empty: none).
  nlohmann::json metrics = nlohmann::json::object();
};

struct Model {
  Network network;
  Provenance provenance;
};

/// Layout (docs/snn.md): "NSNNMODL" | u32 version | u64 header length | header JSON (module,
/// description, provenance, counts) | float32 parameters | float32 fixed weights | u32 CRC-32 of
/// all preceding bytes. Little-endian.
void save_model(const std::string& path, const Network& net, const Provenance& prov);
/// Loads and verifies a model; `expected_module` (when not empty) must match the file's module.
/// Throws std::runtime_error naming the file and the problem (not a model file, wrong version,
/// wrong module, checksum mismatch, truncated, weights that do not fit the description).
Model load_model(const std::string& path, const std::string& expected_module = "");

}  // namespace neuroservo::snn
