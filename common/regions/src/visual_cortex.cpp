#include "neuroservo/regions/visual_cortex.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace neuroservo::regions {

VisualCortexTeacher::VisualCortexTeacher(const Calibration& calibration, const Params& params)
    : cal_(calibration) {
  cal_.validate();
  set_params(params);
}

void VisualCortexTeacher::set_params(const Params& params) {
  if (params.max_extrapolation_steps < 0 || params.max_extrapolation_steps > 1000)
    throw std::invalid_argument(
        "VisualCortexTeacher::Params.max_extrapolation_steps must be in [0, 1000], got " +
        std::to_string(params.max_extrapolation_steps));
  if (!(params.gate_px >= 0) || !(params.gate_growth_px >= 0) ||
      !std::isfinite(params.gate_px + params.gate_growth_px))
    throw std::invalid_argument("VisualCortexTeacher::Params.gate_px and gate_growth_px must be "
                                "finite and >= 0, got " + std::to_string(params.gate_px) + ", " +
                                std::to_string(params.gate_growth_px));
  if (!(params.identity_max_mismatch_um > 0))
    throw std::invalid_argument(
        "VisualCortexTeacher::Params.identity_max_mismatch_um must be > 0, got " +
        std::to_string(params.identity_max_mismatch_um));
  std::array<vision::FeatureExtractor, 2> ex;
  for (int c = 0; c < 2; ++c) {
    vision::FeatureExtractor::Params p = params.extractor;
    if (params.use_known_geometry) {
      const double k = cal_.px_per_um(c);
      for (int o = 0; o < 2; ++o) {
        p.expected_radius_px[o] = cal_.radius_um[o] * k;
        p.max_length_px[o] = std::isfinite(cal_.length_um[o]) ? 1.05 * cal_.length_um[o] * k : 0.0;
      }
    }
    ex[c] = vision::FeatureExtractor(p);  // validates, naming the field
  }
  extractors_ = ex;
  params_ = params;
}

void VisualCortexTeacher::reset() {
  last_ = {};
  tracks_ = {};
}

VisualState VisualCortexTeacher::step(const cv::Mat& frame1, const cv::Mat& frame2) {
  std::array<vision::Features, 2> f;
  const cv::Mat* frames[2] = {&frame1, &frame2};
  for (int c = 0; c < 2; ++c) {
    const vision::Features* hint = last_[c] ? &*last_[c] : nullptr;
    f[c] = extractors_[c].extract(*frames[c], hint);
  }
  vision::VerticalCalibration vc;
  for (int c = 0; c < 2; ++c) {
    vc.v0_px[c] = cal_.v0_px[c];
    vc.px_per_um[c] = cal_.px_per_um(c);
  }
  vc.max_mismatch_um = params_.identity_max_mismatch_um;
  vision::resolve_identities(f[0], f[1], vc);

  VisualState out;
  for (int o = 0; o < 2; ++o) {
    for (int c = 0; c < 2; ++c) {
      const auto& of = f[c].object[o];
      const int idx = 2 * o + c;
      out.valid[idx] = of.reliable && !f[c].identity_ambiguous;
      Track& tr = tracks_[idx];
      const Eigen::Vector3d m(of.uv.x(), of.uv.y(), of.alpha_rad);
      if (out.valid[idx] && tr.last && params_.gate_px > 0) {
        Eigen::Vector3d pred = *tr.last;
        const int steps = std::min(tr.age, params_.max_extrapolation_steps);
        if (tr.velocity) pred += *tr.velocity * static_cast<double>(steps);
        const double gate = params_.gate_px + params_.gate_growth_px * tr.age;
        if ((m.head<2>() - pred.head<2>()).norm() > gate) out.valid[idx] = false;
      }
      if (out.valid[idx]) {
        if (tr.last && tr.age == 1) {
          Eigen::Vector3d v = m - *tr.last;
          v[2] = std::remainder(v[2], 2 * M_PI);
          tr.velocity = v;
        } else {
          tr.velocity.reset();
        }
        tr.last = m;
        tr.age = 0;
        out.radius_px[idx] = of.radius_px;
      }
    }
  }
  for (int o = 0; o < 2; ++o) {
    for (int c = 0; c < 2; ++c) {
      const int idx = 2 * o + c;
      Track& tr = tracks_[idx];
      ++tr.age;  // now: steps since `last` as of the next call
      if (!tr.last) continue;  // never seen: NaN
      Eigen::Vector3d e = *tr.last;
      if (!out.valid[idx] && tr.velocity)
        e += *tr.velocity * static_cast<double>(std::min(tr.age - 1, params_.max_extrapolation_steps));
      out.x[4 * o + 2 * c] = e[0];
      out.x[4 * o + 2 * c + 1] = e[1];
      out.x[8 + 2 * o + c] = std::remainder(e[2], 2 * M_PI);
    }
  }
  for (int o = 0; o < 2; ++o) {
    for (int c = 0; c < 2; ++c) {
      const int oc = 1 - c;
      if (out.valid[2 * o + c] || !out.valid[2 * o + oc]) continue;
      // Height from the other view: z = (v0_o − v_o)/k_o, v_c = v0_c − k_c z.
      const double z = (cal_.v0_px[oc] - out.x[4 * o + 2 * oc + 1]) / cal_.px_per_um(oc);
      out.x[4 * o + 2 * c + 1] = cal_.v0_px[c] - cal_.px_per_um(c) * z;
    }
  }
  // Keep a camera's result as the next hint only when its objects were found reliably; an
  // unreliable result would hand a wrong identity to the next frame.
  for (int c = 0; c < 2; ++c) {
    if (f[c].object[0].reliable || f[c].object[1].reliable) last_[c] = f[c];
  }
  return out;
}

}  // namespace neuroservo::regions
