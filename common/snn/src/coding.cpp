#include "neuroservo/snn/coding.hpp"

#include <cmath>
#include <stdexcept>

namespace neuroservo::snn {

Scalar Surrogate::derivative(Scalar x) const {
  if (kind == SurrogateKind::rectangular) return std::abs(x) < width / 2 ? 1.0f / width : 0.0f;
  const Scalar s = 1.0f / (1.0f + std::exp(-slope * x));
  return slope * s * (1.0f - s);
}

const io::Table<LifParams>& LifParams::table() {
  using P = LifParams;
  static const io::Table<P> t{
      "LifParams",
      {{&P::k_r, {"k_r", io::in(0, 1, false, true), "", "leak factor (eq. 2)"}},
       {&P::v_th, {"v_th", io::positive(), "", "firing threshold"}},
       {[](P& p) -> SurrogateKind& { return p.surrogate.kind; },
        {"surrogate", {"rectangular", "sigmoid"}, "surrogate derivative of the spike for STBP"}},
       {[](P& p) -> Scalar& { return p.surrogate.width; },
        {"surrogate_width", io::positive(), "", "a of the rectangular window"}},
       {[](P& p) -> Scalar& { return p.surrogate.slope; },
        {"surrogate_slope", io::positive(), "", "slope of the sigmoid"}}}};
  return t;
}

SurrogateKind Surrogate::parse_kind(const std::string& name) {
  const auto& names = LifParams::table().spec<SurrogateKind>("surrogate").choices;
  for (std::size_t i = 0; i < names.size(); ++i)
    if (names[i] == name) return static_cast<SurrogateKind>(i);
  std::string list;
  for (const auto& n : names) list += (list.empty() ? "" : ", ") + n;
  throw std::invalid_argument("surrogate: '" + name + "' is not one of " + list);
}

void LifParams::validate(const std::string& where) const {
  try {
    table().check(*this, "");
  } catch (const io::ParamError& e) {
    throw std::invalid_argument(where + ": " + e.key() + " " + e.problem());
  }
}

PopulationCoder::PopulationCoder(double lo, double hi, int neurons, int steps)
    : lo_(lo), hi_(hi), n_(neurons), t_(steps) {
  if (!(std::isfinite(lo) && std::isfinite(hi) && hi > lo))
    throw std::invalid_argument("PopulationCoder: range [lo, hi] must be finite with hi > lo");
  if (neurons < 1) throw std::invalid_argument("PopulationCoder: neurons must be >= 1");
  if (steps < 1) throw std::invalid_argument("PopulationCoder: steps (T) must be >= 1");
}

int PopulationCoder::neurons_for_resolution(double lo, double hi, double delta, int steps) {
  if (!(delta > 0)) throw std::invalid_argument("neurons_for_resolution: delta must be > 0");
  if (steps < 1) throw std::invalid_argument("neurons_for_resolution: steps (T) must be >= 1");
  if (!(hi > lo)) throw std::invalid_argument("neurons_for_resolution: need hi > lo");
  // Small tolerance so that exact ratios (1000 / (0.1 * 50) = 200) are not pushed up by rounding.
  return static_cast<int>(std::ceil((hi - lo) / (delta * steps) - 1e-9));
}

long PopulationCoder::spike_count(double v) const {
  if (std::isnan(v)) throw std::invalid_argument("PopulationCoder: value is NaN");
  const double c = std::min(std::max(v, lo_), hi_);
  const long k = std::lround((c - lo_) / resolution());
  return std::min<long>(k, long(n_) * t_);
}

void PopulationCoder::encode_into(double v, Raster& raster, int row0) const {
  if (raster.cols() != t_ || row0 < 0 || row0 + n_ > raster.rows())
    throw std::invalid_argument("PopulationCoder::encode_into: raster has the wrong size");
  const long k = spike_count(v);
  raster.middleRows(row0, n_).setZero();
  // Spike m (m < K) goes to neuron m mod N at step floor((m + 0.5) T / K): each neuron gets
  // floor(K / N) or one more spikes, evenly spaced (interval N T / K >= 1), and the population
  // fires K / T (+-1) spikes at every step.
  for (long m = 0; m < k; ++m) {
    const long t = static_cast<long>(((m + 0.5) * t_) / double(k));
    raster(row0 + int(m % n_), t) = 1.0f;
  }
}

Raster PopulationCoder::encode(double v) const {
  Raster r(n_, t_);
  encode_into(v, r, 0);
  return r;
}

double PopulationCoder::decode(const Raster& raster, int row0) const {
  if (row0 < 0 || row0 + n_ > raster.rows())
    throw std::invalid_argument("PopulationCoder::decode: raster has too few rows");
  const double count = raster.middleRows(row0, n_).template cast<double>().sum();
  const double per_step = raster.cols() == 1 ? double(t_) : 1.0;  // constant raster
  return decode_count(count * per_step);
}

std::vector<int> image_spike_shape(int rows, int cols) { return {8, rows / 2, (2 * cols) / 4}; }

Raster image_to_spikes(const BinaryImage& f1, const BinaryImage& f2) {
  if (f1.rows() != f2.rows() || f1.cols() != f2.cols())
    throw std::invalid_argument("image_to_spikes: the two frames must have the same size");
  const int h = int(f1.rows()), w = int(f1.cols());
  if (h % 2 != 0 || (2 * w) % 4 != 0 || h == 0)
    throw std::invalid_argument("image_to_spikes: rows must be even and 2*cols a multiple of 4");
  const int ho = h / 2, wo = (2 * w) / 4;
  Raster out(8L * ho * wo, 1);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < 2 * w; ++x) {
      const std::uint8_t px = x < w ? f1(y, x) : f2(y, x - w);
      const int ch = 4 * (y % 2) + (x % 4);
      out((long(ch) * ho + y / 2) * wo + x / 4, 0) = px ? 1.0f : 0.0f;
    }
  return out;
}

}  // namespace neuroservo::snn
