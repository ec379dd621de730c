/// @file eval_perception_v1.cpp
/// `neuroservo eval perception --module v1`: V1's spiking network (VisualCortexSnn, the backend
/// itself, frames in and VisualState out) on a v1 test set against the rig's truth, beside the
/// classical teacher (VisualCortexTeacher with the exact calibration, reset before every sample:
/// the samples are independent states, so no track helps it) on the same frames.
/// Per feature: the error's mean, std (the Gaussian fit by maximum likelihood, as Fig. 7 / Table
/// II report), rms, median |error| and a robust σ (1.4826 MAD), since the tails dominate. Positions
/// pooled over the 8 coordinates, in px of the frames and of the full resolution (× downscale);
/// angles pooled over the 4 views (wrapped difference, rad); radii. Views split into separated and
/// overlapping ones: a camera's views overlap when the two objects' projected axis segments (from
/// the end-face centre along α, of length L·px/µm, an upper bound of the projected length) come
/// closer than R_a + R_b px. Validity against the truth's `valid` (positive = the view is
/// flagged unreliable). Per layer of the SNN (Fig. 10): firing rate, synaptic operations done and
/// the dense cost of eqs. 5–6, means over the samples. Batch-1 time per step of both (1 thread).
#include "eval_perception.hpp"
#include "h5_read.hpp"

#include <H5Cpp.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>

#include <neuroservo/evaluation/exact_calibration.hpp>
#include <neuroservo/io/config.hpp>
#include <neuroservo/io/home.hpp>
#include <neuroservo/regions/visual_cortex.hpp>
#include <neuroservo/regions/visual_cortex_fovea.hpp>
#include <neuroservo/regions/visual_cortex_snn.hpp>
#include <neuroservo/sim/config.hpp>
#include <neuroservo/sim/rig.hpp>

namespace neuroservo::cli {

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

/// Errors of one quantity; summarised as the Gaussian fit and robust figures.
struct Errors {
  std::vector<double> e;
  void add(double v) {
    if (std::isfinite(v)) e.push_back(v);
  }
  json summary(double scale = 1.0) const {
    json j;
    j["n"] = e.size();
    if (e.empty()) return j;
    double s = 0, s2 = 0;
    for (double v : e) {
      s += v * scale;
      s2 += v * v * scale * scale;
    }
    const double n = double(e.size()), mean = s / n;
    std::vector<double> a;
    for (double v : e) a.push_back(std::abs(v * scale));
    std::sort(a.begin(), a.end());
    std::vector<double> c;
    for (double v : e) c.push_back(v * scale);
    std::sort(c.begin(), c.end());
    const double med = c[c.size() / 2];
    std::vector<double> dev;
    for (double v : c) dev.push_back(std::abs(v - med));
    std::sort(dev.begin(), dev.end());
    j["mean"] = mean;
    j["std"] = std::sqrt(std::max(0.0, s2 / n - mean * mean));
    j["rms"] = std::sqrt(s2 / n);
    j["median_abs"] = a[a.size() / 2];
    j["p95_abs"] = a[std::min(a.size() - 1, size_t(0.95 * double(a.size())))];
    j["sigma_mad"] = 1.4826 * dev[dev.size() / 2];
    return j;
  }
};

/// Everything measured of one backend.
struct Tally {
  std::map<std::string, Errors> feature;  // per output name
  Errors position, angle, radius;          // pooled (frame px, rad, frame px)
  Errors pos_separated, pos_overlapping, ang_separated, ang_overlapping;
  long tp = 0, fp = 0, fn = 0, tn = 0;  // positive: flagged unreliable, truth: not valid
  // positive: flagged unreliable, label: the end face covered (V1FoveaCoding::end_face_covered)
  long ctp = 0, cfp = 0, cfn = 0, ctn = 0;
  Errors pos_published;  // positions of the views published valid
  long non_finite = 0;                  // coordinates published as NaN
  std::vector<double> ms;
  json to_json(double downscale) const {
    json j;
    for (const auto& [k, e] : feature)
      j["features"][k] = e.summary(k.rfind("alpha", 0) == 0 || k.rfind("radius", 0) == 0 ? 1.0 : 1.0);
    j["position_px"] = position.summary();
    j["position_full_res_px"] = position.summary(downscale);
    j["angle_rad"] = angle.summary();
    j["radius_px"] = radius.summary();
    j["separated"] = {{"position_full_res_px", pos_separated.summary(downscale)},
                      {"angle_rad", ang_separated.summary()}};
    j["overlapping"] = {{"position_full_res_px", pos_overlapping.summary(downscale)},
                        {"angle_rad", ang_overlapping.summary()}};
    j["validity"] = {{"flagged_unreliable_and_truth_invalid", tp},
                     {"flagged_unreliable_but_truth_valid", fp},
                     {"missed_truth_invalid", fn},
                     {"valid_and_truth_valid", tn},
                     {"precision_unreliable", tp + fp ? json(double(tp) / double(tp + fp)) : json()},
                     {"recall_unreliable", tp + fn ? json(double(tp) / double(tp + fn)) : json()},
                     {"precision_valid", tn + fn ? json(double(tn) / double(tn + fn)) : json()},
                     {"recall_valid", tn + fp ? json(double(tn) / double(tn + fp)) : json()}};
    j["covered_label"] = {
        {"rule", "end-face centre within the other object's projected radius of its projected "
                 "axis segment (V1FoveaCoding::end_face_covered)"},
        {"flagged_and_covered", ctp}, {"flagged_but_not_covered", cfp},
        {"covered_not_flagged", cfn}, {"neither", ctn},
        {"precision", ctp + cfp ? json(double(ctp) / double(ctp + cfp)) : json()},
        {"recall", ctp + cfn ? json(double(ctp) / double(ctp + cfn)) : json()}};
    j["position_full_res_px_published_valid"] = pos_published.summary(downscale);
    j["non_finite_coordinates"] = non_finite;
    if (!ms.empty()) {
      std::vector<double> m = ms;
      std::sort(m.begin(), m.end());
      double s = 0;
      for (double v : m) s += v;
      j["step_ms"] = {{"mean", s / double(m.size())}, {"median", m[m.size() / 2]},
                      {"p95", m[std::min(m.size() - 1, size_t(0.95 * double(m.size())))]}};
    }
    return j;
  }
};

double segment_distance(Eigen::Vector2d p1, Eigen::Vector2d d1, Eigen::Vector2d p2,
                        Eigen::Vector2d d2, double len) {
  // Distance of two segments p + t d (t ∈ [0, len]): the minimum over endpoints projected on
  // the other segment (exact unless they cross, which the crossing test covers).
  auto point_seg = [len](const Eigen::Vector2d& q, const Eigen::Vector2d& p, const Eigen::Vector2d& d) {
    const double t = std::clamp((q - p).dot(d), 0.0, len);
    return (q - (p + t * d)).norm();
  };
  const Eigen::Vector2d a1 = p1 + len * d1, b1 = p2 + len * d2;
  auto cross = [](const Eigen::Vector2d& a, const Eigen::Vector2d& b) { return a.x() * b.y() - a.y() * b.x(); };
  const double den = cross(d1, d2);
  if (std::abs(den) > 1e-12) {
    const double t = cross(p2 - p1, d2) / den, u = cross(p2 - p1, d1) / den;
    if (t >= 0 && t <= len && u >= 0 && u <= len) return 0.0;
  }
  return std::min({point_seg(p1, p2, d2), point_seg(a1, p2, d2), point_seg(p2, p1, d1),
                   point_seg(b1, p1, d1)});
}

void tally(Tally& t, const regions::VisualState& st, const double* x, const double* radius,
           const double* valid, const std::array<bool, 2>& overlap_cam,
           const std::array<bool, 4>& covered) {
  static const char* kNames[12] = {"u_a1", "v_a1", "u_a2", "v_a2", "u_b1", "v_b1",
                                   "u_b2", "v_b2", "alpha_a1", "alpha_a2", "alpha_b1", "alpha_b2"};
  for (int i = 0; i < 12; ++i) {
    double e = st.x[i] - x[i];
    if (i >= 8) e = std::remainder(e, 2.0 * M_PI);
    if (!std::isfinite(st.x[i])) {
      ++t.non_finite;
      continue;
    }
    t.feature[kNames[i]].add(e);
    const int cam = i < 8 ? (i / 2) % 2 : (i - 8) % 2;
    const bool ov = overlap_cam[size_t(cam)];
    if (i < 8) {
      t.position.add(e);
      (ov ? t.pos_overlapping : t.pos_separated).add(e);
    } else {
      t.angle.add(e);
      (ov ? t.ang_overlapping : t.ang_separated).add(e);
    }
  }
  static const char* kRadius[4] = {"radius_a1", "radius_a2", "radius_b1", "radius_b2"};
  for (int v = 0; v < 4; ++v) {
    const double e = st.radius_px[size_t(v)] - radius[v];
    t.feature[kRadius[v]].add(e);
    t.radius.add(e);
    const bool truth_valid = valid[v] >= 0.5, flagged = !st.valid[size_t(v)];
    if (flagged && !truth_valid) ++t.tp;
    else if (flagged) ++t.fp;
    else if (!truth_valid) ++t.fn;
    else ++t.tn;
    const bool cov = covered[size_t(v)];
    (flagged ? (cov ? t.ctp : t.cfp) : (cov ? t.cfn : t.ctn))++;
    if (!flagged) {
      const int obj = v / 2, cam = v % 2;
      for (int j = 0; j < 2; ++j)
        if (std::isfinite(st.x[4 * obj + 2 * cam + j]))
          t.pos_published.add(st.x[4 * obj + 2 * cam + j] - x[4 * obj + 2 * cam + j]);
    }
  }
}

}  // namespace

int run_eval_perception_v1(const EvalPerceptionOptions& o) {
  try {
    const cli::h5::In f(o.data);
    const std::string dm = f.attr_string("module");
    if (dm != "v1")
      throw std::runtime_error("--data '" + o.data + "' is a '" + dm +
                               "' dataset; eval perception --module v1 needs a 'v1' one");
    // The rig the set was rendered with: its exact calibration for the teacher and for the snn
    // backend's scale check.
    const std::string rig_yaml = f.attr_string("rig_config");
    io::ConfigReader rig_reader(YAML::Load(rig_yaml), "rig_config of '" + o.data + "'");
    const sim::Rig rig(sim::read_rig_config(rig_reader));
    const regions::Calibration cal = evaluation::exact_calibration(rig, "exact (test set's rig)");
    const double downscale = f.attr_double("downscale");

    if (!o.axis.empty() && o.fovea.empty())
      throw std::runtime_error("--axis needs --fovea (it starts from the foveal stages' answer)");
    // The test set's frames are independent states, not a sequence: the tracking rule (memory
    // across frames) does not apply; this measures the networks frame by frame.
    regions::VisualCortexSnn::Params v1 = o.v1;
    v1.track = false;
    regions::VisualCortexSnn snn(o.model, cal, {o.fovea, o.axis}, v1);
    const auto [rows, cols] = snn.frame_size();
    const cli::h5::Array x = f.read("x", 12), radius = f.read("radius_px", 4),
                         valid = f.read("valid", 4);
    H5::H5File file(o.data, H5F_ACC_RDONLY);
    H5::DataSet frames = file.openDataSet("frames");
    H5::DataSpace space = frames.getSpace();
    hsize_t dims[4] = {0, 0, 0, 0};
    space.getSimpleExtentDims(dims);
    if (int(dims[2]) != rows || int(dims[3]) != cols)
      throw std::runtime_error("--data '" + o.data + "' has frames of " + std::to_string(dims[3]) +
                               " x " + std::to_string(dims[2]) + " px, the model was trained on " +
                               std::to_string(cols) + " x " + std::to_string(rows));
    const size_t n = o.count > 0 ? std::min<size_t>(size_t(o.count), x.rows()) : x.rows();
    std::optional<regions::VisualCortexTeacher> teacher;
    if (o.teacher) teacher.emplace(cal, regions::VisualCortexTeacher::Params{});

    fs::create_directories(o.out);
    std::ofstream csv(fs::path(o.out) / "v1_errors.csv");
    csv << "sample,backend,feature,error,overlap\n";
    Tally ts, tt;
    std::map<std::string, std::array<double, 4>> layer_acc;  // rate, synops, cost, count
    std::vector<std::string> layer_order;
    std::vector<std::uint8_t> buf(size_t(2) * rows * cols);
    const hsize_t count[4] = {1, 2, dims[2], dims[3]};
    H5::DataSpace mem(4, count);
    const double len_px[2] = {cal.length_um[0], cal.length_um[1]};
    long n_overlap_cam = 0;
    for (size_t i = 0; i < n; ++i) {
      const hsize_t start[4] = {i, 0, 0, 0};
      space.selectHyperslab(H5S_SELECT_SET, count, start);
      frames.read(buf.data(), H5::PredType::NATIVE_UINT8, mem, space);
      const cv::Mat f1(rows, cols, CV_8UC1, buf.data());
      const cv::Mat f2(rows, cols, CV_8UC1, buf.data() + size_t(rows) * cols);
      const double* xi = &x.v[12 * i];
      std::array<bool, 2> ov{};
      for (int c = 0; c < 2; ++c) {
        const double k = cal.px_per_um(c);
        const Eigen::Vector2d pa(xi[4 * 0 + 2 * c], xi[4 * 0 + 2 * c + 1]),
            pb(xi[4 * 1 + 2 * c], xi[4 * 1 + 2 * c + 1]);
        const double aa = xi[8 + c], ab = xi[10 + c];
        const double d = segment_distance(pa, {std::cos(aa), std::sin(aa)}, pb,
                                          {std::cos(ab), std::sin(ab)},
                                          std::max(len_px[0], len_px[1]) * k);
        ov[size_t(c)] = d < (cal.radius_um[0] + cal.radius_um[1]) * k;
        n_overlap_cam += ov[size_t(c)];
      }
      std::array<bool, 4> covered{};
      for (int v = 0; v < 4; ++v)
        covered[size_t(v)] = regions::V1FoveaCoding::end_face_covered(
            xi, &radius.v[4 * i], v, cal.length_um[size_t(1 - v / 2)] * cal.px_per_um(v % 2));
      snn.reset();  // independent samples: nothing carried from one to the next
      auto t0 = std::chrono::steady_clock::now();
      const regions::VisualState s = snn.step(std::uint64_t(i), f1, f2);
      ts.ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
      tally(ts, s, xi, &radius.v[4 * i], &valid.v[4 * i], ov, covered);
      for (const auto& l : snn.last_stats()) {
        if (!layer_acc.count(l.name)) layer_order.push_back(l.name);
        auto& a = layer_acc[l.name];
        a[0] += l.firing_rate;
        a[1] += double(l.synops);
        a[2] = l.cost_model;
        a[3] += 1;
      }
      for (int j = 0; j < 12; ++j)
        csv << i << ",snn," << j << "," << (j >= 8 ? std::remainder(s.x[j] - xi[j], 2 * M_PI) : s.x[j] - xi[j])
            << "," << int(ov[size_t(j < 8 ? (j / 2) % 2 : (j - 8) % 2)]) << "\n";
      if (teacher) {
        teacher->reset();
        t0 = std::chrono::steady_clock::now();
        const regions::VisualState st = teacher->step(f1, f2);
        tt.ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
        tally(tt, st, xi, &radius.v[4 * i], &valid.v[4 * i], ov, covered);
        for (int j = 0; j < 12; ++j)
          csv << i << ",teacher," << j << ","
              << (j >= 8 ? std::remainder(st.x[j] - xi[j], 2 * M_PI) : st.x[j] - xi[j]) << ","
              << int(ov[size_t(j < 8 ? (j / 2) % 2 : (j - 8) % 2)]) << "\n";
      }
    }
    json j;
    j["module"] = "v1";
    j["model"] = o.model;
    j["preset"] = snn.provenance().preset;
    j["T"] = snn.network().description().steps;
    if (snn.has_fovea())
      j["fovea"] = {{"models", o.fovea}, {"passes", o.v1.fovea_passes}, {"alpha_from", o.v1.fovea_alpha ? "fovea" : "global"}};
    if (snn.has_axis()) {
      const auto& a = snn.axis_counts();
      j["axis"] = {{"model", o.axis},
                   {"near_radii", o.v1.axis_near_radii},
                   {"far_radii", o.v1.axis_far_radii},
                   {"gate_rad", o.v1.axis_gate_rad},
                   {"passes", o.v1.axis_passes},
                   {"views", {{"two_points", a.two_points},
                              {"one_point", a.one_point},
                              {"gated", a.gated},
                              {"no_point", a.no_point},
                              {"off_body_published_invalid", a.off_body}}}};
    }
    j["data"] = {{"file", o.data}, {"seed", f.attr_double("seed")}, {"samples", n},
                 {"downscale", downscale}, {"frame", {cols, rows}}};
    j["overlapping_camera_views"] = n_overlap_cam;
    j["units"] = "positions in px of the frames (position_px) and of the full resolution "
                 "(position_full_res_px = x downscale); angles rad; radii px of the frames";
    j["snn"] = ts.to_json(downscale);
    if (teacher) j["teacher"] = tt.to_json(downscale);
    for (const std::string& name : layer_order) {
      const auto& a = layer_acc[name];
      j["layers"].push_back({{"name", name},
                             {"firing_rate", a[0] / a[3]},
                             {"synops", a[1] / a[3]},
                             {"dense_cost", a[2]}});
    }
    const fs::path jp = fs::path(o.out) / "perception_v1.json";
    std::ofstream(jp) << j.dump(2) << "\n";
    csv.close();
    std::cout << "v1 on " << n << " samples: snn position error (full-resolution px) mean "
              << j["snn"]["position_full_res_px"]["mean"] << " std "
              << j["snn"]["position_full_res_px"]["std"] << ", angle std "
              << j["snn"]["angle_rad"]["std"] << " rad; step " << j["snn"]["step_ms"]["median"]
              << " ms (median)\n";
    if (teacher)
      std::cout << "teacher: position mean " << j["teacher"]["position_full_res_px"]["mean"]
                << " std " << j["teacher"]["position_full_res_px"]["std"] << ", angle std "
                << j["teacher"]["angle_rad"]["std"] << " rad; step "
                << j["teacher"]["step_ms"]["median"] << " ms\n";
    if (o.plot) {
      const std::string cmd = "/usr/bin/python3 '" + io::resolve_data("plot/fig7_v1.py") + "' '" +
                              o.out + "'";
      if (std::system(cmd.c_str()) != 0)
        std::cerr << "eval perception: the figures were not drawn (" << cmd
                  << " failed; python3-matplotlib installed?)\n";
    }
    std::cout << "  wrote " << jp.string() << "\n";
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "neuroservo eval perception: " << e.what() << "\n";
    return 2;
  }
}

}  // namespace neuroservo::cli
