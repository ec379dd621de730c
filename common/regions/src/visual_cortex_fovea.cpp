#include "neuroservo/regions/visual_cortex_fovea.hpp"

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "checks.hpp"

#include "neuroservo/regions/visual_cortex_snn.hpp"

namespace neuroservo::regions {

namespace {

using detail::wrap_pi;

int output_index(std::string_view name) { return detail::index_of(V1FoveaCoding::kOutputs, name); }

/// A crop network's module and input: a square crop [1, P, P], P even, at least 8.
void check_crop_input(const snn::NetworkDesc& d, const std::string& module, const char* what,
                      const std::string& where) {
  if (d.module != module)
    throw std::runtime_error(where + ": describes module '" + d.module + "', not '" + module + "'");
  if (d.input_shape.size() != 3 || d.input_shape[0] != 1 || d.input_shape[1] != d.input_shape[2] ||
      d.input_shape[1] % 2 != 0 || d.input_shape[1] < 8)
    throw std::runtime_error(where + ": V1's " + what + " input must be a square crop [1, P, P] "
                             "with P even and at least 8");
}

}  // namespace

void V1FoveaCoding::check(const snn::NetworkDesc& d, const std::string& where) {
  check_crop_input(d, "v1_fovea", "foveal", where);
  detail::require_outputs(d, kOutputs, "V1 fovea", where);
}

void V1AxisCoding::check(const snn::NetworkDesc& d, const std::string& where) {
  check_crop_input(d, "v1_axis", "axis stage's", where);
  detail::require_outputs(d, kOutputs, "V1 axis", where);
}

double V1AxisCoding::offset(const V1FoveaCoding::Crop& c, double u, double v, double alpha) {
  const double ca = std::cos(alpha), sa = std::sin(alpha);
  if (!std::isfinite(u) || !std::isfinite(v) || !std::isfinite(alpha) || std::abs(ca) < std::sin(0.2))
    return std::numeric_limits<double>::quiet_NaN();
  return v + (c.mid_u() - u) * sa / ca - c.mid_v();
}

std::vector<double> V1AxisCoding::targets(const snn::NetworkDesc& d, const V1FoveaCoding::Crop& c,
                                          double u, double v, double alpha) {
  double x = offset(c, u, v, alpha);
  const snn::CodingDesc& cd = d.output_coding.at(0);
  if (!std::isfinite(x)) x = 0.5 * (cd.lo + cd.hi);
  return {x};
}

bool V1AxisCoding::on_body(const snn::BinaryImage& binary, double u, double v, double alpha,
                           double radius_px) {
  const double h = 0.5 * radius_px, nu = -std::sin(alpha), nv = std::cos(alpha);
  for (const double t : {0.0, -h, h}) {
    const double x = u + t * nu, y = v + t * nv;
    if (!std::isfinite(x) || !std::isfinite(y)) return false;
    const long c = std::lround(x), r = std::lround(y);
    if (r < 0 || c < 0 || r >= binary.rows() || c >= binary.cols() || binary(r, c) == 0)
      return false;
  }
  return true;
}

double V1AxisCoding::body_length(const snn::BinaryImage& binary, double u, double v,
                                 double alpha, double radius_px, double max_px) {
  const double cu = std::cos(alpha), sv = std::sin(alpha);
  double last_on = 0.0;
  for (double t = 0.5 * radius_px; t <= max_px; t += 1.0) {
    if (on_body(binary, u + t * cu, v + t * sv, alpha, radius_px)) last_on = t;
    else if (t - last_on >= 3.0) break;
  }
  return last_on;
}

std::array<double, 2> V1AxisCoding::decode(const snn::NetworkDesc&, const V1FoveaCoding::Crop& c,
                                           const std::vector<double>& outputs) {
  return {c.mid_u(), c.mid_v() + (outputs.empty() ? 0.0 : outputs[0])};
}

V1FoveaCoding::Crop V1FoveaCoding::crop_at(const snn::NetworkDesc& d, int view, double u,
                                           double v, int rows, int cols, int bin) {
  if (bin < 1) throw std::invalid_argument("V1FoveaCoding: bin must be >= 1, got " + std::to_string(bin));
  Crop c;
  c.size = d.input_shape.at(1);
  c.bin = bin;
  c.mirrored = mirrored(view);
  // A coordinate beyond the frame (or NaN) is put back on it: the crop then shows what is there.
  auto centre = [](double x, int n) {
    return std::isfinite(x) ? int(std::lround(std::clamp(x, 0.0, double(n - 1)))) : n / 2;
  };
  c.cu = centre(u, cols);
  c.cv = centre(v, rows);
  return c;
}

snn::BinaryImage V1FoveaCoding::binarise(const std::uint8_t* frame, int rows, int cols) {
  V1Coding::Layout l;
  l.frame_rows = l.rows = rows;
  l.frame_cols = l.cols = cols;
  l.bin = 1;
  return V1Coding::binarise(l, frame, kBackgroundPx);
}

snn::Raster V1FoveaCoding::input(const snn::BinaryImage& binary, const Crop& c) {
  const int P = c.size, b = c.bin, h = P * b / 2;
  snn::Raster r = snn::Raster::Zero(long(P) * P, 1);
  for (int i = 0; i < P; ++i)
    for (int j = 0; j < P; ++j) {
      int on = 0, in = 0;
      for (int bi = 0; bi < b; ++bi) {
        const int y = c.cv - h + i * b + bi;
        if (y < 0 || y >= binary.rows()) continue;
        for (int bj = 0; bj < b; ++bj) {
          const int k = j * b + bj;  // frame column k of the crop, mirrored or not
          const int x = c.mirrored ? c.cu + h - 1 - k : c.cu - h + k;
          if (x < 0 || x >= binary.cols()) continue;
          ++in;
          on += binary(y, x) != 0;
        }
      }
      if (in > 0 && 2 * on >= in) r(long(i) * P + j, 0) = 1;
    }
  return r;
}

bool V1FoveaCoding::end_face_covered(const double* x, const double* radius_px, int view,
                                     double other_length_px) {
  const int obj = view / 2, cam = view % 2, other = 2 * (1 - obj) + cam;
  const Eigen::Vector2d p(x[4 * obj + 2 * cam], x[4 * obj + 2 * cam + 1]);
  const Eigen::Vector2d q(x[4 * (1 - obj) + 2 * cam], x[4 * (1 - obj) + 2 * cam + 1]);
  const double a = x[8 + other];
  if (!p.allFinite() || !q.allFinite() || !std::isfinite(a)) return false;
  const Eigen::Vector2d d(std::cos(a), std::sin(a));
  const double t = std::clamp((p - q).dot(d), 0.0, other_length_px);
  return (p - (q + t * d)).norm() < radius_px[other];
}

std::vector<double> V1FoveaCoding::targets(const snn::NetworkDesc& d, const Crop& c, double u,
                                           double v, double alpha) {
  const double s = c.mirrored ? -1.0 : 1.0;
  const double value[3] = {s * (u - c.mid_u()), v - c.mid_v(),
                           wrap_pi(c.mirrored ? M_PI - alpha : alpha)};
  std::vector<double> t;
  for (const snn::CodingDesc& cd : d.output_coding) {
    double x = value[output_index(cd.name)];
    if (!std::isfinite(x)) x = 0.5 * (cd.lo + cd.hi);  // no feature: the range's centre
    t.push_back(x);
  }
  return t;
}

V1FoveaCoding::View V1FoveaCoding::decode(const snn::NetworkDesc& d, const Crop& c,
                                          const std::vector<double>& outputs) {
  double value[3] = {0, 0, 0};
  for (size_t k = 0; k < d.output_coding.size() && k < outputs.size(); ++k)
    value[output_index(d.output_coding[k].name)] = outputs[k];
  const double s = c.mirrored ? -1.0 : 1.0;
  View w;
  w.u = c.mid_u() + s * value[0];
  w.v = c.mid_v() + value[1];
  w.alpha = wrap_pi(c.mirrored ? M_PI - value[2] : value[2]);
  return w;
}

}  // namespace neuroservo::regions
