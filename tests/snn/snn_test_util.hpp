#pragma once
#include "neuroservo/snn/network.hpp"

#include <random>

namespace snn_test {
using namespace neuroservo::snn;

inline NetworkDesc desc_from_yaml(const std::string& y) { return parse_description(yaml_to_json(y)); }

/// Random Bernoulli rasters (rate p) for n inputs and T steps.
inline std::vector<Raster> random_rasters(long n, int T, int count, double p, unsigned seed) {
  std::mt19937 rng(seed);
  std::bernoulli_distribution b(p);
  std::vector<Raster> out;
  for (int i = 0; i < count; ++i) {
    Raster r(n, T);
    for (long j = 0; j < r.size(); ++j) r.data()[j] = b(rng) ? 1.0f : 0.0f;
    out.push_back(r);
  }
  return out;
}

inline std::vector<Vector> random_targets(const NetworkDesc& d, int count, unsigned seed) {
  std::mt19937 rng(seed);
  std::vector<Vector> out;
  for (int i = 0; i < count; ++i) {
    Vector v(long(d.output_coding.size()));
    for (size_t j = 0; j < d.output_coding.size(); ++j)
      v[j] = Scalar(std::uniform_real_distribution<double>(d.output_coding[j].lo,
                                                          d.output_coding[j].hi)(rng));
    out.push_back(v);
  }
  return out;
}
}  // namespace snn_test
