/// @file cmd_eval_control.cpp
/// `neuroservo eval control --module cerebellum --model MODEL --out DIR`: a control region's
/// spiking network against its teacher, in-process with exact distances (docs/evaluation.md).
/// cerebellum (the paper's Fig. 8): from random intrusion states (control::random_intrusions),
/// the SNN and the teacher each drive the pair on the axis model; the teacher also runs in shadow
/// on the SNN's path for the decoded torque error. Writes DIR/control_cerebellum.json,
/// DIR/cerebellum_paths.csv and, with python3-matplotlib, DIR/fig8.png (tools/plot/fig8.py).
/// pfc_plan (the paper's Table III and Fig. 10): each subnetwork on a plan.h5 test set, on the
/// teacher's inputs, against the teacher's (bounded) torque, the whole SNN planner against the
/// teacher's τ_p, and the firing rate of every layer.
#include "eval_control.hpp"
#include "h5_read.hpp"
#include "plan_data.hpp"

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>

#include <neuroservo/control/gains.hpp>
#include <neuroservo/evaluation/cerebellum_reaction.hpp>
#include <neuroservo/io/home.hpp>
#include <neuroservo/regions/cerebellum.hpp>
#include <neuroservo/regions/cerebellum_snn.hpp>
#include <neuroservo/control/drive.hpp>
#include <neuroservo/regions/planning_snn.hpp>
#include <neuroservo/regions/prediction.hpp>
#include <neuroservo/regions/prediction_snn.hpp>
#include <neuroservo/regions/summary_snn.hpp>
#include <neuroservo/snn/model_file.hpp>
#include <neuroservo/snn/network.hpp>

namespace neuroservo::cli {

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

json summary_json(const evaluation::ReactionSummary& s) {
  auto v3 = [](const Eigen::Vector3d& v) { return json::array({v.x(), v.y(), v.z()}); };
  return {{"episodes", s.episodes},
          {"exited", s.exited},
          {"exited_share", s.episodes ? double(s.exited) / s.episodes : 0.0},
          {"never_deeper", s.never_deeper},
          {"never_deeper_share", s.episodes ? double(s.never_deeper) / s.episodes : 0.0},
          {"mean_exit_steps", s.mean_exit_steps},
          {"max_exit_steps", s.max_exit_steps},
          {"final_r_um", {s.final_r_min, s.final_r_max}},
          {"torque_error_rms_um_s", s.torque_error_rms},
          {"torque_error_mean_um_s", v3(s.torque_error_mean)},
          {"torque_error_std_um_s", v3(s.torque_error_std)},
          {"compared_steps", s.compared_steps}};
}

int run_cerebellum(const EvalControlOptions& o) {
  const fs::path out(o.out);
  fs::create_directories(out);
  regions::CerebellumSnn snn(o.model);
  const control::ControlGains gains = control::load_gains(o.gains);
  regions::CerebellumTeacher::Params tp;
  tp.repulsion = gains.repulsion_params({snn.s_T(), o.tau_max});
  regions::CerebellumTeacher teacher(tp), shadow(tp);

  control::RepulsionTuningOptions io;
  io.seed = o.seed;
  io.episodes = o.episodes;
  io.s_T = snn.s_T();
  io.dt = gains.dt;
  io.tau_max = o.tau_max;
  const auto eps = control::random_intrusions(io);
  evaluation::ReactionOptions ro;
  ro.steps = o.steps;
  ro.dt = gains.dt;
  ro.tau_max = o.tau_max;

  std::vector<evaluation::ReactionEpisode> by_snn, by_teacher;
  double infer_s = 0;
  long infer_n = 0;
  for (size_t i = 0; i < eps.size(); ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    by_snn.push_back(evaluation::run_reaction(snn, &shadow, eps[i], snn.s_T(), ro));
    infer_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    infer_n += ro.steps;
    by_teacher.push_back(evaluation::run_reaction(teacher, nullptr, eps[i], snn.s_T(), ro));
    if ((i + 1) % 100 == 0 || i + 1 == eps.size())
      std::cerr << "\rcerebellum: " << (i + 1) << "/" << eps.size() << " episodes" << std::flush;
  }
  std::cerr << "\n";
  const auto ss = evaluation::summarise(by_snn), st = evaluation::summarise(by_teacher);

  // Firing rates per layer on the first episode's states (Fig. 10's numbers for this region).
  json layers = json::array();
  {
    snn.reset();
    std::vector<snn::LayerStats> acc;
    long windows = 0;
    for (size_t t = 0; t + 1 < by_snn.front().s.size(); ++t) {
      snn.step(t, by_snn.front().s[t], true);
      const auto& st_l = snn.last_stats();
      if (acc.empty()) acc = st_l;
      else
        for (size_t l = 0; l < acc.size(); ++l) {
          acc[l].spikes += st_l[l].spikes;
          acc[l].firing_rate += st_l[l].firing_rate;
          acc[l].synops += st_l[l].synops;
          acc[l].cost_model += st_l[l].cost_model;
        }
      ++windows;
    }
    for (const auto& l : acc)
      layers.push_back({{"layer", l.name},
                        {"neurons", l.neurons},
                        {"firing_rate", l.firing_rate / double(windows)},
                        {"synops_per_window", double(l.synops) / double(windows)},
                        {"cost_model_per_window", l.cost_model / double(windows)}});
  }

  json j;
  j["module"] = "cerebellum";
  j["model"] = o.model;
  j["model_provenance"] = {{"preset", snn.provenance().preset},
                           {"seed", snn.provenance().seed},
                           {"epochs", snn.provenance().epochs},
                           {"dataset_hash", snn.provenance().dataset_hash},
                           {"metrics", snn.provenance().metrics}};
  j["setup"] = {{"episodes", o.episodes}, {"seed", o.seed}, {"steps", o.steps},
                {"s_T_um", snn.s_T()}, {"tau_max", o.tau_max}, {"dt_s", gains.dt},
                {"exit_rule", "r >= s_T - 0.5 um within the steps"},
                {"never_deeper_rule", "min_t r_t >= r_0"},
                {"torque_error", "|tau~_snn - tau~_teacher| on the SNN's path, the teacher in "
                                 "shadow on the same distances, at steps where either is active"},
                {"gains", o.gains}};
  j["snn"] = summary_json(ss);
  j["teacher"] = summary_json(st);
  j["snn_layers"] = layers;
  j["snn_step_ms_1_core"] = infer_n ? 1e3 * infer_s / double(infer_n) : 0.0;
  {
    std::ofstream f(out / "control_cerebellum.json");
    f << j.dump(2) << "\n";
  }
  {
    std::ofstream f(out / "cerebellum_paths.csv");
    f << "episode,backend,step,s_x,s_y,s_z,r\n";
    for (size_t e = 0; e < eps.size(); ++e)
      for (const auto* set : {&by_snn, &by_teacher}) {
        const char* name = set == &by_snn ? "snn" : "teacher";
        const auto& ep = (*set)[e];
        for (size_t t = 0; t < ep.s.size(); ++t)
          f << e << "," << name << "," << t << "," << ep.s[t].x() << "," << ep.s[t].y() << ","
            << ep.s[t].z() << "," << ep.s[t].norm() << "\n";
      }
  }
  std::printf(
      "cerebellum, %d random intrusions (seed %llu), %d steps, s_T = %.0f um:\n"
      "  snn:     left s_T %d (%.1f %%), mean %.2f steps, max %d; never deeper %d (%.1f %%); "
      "torque error rms %.1f um/s\n"
      "  teacher: left s_T %d (%.1f %%), mean %.2f steps, max %d; never deeper %d (%.1f %%)\n",
      ss.episodes, static_cast<unsigned long long>(o.seed), o.steps, snn.s_T(), ss.exited,
      100.0 * ss.exited / std::max(1, ss.episodes), ss.mean_exit_steps, ss.max_exit_steps,
      ss.never_deeper, 100.0 * ss.never_deeper / std::max(1, ss.episodes), ss.torque_error_rms,
      st.exited, 100.0 * st.exited / std::max(1, st.episodes), st.mean_exit_steps,
      st.max_exit_steps, st.never_deeper, 100.0 * st.never_deeper / std::max(1, st.episodes));
  if (o.plot) {
    const std::string cmd = "/usr/bin/python3 '" + io::resolve_data("plot/fig8.py") + "' '" +
                            out.string() + "'";
    if (std::system(cmd.c_str()) != 0)
      std::cerr << "eval control: the figure was not drawn (" << cmd
                << " failed; python3-matplotlib installed?)\n";
  }
  std::cout << "  wrote " << (out / "control_cerebellum.json").string() << "\n";
  return 0;
}

/// Error statistics of one predictor, per horizon step: r̂ − r (the paper's figure), the vector
/// error per axis, and a histogram of r̂ − r for Fig. 9.
struct PredictionErrors {
  static constexpr double kBin = 2.0, kRange = 100.0;  // µm: histogram of r̂ − r on ±100
  struct Step {
    double n = 0, r_sum = 0, r_sq = 0, v_sq = 0;
    Eigen::Vector3d a_sum = Eigen::Vector3d::Zero(), a_sq = Eigen::Vector3d::Zero();
    std::vector<long> hist = std::vector<long>(std::size_t(2 * kRange / kBin) + 2, 0);
  };
  std::vector<Step> steps;
  explicit PredictionErrors(int q) : steps(std::size_t(q)) {}
  void add(const std::vector<Eigen::Vector3d>& pred, const std::vector<Eigen::Vector3d>& truth) {
    for (std::size_t j = 0; j < steps.size(); ++j) {
      Step& s = steps[j];
      const double e = pred[j].norm() - truth[j].norm();
      const Eigen::Vector3d v = pred[j] - truth[j];
      s.n += 1;
      s.r_sum += e;
      s.r_sq += e * e;
      s.v_sq += v.squaredNorm();
      s.a_sum += v;
      s.a_sq += v.cwiseProduct(v);
      // bins: [0] below −range, then 2·range/bin bins, [last] above.
      const long b = e < -kRange ? 0 : e >= kRange ? long(s.hist.size()) - 1
                                                   : 1 + long((e + kRange) / kBin);
      ++s.hist[std::size_t(b)];
    }
  }
  json to_json() const {
    json a = json::array();
    for (std::size_t j = 0; j < steps.size(); ++j) {
      const Step& s = steps[j];
      const double m = s.r_sum / s.n;
      const Eigen::Vector3d am = s.a_sum / s.n;
      const Eigen::Vector3d as = (s.a_sq / s.n - am.cwiseProduct(am)).cwiseMax(0.0).cwiseSqrt();
      a.push_back({{"step", j + 1},
                   {"r_error_mean_um", m},
                   {"r_error_std_um", std::sqrt(std::max(0.0, s.r_sq / s.n - m * m))},
                   {"vector_error_rms_um", std::sqrt(s.v_sq / s.n)},
                   {"axis_error_mean_um", {am.x(), am.y(), am.z()}},
                   {"axis_error_std_um", {as.x(), as.y(), as.z()}},
                   {"r_error_histogram", s.hist}});
    }
    return a;
  }
};

/// σ calibration of an ensemble summary (PredictionSummary::summarise: σ_{t+j} is the rms spread
/// of the members about their mean): the share of truths within 1σ and 2σ of the mean
/// (|s_{t+j} − s̄_{t+j}| ≤ kσ), per horizon step. A calibrated 3-D spread is not 68 % at 1σ, so
/// both shares are reported as measured.
struct SigmaCalibration {
  std::vector<double> n, in1, in2, sigma_sum;
  explicit SigmaCalibration(int q) : n(q), in1(q), in2(q), sigma_sum(q) {}
  void add(const std::vector<std::vector<Eigen::Vector3d>>& preds,
           const std::vector<Eigen::Vector3d>& truth) {
    add(regions::PredictionSummary::summarise(0, preds, int(n.size())), truth);
  }
  /// A summary's mean and σ_j × scale[j] (empty scale: 1).
  void add(const regions::SummaryOut& s, const std::vector<Eigen::Vector3d>& truth,
           const std::vector<double>& scale = {}) {
    const int q = int(n.size());
    for (int j = 0; j < q; ++j) {
      const double sigma = s.sigma[j] * (scale.empty() ? 1.0 : scale[j]);
      const double e = (truth[j] - s.mean[j]).norm();
      n[j] += 1;
      in1[j] += e <= sigma;
      in2[j] += e <= 2 * sigma;
      sigma_sum[j] += sigma;
    }
  }
  json to_json() const {
    json a = json::array();
    for (size_t j = 0; j < n.size(); ++j)
      a.push_back({{"step", j + 1}, {"within_1_sigma", in1[j] / n[j]},
                   {"within_2_sigma", in2[j] / n[j]}, {"sigma_mean_um", sigma_sum[j] / n[j]}});
    return a;
  }
};

int run_pfc_predict(const EvalControlOptions& o) {
  if (o.data.empty()) throw std::runtime_error("--module pfc_predict needs --data (a test set)");
  const fs::path out(o.out);
  fs::create_directories(out);
  constexpr int H = regions::PfcPredictCoding::kHistory;
  const h5::In f(o.data);
  if (f.attr_string("module") != "pfc_predict")
    throw std::runtime_error("--data '" + o.data + "' is a '" + f.attr_string("module") +
                             "' dataset, not pfc_predict");
  const h5::Array hist = f.read("history", H * 3), next = f.read("next");
  std::vector<std::unique_ptr<regions::PredictionMemberSnn>> members;
  json member_info = json::array();
  int q = 0;
  for (std::size_t i = 0; i < o.models.size(); ++i) {
    const snn::Model m = snn::load_model(o.models[i], "pfc_predict");
    const json& mt = m.provenance.metrics;
    const int member = mt.contains("member") ? mt["member"].get<int>() : int(i);
    const int mq = regions::PfcPredictCoding::horizon(m.network.description());
    if (q != 0 && mq != q)
      throw std::runtime_error("--model '" + o.models[i] + "' predicts " + std::to_string(mq) +
                               " steps, the first model " + std::to_string(q));
    q = mq;
    members.push_back(std::make_unique<regions::PredictionMemberSnn>(o.models[i], member, q));
    member_info.push_back({{"model", o.models[i]}, {"member", member},
                           {"preset", m.provenance.preset}, {"T", m.network.steps()},
                           {"metrics", mt}});
  }
  if (next.row_size() < std::size_t(3 * q))
    throw std::runtime_error("--data '" + o.data + "': 'next' holds fewer than q = " +
                             std::to_string(q) + " steps");
  std::vector<regions::PredictionMemberTeacher> teachers;
  for (int m = 0; m < 5; ++m) {
    regions::PredictionMemberTeacher::Params p;
    p.member = m;
    p.horizon = q;
    teachers.emplace_back(p);
  }
  // The summary's network on the members' predictions, by member slot (the member index).
  std::unique_ptr<regions::PredictionSummarySnn> summary;
  std::vector<double> spread_scale;  // the members' spread, calibrated on the summary's data
  json summary_info;
  if (!o.summary.empty()) {
    summary = std::make_unique<regions::PredictionSummarySnn>(o.summary, q, 0);
    for (const auto& mi : member_info)
      if (mi["member"].get<int>() >= summary->slots())
        throw std::runtime_error("--summary '" + o.summary + "' has " +
                                 std::to_string(summary->slots()) + " member slots, --model '" +
                                 mi["model"].get<std::string>() + "' is member " +
                                 std::to_string(mi["member"].get<int>()));
    const json& mt = summary->provenance().metrics;
    if (mt.contains("member_spread_calibration"))
      for (const auto& s : mt["member_spread_calibration"]) spread_scale.push_back(s["scale_for_68"]);
    summary_info = {{"model", o.summary}, {"slots", summary->slots()},
                    {"sigma_scale", summary->sigma_scale()}, {"members_trained_on",
                    mt.value("members", json())}, {"spread_scale", spread_scale}};
  }
  PredictionErrors summary_e(q), summary2_e(q), summary1_e(q), mean2_e(q), mean1_e(q);
  SigmaCalibration summary_sigma(q), summary_raw_sigma(q), summary2_sigma(q), summary1_sigma(q),
      spread_cal_sigma(q);
  double summary_s = 0;
  std::vector<snn::LayerStats> summary_acc;
  std::vector<PredictionErrors> snn_e(members.size(), PredictionErrors(q)),
      teacher_e(teachers.size(), PredictionErrors(q));
  PredictionErrors mean_e(q), teacher_mean_e(q), hold_e(q);
  SigmaCalibration snn_sigma(q), teacher_sigma(q);
  const std::size_t n = o.count > 0 ? std::min<std::size_t>(std::size_t(o.count), hist.rows())
                                    : hist.rows();
  double infer_s = 0;
  long infer_n = 0;
  std::vector<snn::LayerStats> acc;
  for (std::size_t i = 0; i < n; ++i) {
    std::array<Eigen::Vector3d, H> h;
    for (int k = 0; k < H; ++k)
      h[k] = Eigen::Vector3d(hist.at(i, 3 * k), hist.at(i, 3 * k + 1), hist.at(i, 3 * k + 2));
    std::vector<Eigen::Vector3d> truth;
    for (int j = 0; j < q; ++j)
      truth.emplace_back(next.at(i, 3 * j), next.at(i, 3 * j + 1), next.at(i, 3 * j + 2));
    auto run = [&](regions::Predictor& p, bool timed) {
      p.reset();
      std::vector<Eigen::Vector3d> pred;
      for (int k = 0; k < H; ++k) {
        const auto t0 = std::chrono::steady_clock::now();
        pred = p.step(std::uint64_t(k), h[k], true);
        if (timed && k == H - 1) {
          infer_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
          ++infer_n;
        }
      }
      return pred;
    };
    std::vector<Eigen::Vector3d> mean(std::size_t(q), Eigen::Vector3d::Zero()),
        tmean(std::size_t(q), Eigen::Vector3d::Zero());
    std::vector<std::vector<Eigen::Vector3d>> snn_preds, teacher_preds;
    for (std::size_t m = 0; m < members.size(); ++m) {
      const auto p = run(*members[m], true);
      snn_e[m].add(p, truth);
      snn_preds.push_back(p);
      for (int j = 0; j < q; ++j) mean[j] += p[j] / double(members.size());
      if (m == 0) {
        const auto& st = members[m]->last_stats();
        if (acc.empty()) acc = st;
        else
          for (std::size_t l = 0; l < acc.size(); ++l) {
            acc[l].spikes += st[l].spikes;
            acc[l].firing_rate += st[l].firing_rate;
            acc[l].synops += st[l].synops;
            acc[l].cost_model += st[l].cost_model;
          }
      }
    }
    if (!members.empty()) mean_e.add(mean, truth);
    if (members.size() > 1) snn_sigma.add(snn_preds, truth);
    if (members.size() > 1 && spread_scale.size() == std::size_t(q))
      spread_cal_sigma.add(regions::PredictionSummary::summarise(0, snn_preds, q), truth, spread_scale);
    if (summary) {
      std::vector<std::vector<Eigen::Vector3d>> by_slot(static_cast<std::size_t>(summary->slots()));
      for (std::size_t m = 0; m < members.size(); ++m)
        by_slot[std::size_t(member_info[m]["member"].get<int>())] = snn_preds[m];
      const auto t0 = std::chrono::steady_clock::now();
      const regions::SummaryOut s = summary->summarise_slots(0, by_slot);
      summary_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      summary_e.add(s.mean, truth);
      summary_sigma.add(s, truth);
      std::vector<double> unscale;
      for (double f : summary->sigma_scale()) unscale.push_back(1.0 / f);
      summary_raw_sigma.add(s, truth, unscale);
      const auto& st = summary->last_stats();
      if (summary_acc.empty()) summary_acc = st;
      else
        for (std::size_t l = 0; l < summary_acc.size(); ++l) {
          summary_acc[l].spikes += st[l].spikes;
          summary_acc[l].firing_rate += st[l].firing_rate;
          summary_acc[l].synops += st[l].synops;
          summary_acc[l].cost_model += st[l].cost_model;
        }
      if (members.size() > 1) {
        // A lost member: sequence i drops member i mod n; then only member i mod n is heard.
        const std::size_t lost = i % members.size();
        auto two = by_slot;
        two[std::size_t(member_info[lost]["member"].get<int>())].clear();
        std::vector<std::vector<Eigen::Vector3d>> one(by_slot.size());
        one[std::size_t(member_info[lost]["member"].get<int>())] = snn_preds[lost];
        const regions::SummaryOut s2 = summary->summarise_slots(0, two);
        const regions::SummaryOut s1 = summary->summarise_slots(0, one);
        summary2_e.add(s2.mean, truth);
        summary2_sigma.add(s2, truth);
        summary1_e.add(s1.mean, truth);
        summary1_sigma.add(s1, truth);
        mean2_e.add(regions::PfcSummaryCoding::reference(two, q), truth);
        mean1_e.add(snn_preds[lost], truth);
      }
    }
    for (std::size_t m = 0; m < teachers.size(); ++m) {
      const auto p = run(teachers[m], false);
      teacher_e[m].add(p, truth);
      teacher_preds.push_back(p);
      for (int j = 0; j < q; ++j) tmean[j] += p[j] / double(teachers.size());
    }
    teacher_mean_e.add(tmean, truth);
    teacher_sigma.add(teacher_preds, truth);
    hold_e.add(std::vector<Eigen::Vector3d>(std::size_t(q), h[H - 1]), truth);
  }
  json layers = json::array();
  for (const auto& l : acc)
    layers.push_back({{"layer", l.name},
                      {"neurons", l.neurons},
                      {"firing_rate", l.firing_rate / double(n)},
                      {"synops_per_window", double(l.synops) / double(n)},
                      {"cost_model_per_window", l.cost_model / double(n)}});
  json j;
  j["module"] = "pfc_predict";
  j["data"] = {{"file", o.data}, {"seed", f.attr_double("seed")}, {"sequences", n},
               {"generator", f.attr_string("generator")}};
  j["horizon"] = q;
  j["members"] = member_info;
  j["error_definition"] = "r_error = |s^_{t+j}| - |s_{t+j}| (um); vector error s^_{t+j} - s_{t+j}";
  j["histogram"] = {{"bin_um", PredictionErrors::kBin}, {"range_um", PredictionErrors::kRange},
                    {"layout", "[below -range, bins of bin_um from -range, at or above range]"}};
  json pred = json::object();
  for (std::size_t m = 0; m < members.size(); ++m)
    pred["snn_member_" + std::to_string(member_info[m]["member"].get<int>())] = snn_e[m].to_json();
  if (members.size() > 1) pred["snn_mean"] = mean_e.to_json();
  if (summary) pred["snn_summary"] = summary_e.to_json();
  for (std::size_t m = 0; m < teachers.size(); ++m)
    pred["teacher_member_" + std::to_string(m)] = teacher_e[m].to_json();
  pred["teacher_mean"] = teacher_mean_e.to_json();
  pred["hold_last"] = hold_e.to_json();
  j["predictors"] = pred;
  j["sigma_calibration"] = {{"rule", "share of truths with |s - mean| <= k sigma (sigma: rms "
                                     "spread of the members, PredictionSummary::summarise)"},
                            {"teacher_members", teacher_sigma.to_json()}};
  if (members.size() > 1) j["sigma_calibration"]["snn_members"] = snn_sigma.to_json();
  if (members.size() > 1 && spread_scale.size() == std::size_t(q))
    j["sigma_calibration"]["snn_members_scaled"] = spread_cal_sigma.to_json();
  if (summary) {
    j["sigma_calibration"]["snn_summary"] = summary_sigma.to_json();
    j["sigma_calibration"]["snn_summary_raw"] = summary_raw_sigma.to_json();
    if (members.size() > 1) {
      j["sigma_calibration"]["snn_summary_without_one"] = summary2_sigma.to_json();
      j["sigma_calibration"]["snn_summary_one_member"] = summary1_sigma.to_json();
    }
  }
  j["snn_layers_member_0"] = layers;
  if (summary) {
    json sl = json::array();
    for (const auto& l : summary_acc)
      sl.push_back({{"layer", l.name},
                    {"neurons", l.neurons},
                    {"firing_rate", l.firing_rate / double(n)},
                    {"synops_per_window", double(l.synops) / double(n)},
                    {"cost_model_per_window", l.cost_model / double(n)}});
    j["summary"] = summary_info;
    j["snn_layers_summary"] = sl;
    j["summary_step_ms_1_core"] = n ? 1e3 * summary_s / double(n) : 0.0;
    j["lost_member"] = {
        {"rule", "sequence i drops member i mod n (2 of 3 heard), or hears only member i mod n"},
        {"snn_summary_without_one", summary2_e.to_json()},
        {"plain_mean_without_one", mean2_e.to_json()},
        {"snn_summary_one_member", summary1_e.to_json()},
        {"the_one_member", mean1_e.to_json()}};
  }
  j["snn_step_ms_1_core"] = infer_n ? 1e3 * infer_s / double(infer_n) : 0.0;
  {
    std::ofstream fo(out / "control_pfc_predict.json");
    fo << j.dump(1) << "\n";
  }
  std::printf("pfc_predict, %zu test sequences (%s, seed %.0f), error of r = |s| (mean / std um):\n",
              n, o.data.c_str(), f.attr_double("seed"));
  for (const auto& [name, v] : pred.items()) {
    std::printf("  %-18s", name.c_str());
    for (const auto& s : v)
      std::printf("  t+%d %6.2f / %6.2f", s["step"].get<int>(), s["r_error_mean_um"].get<double>(),
                  s["r_error_std_um"].get<double>());
    std::printf("  (vector rms t+1 %.2f)\n", v[0]["vector_error_rms_um"].get<double>());
  }
  for (const auto& [name, v] : j["sigma_calibration"].items()) {
    if (name == "rule") continue;
    std::printf("  sigma, %-15s", name.c_str());
    for (const auto& s : v)
      std::printf("  t+%d within 1/2 sigma %4.1f / %4.1f %% (sigma %.1f um)", s["step"].get<int>(),
                  100 * s["within_1_sigma"].get<double>(), 100 * s["within_2_sigma"].get<double>(),
                  s["sigma_mean_um"].get<double>());
    std::printf("\n");
  }
  std::printf("  snn batch-1 step %.3f ms (1 core)\n", j["snn_step_ms_1_core"].get<double>());
  if (summary) {
    std::printf("  summary batch-1 %.3f ms (1 core); a lost member (r error mean / std um):\n",
                j["summary_step_ms_1_core"].get<double>());
    for (const auto& [name, v] : j["lost_member"].items()) {
      if (name == "rule") continue;
      std::printf("  %-24s", name.c_str());
      for (const auto& s : v)
        std::printf("  t+%d %6.2f / %6.2f", s["step"].get<int>(), s["r_error_mean_um"].get<double>(),
                    s["r_error_std_um"].get<double>());
      std::printf("  (vector rms t+1 %.2f)\n", v[0]["vector_error_rms_um"].get<double>());
    }
    std::printf("  summary layers:");
    for (const auto& l : j["snn_layers_summary"])
      std::printf(" %s %.1f %%", l["layer"].get<std::string>().c_str(),
                  100 * l["firing_rate"].get<double>());
    std::printf("\n");
  }
  if (o.plot) {
    const std::string cmd = "/usr/bin/python3 '" + io::resolve_data("plot/fig9.py") + "' '" +
                            out.string() + "'";
    if (std::system(cmd.c_str()) != 0)
      std::cerr << "eval control: the figure was not drawn (" << cmd
                << " failed; python3-matplotlib installed?)\n";
  }
  std::cout << "  wrote " << (out / "control_pfc_predict.json").string() << "\n";
  return 0;
}

/// Torque error of one predictor against a reference, over rows.
struct TorqueErrors {
  long n = 0;
  double se = 0, se_trans = 0, se_rot = 0, se_zero = 0, cos_sum = 0;
  Eigen::VectorXd bias;  ///< sum of the signed errors (per component)
  long cos_n = 0;
  void add(const Eigen::VectorXd& got, const Eigen::VectorXd& want) {
    const Eigen::VectorXd e = got - want;
    ++n;
    se += e.squaredNorm();
    se_trans += e.head(std::min<long>(6, e.size())).squaredNorm();
    if (e.size() > 6) se_rot += e.tail(e.size() - 6).squaredNorm();
    if (bias.size() != e.size()) bias = Eigen::VectorXd::Zero(e.size());
    bias += e;
    se_zero += want.squaredNorm();
    if (want.norm() > 1e-9 && got.norm() > 1e-9) {
      cos_sum += got.dot(want) / (got.norm() * want.norm());
      ++cos_n;
    }
  }
  std::vector<double> mean_error() const {
    std::vector<double> v;
    for (long i = 0; i < bias.size(); ++i) v.push_back(bias[i] / double(n));
    return v;
  }
  json to_json() const {
    const double d = n ? double(n) : 1.0;
    return {{"states", n},
            {"error_rms", std::sqrt(se / d)},
            {"translation_error_rms", std::sqrt(se_trans / d)},
            {"rotation_error_rms_rad_s", std::sqrt(se_rot / d)},
            {"mean_error", mean_error()},
            {"zero_output_error_rms", std::sqrt(se_zero / d)},
            {"mean_cosine", cos_n ? cos_sum / double(cos_n) : 0.0}};
  }
};

/// Per-layer statistics summed over windows.
struct LayerAcc {
  std::vector<snn::LayerStats> acc;
  long windows = 0;
  void add(const std::vector<snn::LayerStats>& st) {
    if (acc.empty()) acc = st;
    else
      for (std::size_t l = 0; l < acc.size(); ++l) {
        acc[l].spikes += st[l].spikes;
        acc[l].firing_rate += st[l].firing_rate;
        acc[l].synops += st[l].synops;
        acc[l].cost_model += st[l].cost_model;
      }
    ++windows;
  }
  json to_json() const {
    json layers = json::array();
    const double n = windows ? double(windows) : 1.0;
    for (const auto& l : acc)
      layers.push_back({{"layer", l.name}, {"neurons", l.neurons},
                        {"firing_rate", l.firing_rate / n},
                        {"synops_per_window", double(l.synops) / n},
                        {"cost_model_per_window", l.cost_model / n}});
    return layers;
  }
};

int run_pfc_plan(const EvalControlOptions& o) {
  using regions::PfcPlanCoding;
  using Sub = PfcPlanCoding::Subnet;
  if (o.data.empty()) throw std::runtime_error("--module pfc_plan needs --data (a plan.h5 test set)");
  if (o.models.size() != 3)
    throw std::runtime_error("--module pfc_plan takes three --model files (attraction, intrusion, "
                             "saturation; any order)");
  const h5::In f(o.data);
  if (f.attr_string("module") != "plan")
    throw std::runtime_error("--data '" + o.data + "' is a '" + f.attr_string("module") +
                             "' dataset, not plan (neuroservo dataset --module plan)");
  std::array<std::string, 3> paths;
  for (const std::string& m : o.models) {
    const snn::Model mm = snn::load_model(m, "pfc_plan");
    const Sub s = PfcPlanCoding::check(mm.network.description(), "--model '" + m + "'");
    if (!paths[int(s)].empty())
      throw std::runtime_error("--model '" + m + "' and '" + paths[int(s)] + "' are both the " +
                               PfcPlanCoding::name(s) + " subnetwork");
    paths[int(s)] = m;
  }
  const fs::path out(o.out);
  fs::create_directories(out);
  regions::PlanningTeacher eq16 = plan_data::eq16_teacher(f);
  regions::PlanningTeacher::Params pp;  // the rules as the data's teacher ran them
  pp.gains = eq16.params().gains;
  regions::PlanningSnn snn(plan_data::calibration(f), pp, paths);
  const double s_T = f.attr_double("s_T_um"), tau_max = f.attr_double("tau_max");
  snn.set_task({s_T, tau_max});
  const h5::Array x = f.read("x", 12), xp = f.read("x_prev", 12), xd = f.read("x_d", 12),
                  mean = f.read("pred_mean"), sigma = f.read("pred_sigma"),
                  members = f.read("pred_members", 1), p1 = f.read("tau_p1", 10),
                  p2 = f.read("tau_p2", 10), p = f.read("tau_p", 10);
  const std::size_t n = o.count > 0 ? std::min<std::size_t>(std::size_t(o.count), x.rows()) : x.rows();
  TorqueErrors att, intr_all, intr_in, sat, chain;
  long gate_wrong_on = 0, gate_wrong_off = 0, intruding = 0, with_summary = 0;
  std::array<LayerAcc, 3> layers;
  std::array<double, 3> run_s{};
  double step_s = 0;
  auto timed = [](auto&& fn, double& acc) {
    const auto t0 = std::chrono::steady_clock::now();
    auto r = fn();
    acc += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return r;
  };
  for (std::size_t i = 0; i < n; ++i) {
    const task::StateX xt = plan_data::state_row(x, i), xpt = plan_data::state_row(xp, i),
                       xdt = plan_data::state_row(xd, i);
    const regions::SummaryOut su = plan_data::summary_row(mean, sigma, members, i);
    // Attraction: eq. 16 bounded to τ_max.
    const Eigen::VectorXd want1 = PfcPlanCoding::bounded(plan_data::eq16(eq16, xt, xpt, xdt), tau_max);
    att.add(timed([&] { return snn.attraction(xt, xpt, xdt); }, run_s[0]), want1);
    layers[0].add(snn.subnet(Sub::attraction).last_stats());
    // Intrusion: the drive of eq. 17, bounded.
    const Eigen::VectorXd tp2 = plan_data::row10(p2, i);
    const Eigen::Vector3d want_t = PfcPlanCoding::bounded_tilde(tp2.segment<3>(3), tau_max);
    if (su.members > 0) {
      ++with_summary;
      const Eigen::Vector3d got_t = timed([&] { return snn.intrusion(su); }, run_s[1]);
      layers[1].add(snn.subnet(Sub::intrusion).last_stats());
      const Eigen::VectorXd got = control::repulsion_drive(got_t),
                            want = control::repulsion_drive(want_t);
      intr_all.add(got, want);
      double r_min = 1e300;
      for (const auto& m : su.mean) r_min = std::min(r_min, m.norm());
      if (r_min <= s_T) {
        ++intruding;
        intr_in.add(got, want);
      }
      const bool on = !got_t.isZero(), want_on = !want_t.isZero();
      gate_wrong_on += on && !want_on;
      gate_wrong_off += !on && want_on;
    }
    // Saturation: eq. 19 (priority) of the teacher's bounded parts.
    const Eigen::VectorXd want_p = plan_data::row10(p, i);
    sat.add(timed([&] {
              return PfcPlanCoding::bounded(
                  snn.saturation(PfcPlanCoding::bounded(plan_data::row10(p1, i), tau_max), want_t),
                  tau_max);
            }, run_s[2]),
            want_p);
    layers[2].add(snn.subnet(Sub::saturation).last_stats());
    // The whole SNN planner (networks + rules) on the same state.
    snn.reset();
    snn.step(0, xpt, xdt, su);
    chain.add(timed([&] { return snn.step(1, xt, xdt, su).tau_p; }, step_s), want_p);
  }
  json j;
  j["module"] = "pfc_plan";
  j["data"] = {{"file", o.data}, {"seed", f.attr_double("seed")}, {"states", n},
               {"generator", f.attr_string("generator")}, {"s_T_um", s_T}, {"tau_max", tau_max}};
  json models = json::object();
  for (int s = 0; s < 3; ++s) {
    auto& sn = snn.subnet(Sub(s));
    models[PfcPlanCoding::name(Sub(s))] = {{"model", paths[s]}, {"preset", sn.provenance().preset},
                                            {"T", sn.steps()}, {"metrics", sn.provenance().metrics}};
  }
  j["models"] = models;
  j["error_definition"] =
      "rms of |tau_snn - tau_teacher| over the states (um/s; rotations rad/s in the same norm); "
      "attraction against eq. 16's tau_p1 bounded to tau_max, intrusion against eq. 17's drive "
      "tau_p2 bounded to tau_max (states with a summary; 'intruding': min r_bar <= s_T), "
      "saturation against the data's tau_p on the teacher's bounded parts, planner: the SNN "
      "planner's tau_p (networks + rules) against the data's tau_p; zero_output: the error of "
      "answering 0; mean_cosine over states where both are non-zero";
  j["table"] = {{"attraction", att.to_json()},
                {"intrusion", intr_all.to_json()},
                {"intrusion_intruding", intr_in.to_json()},
                {"saturation", sat.to_json()},
                {"planner", chain.to_json()}};
  j["intrusion_gate"] = {{"states_with_summary", with_summary}, {"intruding", intruding},
                         {"snn_on_teacher_off", gate_wrong_on},
                         {"snn_off_teacher_on", gate_wrong_off}};
  json fig10 = json::object();
  for (int s = 0; s < 3; ++s) fig10[PfcPlanCoding::name(Sub(s))] = layers[s].to_json();
  j["layers"] = fig10;
  j["snn_ms_1_core"] = {{"attraction", n ? 1e3 * run_s[0] / double(n) : 0.0},
                        {"intrusion", with_summary ? 1e3 * run_s[1] / double(with_summary) : 0.0},
                        {"saturation", n ? 1e3 * run_s[2] / double(n) : 0.0},
                        {"planner_step", n ? 1e3 * step_s / double(n) : 0.0}};
  {
    std::ofstream fo(out / "control_pfc_plan.json");
    fo << j.dump(1) << "\n";
  }
  std::printf("pfc_plan, %zu test states (%s, seed %.0f), torque error against the teacher "
              "(um/s; rms, zero output's rms, mean cosine):\n",
              n, o.data.c_str(), f.attr_double("seed"));
  for (const auto& [name, v] : j["table"].items())
    std::printf("  %-20s states %6ld  rms %8.1f  (translation %8.1f, rotation %.3f rad/s)  zero "
                "%8.1f  cos %.3f\n",
                name.c_str(), v["states"].get<long>(), v["error_rms"].get<double>(),
                v["translation_error_rms"].get<double>(),
                v["rotation_error_rms_rad_s"].get<double>(),
                v["zero_output_error_rms"].get<double>(), v["mean_cosine"].get<double>());
  std::printf("  intrusion gate: %ld states with a summary, %ld intruding; snn on where the teacher "
              "is 0: %ld, snn 0 where the teacher acts: %ld\n",
              with_summary, intruding, gate_wrong_on, gate_wrong_off);
  for (const auto& [name, v] : fig10.items()) {
    std::printf("  layers %-11s", name.c_str());
    for (const auto& l : v)
      std::printf("  %s %.1f %%", l["layer"].get<std::string>().c_str(),
                  100 * l["firing_rate"].get<double>());
    std::printf("\n");
  }
  std::printf("  batch-1 ms (1 core): attraction %.3f, intrusion %.3f, saturation %.3f, planner "
              "step %.3f\n",
              j["snn_ms_1_core"]["attraction"].get<double>(),
              j["snn_ms_1_core"]["intrusion"].get<double>(),
              j["snn_ms_1_core"]["saturation"].get<double>(),
              j["snn_ms_1_core"]["planner_step"].get<double>());
  std::cout << "  wrote " << (out / "control_pfc_plan.json").string() << "\n";
  return 0;
}

}  // namespace

void add_eval_control(CLI::App& eval, std::shared_ptr<EvalControlOptions> o,
                      CLI::App** sub) {
  CLI::App* c = eval.add_subcommand(
      "control",
      "A control region's spiking network against its teacher, in-process with exact distances. "
      "cerebellum: random intrusions driven by the SNN and by the teacher (Fig. 8), exit share, "
      "depth, decoded torque error; writes DIR/control_cerebellum.json, cerebellum_paths.csv, "
      "fig8.png. pfc_predict: the members given (and their mean) on a test set, beside the "
      "teacher members and holding the last value (Fig. 9): error per horizon step, sigma "
      "calibration; with --summary also the pfc_summary network on those members (its error, "
      "its sigma calibrated and raw, a lost member, its layers' firing rates); writes "
      "DIR/control_pfc_predict.json, fig9.png. pfc_plan: the three subnetworks (--model x3: "
      "attraction, intrusion, saturation) on a plan.h5 test set, each on the teacher's inputs "
      "against the teacher's bounded torque, and the whole SNN planner against the teacher's "
      "tau_p (Table III), with every layer's firing rate (Fig. 10); writes "
      "DIR/control_pfc_plan.json");
  c->add_option("--module", o->module, "Region")
      ->required()
      ->check(CLI::IsMember({"cerebellum", "pfc_predict", "pfc_plan"}));
  c->add_option("--model", o->models,
                "Model file (neuroservo train MODULE); pfc_predict: one a member, repeatable; "
                "pfc_plan: the three subnetworks' files")
      ->required()
      ->check(CLI::ExistingFile);
  c->add_option("--data", o->data,
                "pfc_predict, pfc_plan: test set (neuroservo dataset --module pfc_predict or "
                "plan with a seed never used for training)")
      ->check(CLI::ExistingFile);
  c->add_option("--summary", o->summary,
                "pfc_predict: a pfc_summary model (neuroservo train pfc_summary) run on the "
                "members given (by member index): its error beside theirs (snn_summary), its "
                "sigma calibration (calibrated and raw), with a lost member, its layers")
      ->check(CLI::ExistingFile);
  c->add_option("--count", o->count, "pfc_predict, pfc_plan: sequences (states) of --data used (0: all)")
      ->capture_default_str()
      ->check(CLI::Range(0, 100000000));
  c->add_option("--out", o->out, "Output directory")->required();
  c->add_option("--episodes", o->episodes, "Random intrusion states")
      ->capture_default_str()
      ->check(CLI::Range(1, 10000000));
  c->add_option("--steps", o->steps, "Control steps per episode")
      ->capture_default_str()
      ->check(CLI::Range(1, 100000));
  c->add_option("--seed", o->seed, "Intrusion seed (the gains were tuned on seed 1)")
      ->capture_default_str();
  c->add_option("--gains", o->gains, "Teacher gains (and dt)")->capture_default_str();
  c->add_option("--tau-max", o->tau_max, "Drive norm bound (the task's)")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  c->add_flag("!--no-plot", o->plot, "Do not draw fig8.png");
  *sub = c;
}

int run_eval_control(const EvalControlOptions& o) {
  try {
    EvalControlOptions opt = o;
    opt.model = o.models.empty() ? std::string() : o.models.front();
    if (o.module == "cerebellum") {
      if (o.models.size() != 1) throw std::runtime_error("--module cerebellum takes one --model");
      return run_cerebellum(opt);
    }
    if (o.module == "pfc_predict") return run_pfc_predict(opt);
    if (o.module == "pfc_plan") return run_pfc_plan(opt);
    std::cerr << "eval control: no module '" << o.module << "'\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "neuroservo eval control: " << e.what() << "\n";
    return 2;
  }
}

}  // namespace neuroservo::cli
