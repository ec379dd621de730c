/// @file eval_perception_vh.cpp
/// `neuroservo eval perception --module vh`: VH's network (regions/high_visual_cortex_snn.hpp)
/// and the classical teacher (eqs. 9–11, HighVisualCortexTeacher) on the same test samples, both
/// against the certified truth of the set. The paper's Fig. 7 / Table II are the error
/// distributions of r, θ, φ with Gaussian fits (the maximum-likelihood fit: mean and std);
/// Fig. 10 the firing rate per layer, with the synaptic operations done beside the dense cost of
/// eqs. 5–6. The angles are scored only where the truth has a direction (r > 0: at contact θ and
/// φ are undefined).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <array>
#include <map>
#include <time.h>

#include <nlohmann/json.hpp>

#include "eval_perception.hpp"
#include "vh_data.hpp"

#include <neuroservo/evaluation/report.hpp>
#include <neuroservo/geometry/spherical.hpp>
#include <neuroservo/io/home.hpp>
#include <neuroservo/regions/high_visual_cortex.hpp>
#include <neuroservo/regions/high_visual_cortex_snn.hpp>

namespace neuroservo::cli {

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

/// CPU time of this thread [s]: on a shared machine the wall time also counts waiting for a core.
double thread_cpu_s() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
}

struct Acc {
  double n = 0, sum = 0, sq = 0, max_abs = 0;
  void add(double e) {
    n += 1;
    sum += e;
    sq += e * e;
    max_abs = std::max(max_abs, std::abs(e));
  }
  json to_json() const {
    const double mean = n > 0 ? sum / n : 0.0;
    return {{"n", long(n)},
            {"mean", mean},
            {"std", n > 0 ? std::sqrt(std::max(0.0, sq / n - mean * mean)) : 0.0},
            {"rms", n > 0 ? std::sqrt(sq / n) : 0.0},
            {"max_abs", max_abs}};
  }
};

/// Errors of one estimator: r everywhere and near the region (truth r ≤ 400 µm), the angles
/// where the truth has a direction, and how contact is recognised.
struct Scores {
  Acc r, r_near, theta, phi;
  long invalid = 0, overlap_true_pos = 0, overlap_false_pos = 0, overlap_missed = 0;
  double ss_res = 0;
  void add(const regions::DistanceEstimate& d, const Eigen::Vector3d& truth, bool overlap) {
    if (!d.valid) {
      ++invalid;
      return;
    }
    const double er = d.sph.r - truth(0);
    r.add(er);
    ss_res += er * er;
    if (truth(0) <= 400.0) r_near.add(er);
    if (truth(0) > 0.0) {
      theta.add(std::remainder(d.sph.theta - truth(1), 2.0 * M_PI));
      phi.add(d.sph.phi - truth(2));
    }
    if (overlap && d.overlap) ++overlap_true_pos;
    if (!overlap && d.overlap) ++overlap_false_pos;
    if (overlap && !d.overlap) ++overlap_missed;
  }
  json to_json(double ss_tot) const {
    return {{"r_um", r.to_json()},
            {"r_um_truth_within_400", r_near.to_json()},
            {"theta_rad", theta.to_json()},
            {"phi_rad", phi.to_json()},
            {"r_R2", ss_tot > 0 ? 1.0 - ss_res / ss_tot : 0.0},
            {"invalid", invalid},
            {"overlap", {{"recognised", overlap_true_pos},
                         {"false_alarms", overlap_false_pos},
                         {"missed", overlap_missed}}}};
  }
};

/// The samples an evaluation runs on: a vh.h5 test set, or the states of eval traces.
struct TestSet {
  std::vector<task::StateX> x;
  std::vector<Eigen::Vector3d> sph;  ///< truth [r, θ, φ]
  std::vector<bool> overlap;
  std::vector<long> episode;  ///< traces: the episode of each state (−1 for a test set)
  regions::Calibration cal;
  json facts;  ///< what the report says of the data
  std::string what;  ///< for the summary line
};

TestSet from_h5(const EvalPerceptionOptions& o) {
  const h5::In f(o.data);
  require_vh(f, "--data");
  TestSet t;
  t.cal = vh_calibration(f);
  const h5::Array x = f.read("x", 12), sph = f.read("sph", 3), ov = f.read("overlap", 1);
  const std::size_t n = o.count > 0 ? std::min<std::size_t>(std::size_t(o.count), x.rows()) : x.rows();
  if (n == 0) throw std::runtime_error("--data '" + o.data + "' has no samples");
  for (std::size_t i = 0; i < n; ++i) {
    task::StateX xi;
    for (int k = 0; k < 12; ++k) xi(k) = x.at(i, std::size_t(k));
    t.x.push_back(xi);
    t.sph.emplace_back(sph.at(i, 0), sph.at(i, 1), sph.at(i, 2));
    t.overlap.push_back(ov.at(i) != 0.0);
    t.episode.push_back(-1);
  }
  t.facts = {{"file", o.data}, {"seed", f.attr_double("seed")}, {"samples", n},
             {"generator", f.attr_string("generator")}};
  char buf[64];
  std::snprintf(buf, sizeof buf, " (seed %.0f)", f.attr_double("seed"));
  t.what = o.data + buf;
  return t;
}

/// The states eval avoidance's traces (DIR/traces/episode_*.csv, or DIR's own) visited with true
/// r <= --max-r: their x (the truth's, or V1's with --trace-x v1) and the truth's distance.
/// Traces record no calibration: the teacher and the network's input stage use the model's own
/// (its training set's exact J_u), and the set's features are the rig's true ones.
TestSet from_traces(const EvalPerceptionOptions& o) {
  const evaluation::TraceStates visited =
      evaluation::load_trace_states(o.traces, o.max_r_um, o.trace_x == "v1");
  TestSet t;
  const snn::Model m = snn::load_model(o.model, "vh");
  t.cal = regions::VhCoding::calibration_of(m.provenance.metrics.value("calibration", json()),
                                            "model file '" + o.model + "'");
  for (const auto& [episode, s] : visited.states) {
    if (o.count > 0 && long(t.x.size()) >= o.count) break;
    const geometry::Spherical sp = geometry::to_spherical(s.s);
    t.x.push_back(o.trace_x == "v1" ? s.x_est : s.x_true);
    t.sph.emplace_back(s.r, sp.theta, sp.phi);
    t.overlap.push_back(s.overlap);
    t.episode.push_back(episode);
  }
  if (t.x.empty())
    throw std::runtime_error("--traces '" + o.traces + "': no state with true r <= " +
                             std::to_string(o.max_r_um) + " um and known features");
  t.facts = {{"traces", o.traces}, {"files", visited.files}, {"samples", t.x.size()},
             {"x", o.trace_x == "v1" ? "V1's published x (what the loop fed VH)"
                                     : "the rig's true x"},
             {"max_r_um", o.max_r_um}, {"skipped_unknown", visited.unknown},
             {"skipped_beyond_max_r", visited.beyond},
             {"calibration", "the model's own (traces record none)"}};
  t.what = "the traces of " + o.traces + " (" + o.trace_x + " x, true r <= " +
           std::to_string(long(o.max_r_um)) + " um)";
  return t;
}

/// Error of r by the truth's r, in bands: near contact is where the loop acts on it.
struct Bands {
  static constexpr std::array<double, 7> kEdges{0, 100, 200, 400, 800, 1500, 1e300};
  std::array<Acc, 6> acc;
  void add(double truth_r, double err) {
    for (std::size_t b = 0; b < acc.size(); ++b)
      if (truth_r >= kEdges[b] && truth_r < kEdges[b + 1]) acc[b].add(err);
  }
  json to_json() const {
    json j = json::array();
    for (std::size_t b = 0; b < acc.size(); ++b) {
      json e = acc[b].to_json();
      e["truth_r_from_um"] = kEdges[b];
      if (b + 2 < kEdges.size()) e["truth_r_below_um"] = kEdges[b + 1];
      j.push_back(e);
    }
    return j;
  }
};

}  // namespace

int run_eval_perception_vh(const EvalPerceptionOptions& o) {
  if (o.data.empty() == o.traces.empty())
    throw std::invalid_argument("vh: give --data TEST.h5 or --traces DIR (one of them)");
  const TestSet t = o.traces.empty() ? from_h5(o) : from_traces(o);
  const regions::Calibration& cal = t.cal;
  const std::size_t n = t.x.size();
  // Refuses a model of another module, layout or calibration than the test set's.
  regions::HighVisualCortexSnn snn(o.model, cal);
  const regions::HighVisualCortexTeacher teacher(cal, {});
  const fs::path out(o.out);
  fs::create_directories(out);

  Scores s_snn, s_teacher;
  double snn_s = 0, teacher_s = 0, snn_cpu_s = 0, mean_r = 0;
  for (std::size_t i = 0; i < n; ++i) mean_r += t.sph[i](0) / double(n);
  Bands bands_snn, bands_teacher;
  double ss_tot = 0;
  std::vector<snn::LayerStats> acc;
  std::ofstream csv(out / "vh_errors.csv");
  csv << "i,episode,overlap,r,theta,phi,snn_r,snn_theta,snn_phi,teacher_r,teacher_theta,teacher_phi\n";
  csv.precision(9);
  using clock = std::chrono::steady_clock;
  for (std::size_t i = 0; i < n; ++i) {
    const task::StateX& xi = t.x[i];
    const Eigen::Vector3d& truth = t.sph[i];
    const bool overlap = t.overlap[i];
    ss_tot += std::pow(truth(0) - mean_r, 2);
    const double c0 = thread_cpu_s();
    const auto t0 = clock::now();
    const regions::DistanceEstimate d = snn.step(i, xi);
    const auto t1 = clock::now();
    snn_cpu_s += thread_cpu_s() - c0;
    const regions::DistanceEstimate e = teacher.estimate(xi);
    const auto t2 = clock::now();
    snn_s += std::chrono::duration<double>(t1 - t0).count();
    teacher_s += std::chrono::duration<double>(t2 - t1).count();
    s_snn.add(d, truth, overlap);
    s_teacher.add(e, truth, overlap);
    if (d.valid) bands_snn.add(truth(0), d.sph.r - truth(0));
    if (e.valid) bands_teacher.add(truth(0), e.sph.r - truth(0));
    const auto& st = snn.last_stats();
    if (acc.empty()) acc.assign(st.size(), {});
    for (std::size_t l = 0; l < st.size(); ++l) {
      acc[l].name = st[l].name;
      acc[l].type = st[l].type;
      acc[l].neurons = st[l].neurons;
      acc[l].spikes += st[l].spikes;
      acc[l].firing_rate += st[l].firing_rate;
      acc[l].synops += st[l].synops;
      acc[l].cost_model += st[l].cost_model;
    }
    csv << i << "," << t.episode[i] << "," << int(overlap) << "," << truth(0) << "," << truth(1) << "," << truth(2) << ","
        << d.sph.r << "," << d.sph.theta << "," << d.sph.phi << "," << e.sph.r << ","
        << e.sph.theta << "," << e.sph.phi << "\n";
  }
  csv.close();

  json layers = json::array();
  for (const snn::LayerStats& l : acc)
    layers.push_back({{"layer", l.name},
                      {"type", l.type},
                      {"neurons", l.neurons},
                      {"firing_rate", l.firing_rate / double(n)},
                      {"synops_per_window", double(l.synops) / double(n)},
                      {"cost_model_per_window", l.cost_model / double(n)}});
  const snn::Provenance& prov = snn.provenance();
  json j;
  j["module"] = "vh";
  j["model"] = o.model;
  j["model_provenance"] = {{"preset", prov.preset}, {"seed", prov.seed},
                           {"dataset_hash", prov.dataset_hash}, {"epochs", prov.epochs},
                           {"notes", prov.notes}};
  j["network"] = {{"name", snn.network().description().name},
                  {"T", snn.network().steps()},
                  {"parameters", snn.network().parameters().size()},
                  {"calibrated_inputs", regions::VhCoding::calibrated(snn.network().description())}};
  j["data"] = t.facts;
  j["data"]["overlap_share"] = [&] {
    double c = 0;
    for (bool v : t.overlap) c += v;
    return c / double(n);
  }();
  j["truth"] = "certified shortest distance of the true cylinders (sph); the teacher runs eqs. "
               "9-11 with the set's exact calibration on the same exact features";
  j["snn"] = s_snn.to_json(ss_tot);
  j["teacher"] = s_teacher.to_json(ss_tot);
  j["snn"]["r_um_by_truth_r"] = bands_snn.to_json();
  j["teacher"]["r_um_by_truth_r"] = bands_teacher.to_json();
  j["gaussian_fit"] = "maximum likelihood: mean and std of the errors";
  j["inference_ms_batch1"] = {{"snn", 1e3 * snn_s / double(n)},
                              {"snn_cpu", 1e3 * snn_cpu_s / double(n)},
                              {"teacher", 1e3 * teacher_s / double(n)},
                              {"threads", 1}};
  j["layers"] = layers;
  std::ofstream(out / "perception_vh.json") << j.dump(2) << "\n";

  auto line = [&](const char* who, const json& sc) {
    std::printf("  %-8s r %8.2f / %8.2f um (R2 %.5f; truth r <= 400: %.2f / %.2f)  theta %.4f / "
                "%.4f rad  phi %.4f / %.4f rad  invalid %ld\n",
                who, sc["r_um"]["mean"].get<double>(), sc["r_um"]["std"].get<double>(),
                sc["r_R2"].get<double>(), sc["r_um_truth_within_400"]["mean"].get<double>(),
                sc["r_um_truth_within_400"]["std"].get<double>(),
                sc["theta_rad"]["mean"].get<double>(), sc["theta_rad"]["std"].get<double>(),
                sc["phi_rad"]["mean"].get<double>(), sc["phi_rad"]["std"].get<double>(),
                sc["invalid"].get<long>());
  };
  std::printf("vh, %zu test samples of %s, error mean / std (Table II):\n", n, t.what.c_str());
  line("snn", j["snn"]);
  std::printf("  snn r by the truth's r (um): ");
  for (std::size_t b = 0; b < bands_snn.acc.size(); ++b) {
    const json e = bands_snn.acc[b].to_json();
    if (e["n"].get<long>() == 0) continue;
    std::printf("%s%.0f-%s %.1f / %.1f (%ld)", b ? "; " : "", Bands::kEdges[b],
                b + 2 < Bands::kEdges.size() ? std::to_string(long(Bands::kEdges[b + 1])).c_str() : "",
                e["mean"].get<double>(), e["std"].get<double>(), e["n"].get<long>());
  }
  std::printf("\n");
  line("teacher", j["teacher"]);
  std::printf("  batch-1 inference %.3f ms wall, %.3f ms CPU (snn), %.3f ms wall (teacher), 1 "
              "thread\n  layers:",
              1e3 * snn_s / double(n), 1e3 * snn_cpu_s / double(n), 1e3 * teacher_s / double(n));
  for (const auto& l : layers)
    std::printf(" %s %.1f %%, %.0f synops (dense %.0f);", l["layer"].get<std::string>().c_str(),
                100 * l["firing_rate"].get<double>(), l["synops_per_window"].get<double>(),
                l["cost_model_per_window"].get<double>());
  std::printf("\n");
  if (o.plot) {
    const std::string cmd =
        "/usr/bin/python3 '" + io::resolve_data("plot/fig7.py") + "' '" + out.string() + "'";
    if (std::system(cmd.c_str()) != 0)
      std::cerr << "eval perception: the figures were not drawn (" << cmd
                << " failed; python3-matplotlib installed?)\n";
  }
  std::cout << "  wrote " << (out / "perception_vh.json").string() << "\n";
  return 0;
}

}  // namespace neuroservo::cli
