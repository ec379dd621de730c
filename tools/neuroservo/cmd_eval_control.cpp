/// @file cmd_eval_control.cpp
/// `neuroservo eval control --module cerebellum --model MODEL --out DIR`: a control region's
/// spiking network against its teacher, in-process with exact distances (docs/evaluation.md).
/// cerebellum (the paper's Fig. 8): from random intrusion states (control::random_intrusions),
/// the SNN and the teacher each drive the pair on the axis model; the teacher also runs in shadow
/// on the SNN's path for the decoded torque error. Writes DIR/control_cerebellum.json,
/// DIR/cerebellum_paths.csv and, with python3-matplotlib, DIR/fig8.png (tools/plot/fig8.py).
#include "eval_control.hpp"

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

}  // namespace

void add_eval_control(CLI::App& eval, std::shared_ptr<EvalControlOptions> o,
                      CLI::App** sub) {
  CLI::App* c = eval.add_subcommand(
      "control",
      "A control region's spiking network against its teacher, in-process with exact distances. "
      "cerebellum: random intrusions driven by the SNN and by the teacher (Fig. 8), exit share, "
      "depth, decoded torque error; writes DIR/control_cerebellum.json, cerebellum_paths.csv, "
      "fig8.png");
  c->add_option("--module", o->module, "Region")->required()->check(CLI::IsMember({"cerebellum"}));
  c->add_option("--model", o->model, "Model file (neuroservo train MODULE)")
      ->required()
      ->check(CLI::ExistingFile);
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
    if (o.module == "cerebellum") return run_cerebellum(o);
    std::cerr << "eval control: no module '" << o.module << "'\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "neuroservo eval control: " << e.what() << "\n";
    return 2;
  }
}

}  // namespace neuroservo::cli
