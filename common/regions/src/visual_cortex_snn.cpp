#include "neuroservo/regions/visual_cortex_snn.hpp"

#include "neuroservo/regions/visual_cortex_fovea.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <stdexcept>

#include "checks.hpp"

namespace neuroservo::regions {

namespace {

/// Views in x's order, for the spike records' network names.
constexpr const char* kViewNames[4] = {"a1", "a2", "b1", "b2"};

using detail::wrap_pi;

int output_index(std::string_view name) { return detail::index_of(V1Coding::kOutputs, name); }

}  // namespace

void V1Coding::check(const snn::NetworkDesc& d, const std::string& where) {
  if (d.module != "v1")
    throw std::runtime_error(where + ": describes module '" + d.module + "', not 'v1'");
  if (d.input_shape.size() != 3 || d.input_shape[0] != 8)
    throw std::runtime_error(where + ": V1's input must be an image of shape [8, H, W] (the "
                             "stitched binary frames cut by a 2x4 window)");
  detail::require_outputs(d, kOutputs, "V1", where);
}

V1Coding::Layout V1Coding::layout(const snn::NetworkDesc& d, int frame_rows, int frame_cols,
                                  const std::string& where) {
  Layout l;
  l.frame_rows = frame_rows;
  l.frame_cols = frame_cols;
  l.rows = 2 * d.input_shape[1];
  l.cols = 2 * d.input_shape[2];
  l.bin = std::min(frame_rows / l.rows, frame_cols / l.cols);
  if (l.bin < 1)
    throw std::runtime_error(where + ": frames of " + std::to_string(frame_cols) + " x " +
                             std::to_string(frame_rows) + " px are smaller than the network's " +
                             std::to_string(l.cols) + " x " + std::to_string(l.rows) +
                             " px input per camera");
  if (frame_rows / l.rows != frame_cols / l.cols)
    throw std::runtime_error(where + ": frames of " + std::to_string(frame_cols) + " x " +
                             std::to_string(frame_rows) + " px do not fit the network's " +
                             std::to_string(l.cols) + " x " + std::to_string(l.rows) +
                             " px input per camera (they bin " + std::to_string(frame_cols / l.cols) +
                             "x across but " + std::to_string(frame_rows / l.rows) +
                             "x down): a preset made for frames of another shape");
  l.row0 = (frame_rows - l.bin * l.rows) / 2;
  l.col0 = (frame_cols - l.bin * l.cols) / 2;
  return l;
}

snn::BinaryImage V1Coding::binarise(const Layout& l, const std::uint8_t* frame, int block_px) {
  const int R = l.rows, C = l.cols, b = l.bin;
  Eigen::MatrixXf mean = Eigen::MatrixXf::Zero(R, C);
  for (int y = 0; y < R * b; ++y) {
    const std::uint8_t* row = frame + size_t(l.row0 + y) * size_t(l.frame_cols) + size_t(l.col0);
    float* out = &mean(y / b, 0);
    for (int x = 0; x < C * b; ++x) out[(x / b) * R] += float(row[x]);  // column-major
  }
  mean /= float(b * b);
  const int B = block_px, br = (R + B - 1) / B, bc = (C + B - 1) / B;
  Eigen::MatrixXf block = Eigen::MatrixXf::Zero(br, bc);
  for (int x = 0; x < C; ++x)
    for (int y = 0; y < R; ++y) block(y / B, x / B) = std::max(block(y / B, x / B), mean(y, x));
  Eigen::MatrixXf bg = block;
  for (int j = 0; j < bc; ++j)
    for (int i = 0; i < br; ++i)
      for (int dj = -1; dj <= 1; ++dj)
        for (int di = -1; di <= 1; ++di) {
          const int ii = i + di, jj = j + dj;
          if (ii >= 0 && jj >= 0 && ii < br && jj < bc) bg(i, j) = std::max(bg(i, j), block(ii, jj));
        }
  snn::BinaryImage out(R, C);
  for (int y = 0; y < R; ++y)
    for (int x = 0; x < C; ++x)
      out(y, x) = mean(y, x) < float(kThreshold) * bg(y / B, x / B) ? 1 : 0;
  return out;
}

snn::Raster V1Coding::input(const Layout& l, const std::uint8_t* frame1, const std::uint8_t* frame2) {
  return snn::image_to_spikes(binarise(l, frame1), binarise(l, frame2));
}

std::vector<double> V1Coding::targets(const snn::NetworkDesc& d, const double* x,
                                      const double* radius_px, const double* valid) {
  std::vector<double> t;
  t.reserve(d.output_coding.size());
  for (const snn::CodingDesc& c : d.output_coding) {
    const int i = output_index(c.name);
    const double centre = 0.5 * (c.lo + c.hi);
    double v = i < 12 ? x[i] : i < 16 ? radius_px[i - 12] : valid[i - 16];
    if (!std::isfinite(v)) v = centre;
    else if (i >= 8 && i < 12) v = centre + wrap_pi(v - centre);
    t.push_back(v);
  }
  return t;
}

VisualState V1Coding::decode(const snn::NetworkDesc& d, const std::vector<double>& outputs) {
  VisualState s;
  for (size_t k = 0; k < d.output_coding.size() && k < outputs.size(); ++k) {
    const int i = output_index(d.output_coding[k].name);
    const double v = outputs[k];
    if (i < 8) s.x[i] = v;
    else if (i < 12) s.x[i] = wrap_pi(v);
    else if (i < 16) s.radius_px[size_t(i - 12)] = v;
    else if (i < 20) s.valid[size_t(i - 16)] = v >= 0.5;
  }
  return s;
}

const io::Table<VisualCortexSnn::Params>& VisualCortexSnn::Params::table() {
  using P = Params;
  static const io::Table<P> t{
      "VisualCortexSnn::Params",
      {{&P::fovea_passes, {"fovea_passes", io::in(1, 8), "",
                           "foveal passes per view, each recentred on the last (snn, fovea_model)"}},
       {&P::fovea_alpha, {"fovea_alpha", io::finite(), "",
                          "alpha from the foveal stage, not the global one (snn, fovea_model)"}},
       {&P::axis_near_radii, {"axis_near_radii", io::in(0.5, 100.0), "radii",
                              "the axis stage's near point behind the end face, in the view's "
                              "radius (snn, axis_model)"}},
       {&P::axis_far_radii, {"axis_far_radii", io::in(0.5, 100.0), "radii",
                             "the axis stage's far point behind the end face, at least "
                             "axis_near_radii + 1 (snn, axis_model)"}},
       {&P::axis_gate_rad, {"axis_gate_rad", io::in(0.0, 3.2), "rad",
                            "the axis stage's alpha is used only this close to the foveal one "
                            "(snn, axis_model)"}},
       {&P::axis_passes, {"axis_passes", io::in(1, 4), "",
                          "axis stage runs per point, each recentred on the last answer (snn, "
                          "axis_model)"}},
       {&P::axis_check, {"axis_check", io::finite(), "",
                         "a view whose body along alpha is too short, or whose axis point is off "
                         "every body, is published invalid (snn, axis_model)"}},
       {&P::axis_min_body_radii, {"axis_min_body_radii", io::in(0.0, 100.0), "radii",
                                  "the shortest body axis_check accepts (snn, axis_model)"}},
       {&P::track, {"track", io::finite(), "",
                    "the tracking rule after the networks (snn; regions/view_tracker.hpp)"}},
       {[](P& p) -> double& { return p.tracking.view_agreement_px; },
        ViewTracker::Params::table().spec<double>("view_agreement_px")}}};
  return t;
}

namespace {

/// The frame size and px/µm a V1 model (global or foveal) records; throws naming `where` when
/// they are missing or the calibration's scale differs.
void check_scale(const snn::Provenance& p, const Calibration& calibration, const std::string& where,
                 int* rows, int* cols) {
  const auto& mt = p.metrics;
  if (!mt.contains("frame_rows") || !mt.contains("frame_cols") || !mt.contains("px_per_um"))
    throw std::runtime_error(where + ": records no frame size and scale (frame_rows, "
                             "frame_cols, px_per_um; train it with neuroservo train)");
  *rows = mt["frame_rows"].get<int>();
  *cols = mt["frame_cols"].get<int>();
  for (int c = 0; c < 2; ++c) {
    const double trained = mt["px_per_um"][size_t(c)].get<double>();
    const double here = calibration.px_per_um(c);
    if (std::abs(here - trained) > 1e-3 * trained)
      throw std::runtime_error(
          where + ": was trained on camera " + std::to_string(c + 1) + " frames of " +
          std::to_string(trained) + " px/um (" + std::to_string(*cols) + " x " +
          std::to_string(*rows) + " px), the calibration says " + std::to_string(here) +
          " px/um (another downscale or zoom: train a model on its frames)");
  }
}

/// Adds one run's layer statistics to a stage's entries acc[first..] (created, named
/// prefix + layer, on its first run): spikes, synaptic operations, the dense cost and the rates
/// summed; average_rates then makes the rates means over the step's runs.
void add_run_stats(std::vector<snn::LayerStats>& acc, size_t first,
                   const std::vector<snn::LayerStats>& run, const std::string& prefix) {
  if (acc.size() == first)
    for (snn::LayerStats l : run) {
      l.name = prefix + l.name;
      l.spikes = l.synops = 0;
      l.firing_rate = l.cost_model = 0;
      acc.push_back(l);
    }
  for (size_t j = 0; j < run.size(); ++j) {
    snn::LayerStats& a = acc[first + j];
    a.spikes += run[j].spikes;
    a.synops += run[j].synops;
    a.cost_model += run[j].cost_model;
    a.firing_rate += run[j].firing_rate;
  }
}

/// A stage's entries acc[first..] after its `runs` runs of the step: rates as means a run.
void average_rates(std::vector<snn::LayerStats>& acc, size_t first, int runs) {
  for (size_t j = first; j < acc.size(); ++j) acc[j].firing_rate /= runs;
}

}  // namespace

VisualCortexSnn::VisualCortexSnn(const std::string& model_path, const Calibration& calibration,
                                 const Stages& stages, const Params& params)
    : path_(model_path), params_(params), tracker_(calibration, params.tracking) {
  Params::table().check(params_);
  if (!params_.axis_points_apart())
    throw std::invalid_argument("VisualCortexSnn::Params: axis_far_radii (" +
                                std::to_string(params_.axis_far_radii) +
                                ") must be at least axis_near_radii + 1 (" +
                                std::to_string(params_.axis_near_radii + 1.0) + ")");
  if (!stages.axis.empty() && stages.fovea.empty())
    throw std::invalid_argument("V1's axis stage ('" + stages.axis + "') needs a foveal stage: it "
                                "starts from the end face and alpha the foveal stages found");
  snn::Model m = snn::load_model(model_path, "v1");
  const std::string where = "model file '" + model_path + "'";
  V1Coding::check(m.network.description(), where);
  provenance_ = m.provenance;
  int rows = 0, cols = 0;
  check_scale(provenance_, calibration, where, &rows, &cols);
  layout_ = V1Coding::layout(m.network.description(), rows, cols, where);
  net_ = std::make_unique<snn::Network>(std::move(m.network));
  session_ = std::make_unique<snn::InferenceSession>(*net_);
  // A crop stage's model, checked like the global one and against its frame size.
  auto load_stage = [&](const std::string& fp, bool axis) {
    snn::Model f = snn::load_model(fp, axis ? "v1_axis" : "v1_fovea");
    const std::string fw = (axis ? "axis model file '" : "fovea model file '") + fp + "'";
    if (axis) V1AxisCoding::check(f.network.description(), fw);
    else V1FoveaCoding::check(f.network.description(), fw);
    int fr = 0, fc = 0;
    check_scale(f.provenance, calibration, fw, &fr, &fc);
    if (fr != rows || fc != cols)
      throw std::runtime_error(fw + ": was trained on frames of " + std::to_string(fc) + " x " +
                               std::to_string(fr) + " px, the global model '" + model_path +
                               "' on " + std::to_string(cols) + " x " + std::to_string(rows));
    FoveaStage st;
    st.bin = f.provenance.metrics.value("bin", 1);
    if (st.bin < 1 || st.bin > 8) throw std::runtime_error(fw + ": records a crop bin outside 1..8");
    st.net = std::make_unique<snn::Network>(std::move(f.network));
    st.session = std::make_unique<snn::InferenceSession>(*st.net);
    return st;
  };
  for (const std::string& fp : stages.fovea) fovea_.push_back(load_stage(fp, false));
  if (!stages.axis.empty()) axis_ = load_stage(stages.axis, true);
}

int VisualCortexSnn::refine_axis(const snn::BinaryImage& binary, int view, VisualState& s,
                                 size_t stats_first) {
  const snn::NetworkDesc& ad = axis_.net->description();
  const int R = layout_.frame_rows, C = layout_.frame_cols;
  const int obj = view / 2, cam = view % 2;
  double& u = s.x[4 * obj + 2 * cam];
  double& v = s.x[4 * obj + 2 * cam + 1];
  double& alpha = s.x[8 + view];
  const double radius = s.radius_px[size_t(view)];
  if (!std::isfinite(u) || !std::isfinite(v) || !std::isfinite(alpha) || !(radius > 0)) {
    ++axis_counts_.no_point;
    return 0;
  }
  // A point is used only where its whole crop lies in the frame and on the body seen along α
  // (the training crops did both); the far point comes closer on a short body.
  const double half = 0.5 * ad.input_shape[1] * axis_.bin;
  const double near = params_.axis_near_radii * radius, far = params_.axis_far_radii * radius;
  const double body = V1AxisCoding::body_length(binary, u, v, alpha, radius, far + half);
  bool off = body < params_.axis_min_body_radii * radius;
  const double at[2] = {near, std::min(far, body - half)};  // distances behind the end face
  const int wanted = at[1] >= near + radius ? 2 : near <= body - half ? 1 : 0;
  std::array<double, 2> found[2];
  int n = 0, runs = 0;
  for (int i = 0; i < wanted; ++i) {
    const double D = at[i];
    const double qu = u + D * std::cos(alpha), qv = v + D * std::sin(alpha);
    if (qu < half || qv < half || qu > C - half || qv > R - half) continue;
    found[n] = {qu, qv};
    for (int pass = 0; pass < params_.axis_passes; ++pass) {
      const V1FoveaCoding::Crop c =
          V1FoveaCoding::crop_at(ad, view, found[n][0], found[n][1], R, C, axis_.bin);
      axis_.session->run(V1FoveaCoding::input(binary, c));
      if (recording_spikes()) keep_spikes(std::string("v1/axis ") + kViewNames[view], *axis_.session);
      found[n] = V1AxisCoding::decode(ad, c, axis_.session->decoded());
      add_run_stats(stats_, stats_first, axis_.session->stats(), "axis/");
      ++runs;
    }
    off |= !V1AxisCoding::on_body(binary, found[n][0], found[n][1], alpha, radius);
    ++n;
  }
  if (off && params_.axis_check) {
    s.valid[size_t(view)] = false;
    ++axis_counts_.off_body;
  }
  if (n == 0) {
    ++axis_counts_.no_point;
    return runs;
  }
  // Two points: the angle through them, whatever the end face's error; one: through it and
  // the end face.
  const std::array<double, 2> from = n == 2 ? found[0] : std::array<double, 2>{u, v};
  const std::array<double, 2>& to = found[n - 1];
  const double a = std::atan2(to[1] - from[1], to[0] - from[0]);
  if (std::abs(wrap_pi(a - alpha)) > params_.axis_gate_rad) {
    ++axis_counts_.gated;
    return runs;
  }
  alpha = a;
  ++(n == 2 ? axis_counts_.two_points : axis_counts_.one_point);
  return runs;
}

VisualCortexSnn::~VisualCortexSnn() = default;

VisualState VisualCortexSnn::compute(const cv::Mat& frame1, const cv::Mat& frame2) {
  for (const cv::Mat* f : {&frame1, &frame2})
    if (f->type() != CV_8UC1 || f->rows != layout_.frame_rows || f->cols != layout_.frame_cols ||
        !f->isContinuous())
      throw std::invalid_argument(
          "v1 snn: frames must be continuous CV_8UC1 of " + std::to_string(layout_.frame_cols) +
          " x " + std::to_string(layout_.frame_rows) + " px (the model's, " + path_ + "), got " +
          std::to_string(f->cols) + " x " + std::to_string(f->rows));
  begin_spikes();
  session_->run(V1Coding::input(layout_, frame1.ptr<std::uint8_t>(), frame2.ptr<std::uint8_t>()));
  keep_spikes("v1/global", *session_);
  VisualState s = V1Coding::decode(net_->description(), session_->decoded());
  stats_ = session_->stats();
  if (fovea_.empty()) return tracked(std::move(s));

  const int R = layout_.frame_rows, C = layout_.frame_cols;
  const snn::BinaryImage binary[2] = {
      V1FoveaCoding::binarise(frame1.ptr<std::uint8_t>(), R, C),
      V1FoveaCoding::binarise(frame2.ptr<std::uint8_t>(), R, C)};
  for (size_t k = 0; k < fovea_.size(); ++k) {
    FoveaStage& st = fovea_[k];
    const snn::NetworkDesc& fd = st.net->description();
    const bool last = k + 1 == fovea_.size();
    const int passes = last ? params_.fovea_passes : 1;
    const size_t first = stats_.size();
    for (int view = 0; view < 4; ++view) {
      const int obj = view / 2, cam = view % 2;
      double& u = s.x[4 * obj + 2 * cam];
      double& v = s.x[4 * obj + 2 * cam + 1];
      for (int pass = 0; pass < passes; ++pass) {
        const V1FoveaCoding::Crop c = V1FoveaCoding::crop_at(fd, view, u, v, R, C, st.bin);
        st.session->run(V1FoveaCoding::input(binary[cam], c));
        if (recording_spikes())
          keep_spikes("v1/fovea" + std::to_string(k) + " " + kViewNames[view], *st.session);
        const V1FoveaCoding::View w = V1FoveaCoding::decode(fd, c, st.session->decoded());
        u = w.u;
        v = w.v;
        if (params_.fovea_alpha) s.x[8 + view] = w.alpha;
        add_run_stats(stats_, first, st.session->stats(), "fovea" + std::to_string(k) + "/");
      }
    }
    average_rates(stats_, first, 4 * passes);
  }
  if (axis_.net) {
    const size_t first = stats_.size();
    int runs = 0;
    for (int view = 0; view < 4; ++view) runs += refine_axis(binary[view % 2], view, s, first);
    average_rates(stats_, first, runs);
  }
  return tracked(std::move(s));
}

VisualState VisualCortexSnn::tracked(VisualState s) {
  if (!params_.track) return s;
  std::array<Eigen::Vector3d, 4> meas;
  for (int o = 0; o < 2; ++o)
    for (int c = 0; c < 2; ++c)
      meas[task::view(o, c)] = Eigen::Vector3d(s.x.u(o, c), s.x.v(o, c), s.x.alpha(o, c));
  task::StateX x = tracker_.track(meas, s.valid);
  for (int o = 0; o < 2; ++o)
    for (int c = 0; c < 2; ++c) {
      const int idx = task::view(o, c);
      if (s.valid[idx]) continue;
      // Never accepted: unknown (as the teacher publishes it; VH then reports the state
      // invalid), not the networks' answer, which they flagged or the rule refused.
      if (std::isfinite(x.u(o, c))) tracker_.height_from_other_view(x, s.valid, o, c);
    }
  s.x = x;
  tracker_.published(s.x);
  return s;
}

}  // namespace neuroservo::regions
