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
  held_ = {};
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

  VisualState out = held_;
  for (int o = 0; o < 2; ++o) {
    for (int c = 0; c < 2; ++c) {
      const auto& of = f[c].object[o];
      const int idx = 2 * o + c;
      out.valid[idx] = of.reliable && !f[c].identity_ambiguous;
      if (!out.valid[idx]) continue;
      out.x[4 * o + 2 * c] = of.uv.x();
      out.x[4 * o + 2 * c + 1] = of.uv.y();
      out.x[8 + 2 * o + c] = of.alpha_rad;
      out.radius_px[idx] = of.radius_px;
    }
  }
  // Keep a camera's result as the next hint only when its objects were found reliably; an
  // unreliable result would hand a wrong identity to the next frame.
  for (int c = 0; c < 2; ++c) {
    if (f[c].object[0].reliable || f[c].object[1].reliable) last_[c] = f[c];
  }
  held_ = out;
  held_.valid = {};
  return out;
}

}  // namespace neuroservo::regions
