/// @file cmd_eval_report.cpp
/// `neuroservo eval report --out DIR`: the paper's figures on the shipped spiking networks in one
/// command. It makes seeded test sets (seeds no training used: docs/snn.md), runs `eval
/// perception` (V1, VH: Fig. 7 / Table II, Fig. 10), `eval control` (cerebellum: Fig. 8;
/// pfc_predict with the summary: Fig. 9; pfc_plan: Table III), `eval avoidance` with every region
/// on its network against the baseline (Fig. 11) and with every region on its teacher, and draws
/// Fig. 13 from one of the SNN loop's episodes. Each step is a command line of this CLI, run in
/// this process with its output in DIR/logs/<step>.log; DIR/report.md puts the figures and our
/// numbers beside the paper's (SPEC §6). --resume skips the steps a run of the same DIR finished.
#include "eval_report.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iomanip>
#include <iostream>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "command.hpp"
#include <neuroservo/io/config.hpp>
#include <neuroservo/io/home.hpp>
#include <neuroservo/regions/service_config.hpp>

namespace neuroservo::cli {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

/// How many samples each part uses: the paper's test sizes (SPEC §6), or --quick's few.
struct Sizes {
  int v1_frames, vh_states, predict_sequences, plan_states, intrusions, episodes;
  static Sizes of(const EvalReportOptions& o) {
    if (o.quick) return {40, 200, 300, 2000, 100, std::min(o.episodes, 4)};
    return {2000, 2000, 5000, 40000, 1000, o.episodes};
  }
};

/// Test-set seeds: never used by a training set (scripts/train-models; docs/snn.md).
constexpr unsigned kSeedV1 = 912, kSeedVh = 12, kSeedPredict = 202, kSeedPlan = 302;
constexpr unsigned kSeedIntrusions = 2, kSeedEpisodes = 1;

/// The model files the snn configs name.
struct Models {
  std::string cerebellum, summary;
  std::vector<std::string> members;
  std::string plan[3];  ///< attraction, intrusion, saturation
};

std::string replace_all(std::string s, const std::string& what, const std::string& with) {
  for (std::size_t p = s.find(what); p != std::string::npos; p = s.find(what, p + with.size()))
    s.replace(p, what.size(), with);
  return s;
}

/// Reads the control regions' model paths with the services' own readers, so the report runs
/// what the services run (a config that names no model, or a teacher backend, is refused).
Models read_models(const std::string& dir) {
  auto snn_model = [&](const regions::BackendChoice& b, const regions::ModelChoice& m,
                       const std::string& file) {
    if (b.backend != regions::Backend::snn)
      throw std::invalid_argument(file + ": backend is not snn (eval report runs the networks)");
    return m.path;
  };
  Models m;
  const std::string cb = dir + "/cerebellum.yaml", pm = dir + "/pfc_predict.yaml",
                    ps = dir + "/pfc_summary.yaml", pp = dir + "/pfc_plan.yaml";
  {
    io::ConfigReader r = io::ConfigReader::from_file(cb);
    const auto c = regions::load_cerebellum_config(r);
    m.cerebellum = snn_model(c.backend, c.model, cb);
  }
  int members = 0;
  {
    io::ConfigReader r = io::ConfigReader::from_file(ps);
    const auto c = regions::load_prediction_summary_config(r);
    m.summary = snn_model(c.backend, c.model, ps);
    members = c.params.expected_members;
  }
  {
    io::ConfigReader r = io::ConfigReader::from_file(pm);
    const auto c = regions::load_prediction_member_config(r);
    const std::string pattern = snn_model(c.backend, c.model, pm);
    for (int i = 0; i < members; ++i)
      m.members.push_back(replace_all(pattern, "{member}", std::to_string(i)));
  }
  {
    io::ConfigReader r = io::ConfigReader::from_file(pp);
    const auto c = regions::load_planning_config(r);
    const std::string pattern = snn_model(c.backend, c.model, pp);
    const char* subnets[3] = {"attraction", "intrusion", "saturation"};
    for (int i = 0; i < 3; ++i) m.plan[i] = replace_all(pattern, "{subnet}", subnets[i]);
  }
  return m;
}

/// One step: a command line of this CLI, or (args[0] == "python") a figure script.
struct Step {
  std::string id, title;
  std::vector<std::string> args;
  /// Called just before the step runs (its args may rest on an earlier step's files); throws
  /// std::runtime_error when it cannot run.
  std::function<void(Step&)> prepare{};
  bool ok = false, skipped = false;
  double wall_s = 0.0;
};

/// Fig. 13's episode, as `eval avoidance` chose it (evaluation::fig13_episode, summary.json's
/// `fig13_episode`).
int fig13_episode(const fs::path& summary) {
  std::ifstream in(summary);
  if (!in) throw std::runtime_error("cannot read " + summary.string() + " (the SNN loop's step)");
  const json j = json::parse(in);
  if (!j.contains("fig13_episode") || !j.at("fig13_episode").is_number_integer())
    throw std::runtime_error(summary.string() + " has no fig13_episode (no predictive runs)");
  return j.at("fig13_episode").get<int>();
}

/// Runs `f` with stdout and stderr (file descriptors 1 and 2, so printf, iostreams and the figure
/// scripts alike) going to `log`; restores them afterwards.
int with_output_to(const fs::path& log, const std::function<int()>& f) {
  std::cout.flush();
  std::cerr.flush();
  std::fflush(nullptr);
  const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  if (fd < 0) throw std::runtime_error("cannot write " + log.string());
  const int saved_out = ::dup(1), saved_err = ::dup(2);
  ::dup2(fd, 1);
  ::dup2(fd, 2);
  ::close(fd);
  int rc = 1;
  try {
    rc = f();
  } catch (const std::exception& e) {
    std::cerr << "eval report: " << e.what() << "\n";
  }
  std::cout.flush();
  std::cerr.flush();
  std::fflush(nullptr);
  ::dup2(saved_out, 1);
  ::dup2(saved_err, 2);
  ::close(saved_out);
  ::close(saved_err);
  return rc;
}

int run_args(const std::vector<std::string>& args) {
  if (!args.empty() && args[0] == "python") {
    std::string cmd = "/usr/bin/python3";
    for (std::size_t i = 1; i < args.size(); ++i) cmd += " '" + args[i] + "'";
    return std::system(cmd.c_str()) == 0 ? 0 : 1;
  }
  return run_command_line(args);
}

// ---------------------------------------------------------------------------------------------
// The page

std::string num(const json& v, int digits) {
  if (!v.is_number()) return "–";
  const double x = v.get<double>();
  if (!std::isfinite(x)) return "–";
  std::ostringstream s;
  s << std::fixed << std::setprecision(digits) << x;
  return s.str();
}

/// j at the path ("a/b/0/c"), null where any part is missing.
json at(const json& j, const std::string& path) {
  const json* p = &j;
  std::istringstream in(path);
  for (std::string part; std::getline(in, part, '/');) {
    if (p->is_object() && p->contains(part)) p = &(*p)[part];
    else if (p->is_array() && !part.empty() && std::isdigit(static_cast<unsigned char>(part[0])) &&
             std::stoul(part) < p->size())
      p = &(*p)[std::stoul(part)];
    else return nullptr;
  }
  return *p;
}

json load_json(const fs::path& p) {
  std::ifstream in(p);
  if (!in) return nullptr;
  try {
    return json::parse(in);
  } catch (const std::exception&) {
    return nullptr;
  }
}

std::string pair(const json& j, const std::string& a, const std::string& b, int digits) {
  return num(at(j, a), digits) + " / " + num(at(j, b), digits);
}

std::string image(const fs::path& dir, const std::string& rel, const std::string& caption) {
  if (!fs::exists(dir / rel)) return "*(" + caption + ": not drawn, see the step's log)*\n\n";
  return "![" + caption + "](" + rel + ")\n\n";
}

void write_page(const fs::path& dir, const EvalReportOptions& o, const Sizes& n,
                const std::vector<Step>& steps) {
  const json v1 = load_json(dir / "v1/perception_v1.json");
  const json vh = load_json(dir / "vh/perception_vh.json");
  const json cb = load_json(dir / "cerebellum/control_cerebellum.json");
  const json pr = load_json(dir / "pfc_predict/control_pfc_predict.json");
  const json pl = load_json(dir / "pfc_plan/control_pfc_plan.json");
  const json snn = load_json(dir / "loop_snn/summary.json");
  const json teacher = load_json(dir / "loop_teacher/summary.json");
  std::ofstream md(dir / "report.md.part");
  md << "# NeuroServo against the paper, preset " << o.preset
     << (o.quick ? " (--quick: a few samples each; not figures to quote)" : "") << "\n\n"
     << "Made by `neuroservo eval report` on this machine; every number below is read from the "
        "files of this folder (the step that wrote it: DIR/logs). The paper's figures are "
        "SPEC §6's.\n\n";

  md << "## Our numbers beside the paper's\n\n"
     << "\"Our teacher\" is the classical pipeline the networks were trained from: V1's on the "
        "same rendered frames, VH's on the same exact features (so 0 by construction), the "
        "prediction members' and the cerebellum's on the same inputs, the closed loop with every "
        "region on its teacher.\n\n"
     << "| quantity | paper | ours (SNN) | our teacher | source |\n| --- | --- | --- | --- | --- |\n";
  md << "| V1 position error, mean / std [full-res. px] | 0.3 / 3.5 | "
     << pair(v1, "snn/position_full_res_px/mean", "snn/position_full_res_px/std", 2) << " | "
     << pair(v1, "teacher/position_full_res_px/mean", "teacher/position_full_res_px/std", 2)
     << " | v1/perception_v1.json, " << n.v1_frames << " test frames (seed " << kSeedV1 << ") |\n";
  md << "| V1 angle error, mean / std [rad] | 0.002 / 0.033 | "
     << pair(v1, "snn/angle_rad/mean", "snn/angle_rad/std", 4) << " | "
     << pair(v1, "teacher/angle_rad/mean", "teacher/angle_rad/std", 5) << " | v1 |\n";
  md << "| VH distance r error, mean / std [µm] | 0.88 / 13.77 | "
     << pair(vh, "snn/r_um/mean", "snn/r_um/std", 1) << " | "
     << pair(vh, "teacher/r_um/mean", "teacher/r_um/std", 1) << " | vh/perception_vh.json, "
     << n.vh_states << " test states (seed " << kSeedVh << ") |\n";
  md << "| VH R² of r | 0.99 | " << num(at(vh, "snn/r_R2"), 3) << " | "
     << num(at(vh, "teacher/r_R2"), 3) << " | vh |\n";
  md << "| VH polar angle θ std [rad] | 0.075 | " << num(at(vh, "snn/theta_rad/std"), 3) << " | "
     << num(at(vh, "teacher/theta_rad/std"), 3) << " | vh |\n";
  md << "| prediction error of r at t+1, mean / std [µm] | 1.62 / 13.6 | "
     << pair(pr, "predictors/snn_summary/0/r_error_mean_um", "predictors/snn_summary/0/r_error_std_um", 2)
     << " (summary) | "
     << pair(pr, "predictors/teacher_mean/0/r_error_mean_um", "predictors/teacher_mean/0/r_error_std_um", 2)
     << " (teacher members' mean) | pfc_predict/control_pfc_predict.json, " << n.predict_sequences
     << " sequences (seed " << kSeedPredict << ") |\n";
  md << "| σ calibration: truths within ±1σ / ±2σ at t+1 | – | "
     << pair(pr, "sigma_calibration/snn_summary/0/within_1_sigma",
             "sigma_calibration/snn_summary/0/within_2_sigma", 3)
     << " | " << pair(pr, "sigma_calibration/teacher_members/0/within_1_sigma",
                      "sigma_calibration/teacher_members/0/within_2_sigma", 3)
     << " | pfc_predict (0.683 / 0.954 if Gaussian) |\n";
  md << "| cerebellum: intrusions driven out of s_T within " << num(at(cb, "setup/steps"), 0)
     << " steps / never deeper | \"straight out\" | "
     << pair(cb, "snn/exited_share", "snn/never_deeper_share", 3) << " | "
     << pair(cb, "teacher/exited_share", "teacher/never_deeper_share", 3)
     << " | cerebellum/control_cerebellum.json, " << n.intrusions << " random intrusions (seed "
     << kSeedIntrusions << ") |\n";
  md << "| planner τ_p error rms against the teacher [µm/s] (Table III) | – | "
     << num(at(pl, "table/planner/error_rms"), 1) << " | 0 | pfc_plan/control_pfc_plan.json, "
     << n.plan_states << " states (seed " << kSeedPlan << ") |\n";
  md << "| closed loop, predictive: episodes with a collision | 0 (\"collision-free\") | "
     << num(at(snn, "controllers/predictive/episodes_with_collision"), 0) << " | "
     << num(at(teacher, "controllers/predictive/episodes_with_collision"), 0)
     << " | loop_snn, loop_teacher: " << n.episodes << " episodes (seed " << kSeedEpisodes
     << ", vision) |\n";
  md << "| closed loop, predictive: goals reached | – | "
     << num(at(snn, "controllers/predictive/goals_reached"), 0) << " | "
     << num(at(teacher, "controllers/predictive/goals_reached"), 0) << " | loop |\n";
  md << "| closed loop: mean deepest intrusion, predictive / baseline [µm] (where either "
        "intrudes) | \"only slightly\" beyond s_T / deep | "
     << pair(snn, "comparison/predictive_mean_intrusion_um", "comparison/baseline_mean_intrusion_um", 1)
     << " (ratio " << num(at(snn, "comparison/ratio_predictive_to_baseline"), 3) << ") | – | loop_snn |\n";
  md << "| batch-1 step [ms]: V1 / VH / pfc_plan | 62 / 68 / 74 ms of *simulated* time (the "
        "paper's response times, 1 ms a step, T = 50) | "
     << num(at(v1, "snn/step_ms/median"), 1) << " / " << num(at(vh, "inference_ms_batch1/snn"), 2)
     << " / " << num(at(pl, "snn_ms_1_core/planner_step"), 2) << " ms of wall time | "
     << num(at(v1, "teacher/step_ms/median"), 1) << " / "
     << num(at(vh, "inference_ms_batch1/teacher"), 2) << " / – | v1, vh, pfc_plan |\n\n";

  md << "## Fig. 7 / Table II: V1 and VH\n\n"
     << image(dir, "v1/fig7_v1.png", "Fig. 7, V1") << image(dir, "vh/fig7_vh.png", "Fig. 7, VH");
  md << "## Fig. 8: the cerebellum from random intrusions\n\n"
     << image(dir, "cerebellum/fig8.png", "Fig. 8");
  md << "## Fig. 9: prediction error and σ\n\n" << image(dir, "pfc_predict/fig9.png", "Fig. 9");
  md << "## Fig. 10: firing rates\n\n"
     << image(dir, "v1/fig10_v1.png", "Fig. 10, V1") << image(dir, "vh/fig10_vh.png", "Fig. 10, VH")
     << "The control regions' rates per layer are in control_cerebellum.json (`snn_layers`), "
        "control_pfc_predict.json (`snn_layers_member_0`, `snn_layers_summary`) and "
        "control_pfc_plan.json (`layers`).\n\n";
  md << "## Fig. 11: avoidance against the baseline, every region on its network\n\n"
     << image(dir, "loop_snn/fig11.png", "Fig. 11") << image(dir, "loop_snn/intrusion_scatter.png", "deepest intrusions");
  md << "## Fig. 13: one full run\n\n" << image(dir, "fig13.png", "Fig. 13")
     << "Panel (d) rasters each region's output layer over the run (`eval avoidance --spikes`, "
        "fig13_run/traces/*_spikes.csv, which has every network run of every step).\n\n";
  md << "## Table III: planning\n\n| subnetwork | states | error rms [µm/s] | rotation rms [rad/s] "
        "| answering 0 | mean cosine |\n| --- | --- | --- | --- | --- | --- |\n";
  for (const char* s : {"attraction", "intrusion", "intrusion_intruding", "saturation", "planner"}) {
    const std::string p = std::string("table/") + s + "/";
    md << "| " << s << " | " << num(at(pl, p + "states"), 0) << " | "
       << num(at(pl, p + "error_rms"), 1) << " | " << num(at(pl, p + "rotation_error_rms_rad_s"), 3)
       << " | " << num(at(pl, p + "zero_output_error_rms"), 1) << " | "
       << num(at(pl, p + "mean_cosine"), 3) << " |\n";
  }
  md << "\n## Steps\n\n| step | status | wall [s] | log |\n| --- | --- | --- | --- |\n";
  for (const Step& s : steps)
    md << "| " << s.title << " | " << (s.skipped ? "done earlier (--resume)" : s.ok ? "ok" : "**failed**")
       << " | " << (s.skipped ? "–" : num(s.wall_s, 1)) << " | logs/" << s.id << ".log |\n";
  md.close();
  fs::rename(dir / "report.md.part", dir / "report.md");
}

// ---------------------------------------------------------------------------------------------

std::vector<Step> plan_steps(const EvalReportOptions& o, const Sizes& n, const fs::path& dir,
                             const std::string& snn, const Models& m) {
  const std::string d = dir.string(), j = std::to_string(o.jobs);
  auto data = [&](const std::string& module) { return d + "/data/" + module + "/" + module + ".h5"; };
  auto dataset = [&](const std::string& module, int count, unsigned seed) {
    return Step{"data_" + module, "test set " + module,
                {"dataset", "--module", module, "--count", std::to_string(count), "--seed",
                 std::to_string(seed), "--out", d + "/data/" + module, "--jobs", j}};
  };
  std::vector<Step> s;
  s.push_back(dataset("v1", n.v1_frames, kSeedV1));
  s.push_back(dataset("vh", n.vh_states, kSeedVh));
  s.push_back(dataset("pfc_predict", n.predict_sequences, kSeedPredict));
  s.push_back(dataset("plan", n.plan_states, kSeedPlan));
  s.push_back({"v1", "V1 (Fig. 7, Table II, Fig. 10)",
               {"eval", "perception", "--module", "v1", "--config", snn + "/v1.yaml", "--data",
                data("v1"), "--out", d + "/v1"}});
  s.push_back({"vh", "VH (Fig. 7, Table II, Fig. 10)",
               {"eval", "perception", "--module", "vh", "--config", snn + "/vh.yaml", "--data",
                data("vh"), "--out", d + "/vh"}});
  s.push_back({"cerebellum", "cerebellum (Fig. 8)",
               {"eval", "control", "--module", "cerebellum", "--model", m.cerebellum,
                "--episodes", std::to_string(n.intrusions), "--seed",
                std::to_string(kSeedIntrusions), "--out", d + "/cerebellum"}});
  Step predict{"pfc_predict", "prediction ensemble and summary (Fig. 9)",
               {"eval", "control", "--module", "pfc_predict", "--model"}};
  for (const auto& f : m.members) predict.args.push_back(f);
  for (const std::string& a : std::vector<std::string>{"--summary", m.summary, "--data", data("pfc_predict"), "--out",
                              d + "/pfc_predict"})
    predict.args.push_back(a);
  s.push_back(predict);
  s.push_back({"pfc_plan", "planning (Table III)",
               {"eval", "control", "--module", "pfc_plan", "--model", m.plan[0], m.plan[1],
                m.plan[2], "--data", data("plan"), "--out", d + "/pfc_plan"}});
  const std::vector<std::string> loop{"eval", "avoidance", "--perception", "vision", "--episodes",
                                      std::to_string(n.episodes), "--seed",
                                      std::to_string(kSeedEpisodes), "--jobs", j, "--force"};
  Step loop_snn{"loop_snn", "closed loop, every region on its network, predictive and baseline", loop};
  for (const std::string& a : std::vector<std::string>{
           "--v1", snn + "/v1.yaml", "--vh", snn + "/vh.yaml", "--cerebellum", snn + "/cerebellum.yaml",
        "--pfc-predict", snn + "/pfc_predict.yaml", "--pfc-summary", snn + "/pfc_summary.yaml",
        "--pfc-plan", snn + "/pfc_plan.yaml", "--out", d + "/loop_snn"})
    loop_snn.args.push_back(a);
  s.push_back(loop_snn);
  // Fig. 13's episode again, alone, with what every network fired (--spikes).
  Step run13{"fig13_run", "Fig. 13's episode again, with its spikes", {}};
  run13.args = loop_snn.args;
  run13.args.back() = d + "/fig13_run";
  run13.prepare = [d](Step& st) {
    const int e = fig13_episode(fs::path(d) / "loop_snn/summary.json");
    for (std::size_t i = 0; i + 1 < st.args.size(); ++i)
      if (st.args[i] == "--episodes") st.args[i + 1] = "1";
    for (const std::string& a : std::vector<std::string>{"--first-episode", std::to_string(e),
                                                          "--controllers", "predictive", "--spikes"})
      st.args.push_back(a);
  };
  Step loop_teacher{"loop_teacher", "closed loop, every region on its teacher, predictive", loop};
  for (const std::string& a : std::vector<std::string>{"--controllers", "predictive", "--out", d + "/loop_teacher"})
    loop_teacher.args.push_back(a);
  s.push_back(run13);
  s.push_back(loop_teacher);
  s.push_back({"fig11", "Fig. 11", {"python", io::resolve_data("plot/fig11.py"), d + "/loop_snn"}});
  s.push_back({"fig13", "Fig. 13",
               {"python", io::resolve_data("plot/fig13.py"), d + "/fig13_run", "--out",
                d + "/fig13.png"}});
  return s;
}

}  // namespace

void add_eval_report(CLI::App& eval, std::shared_ptr<EvalReportOptions> o, CLI::App** sub) {
  CLI::App* c = eval.add_subcommand(
      "report",
      "The paper's figures on the shipped spiking networks in one command: seeded test sets, "
      "eval perception (V1, VH: Fig. 7 / Table II, Fig. 10), eval control (cerebellum: Fig. 8; "
      "pfc_predict and pfc_summary: Fig. 9; pfc_plan: Table III), eval avoidance with every "
      "region on its network against the baseline (Fig. 11) and on its teachers, Fig. 13 from one "
      "episode; writes DIR/report.md with every figure and our numbers beside the paper's, each "
      "step's output in DIR/logs. The paper's sizes take about an hour on 2 cores (most of it the "
      "closed loop: --episodes); --quick checks the whole pipeline in minutes.");
  c->add_option("--out", o->out, "Output directory")->required();
  c->add_option("--preset", o->preset, "Networks: compact (the shipped models)")
      ->capture_default_str()
      ->check(CLI::IsMember({"compact", "paper"}));
  c->add_option("--snn-config", o->snn_dir,
                "Folder of the regions' snn configs (v1.yaml, vh.yaml, cerebellum.yaml, "
                "pfc_predict.yaml, pfc_summary.yaml, pfc_plan.yaml). Default: the neuroservo "
                "home's deploy/config/snn")
      ->check(CLI::ExistingDirectory);
  c->add_option("--episodes", o->episodes, "Closed-loop episodes (Fig. 11), seed 1")
      ->capture_default_str()
      ->check(CLI::Range(1, 100000));
  c->add_flag("--quick", o->quick,
              "A few samples of everything (40 frames, 4 episodes, ...): checks the pipeline, not "
              "figures to quote");
  c->add_flag("--resume", o->resume, "Skip the steps an earlier run into --out finished");
  c->add_option("-j,--jobs", o->jobs, "Threads of the datasets and the closed loop (0: one per core)")
      ->capture_default_str()
      ->check(CLI::Range(0, 1024));
  *sub = c;
}

int run_eval_report(const EvalReportOptions& o) {
  if (o.preset == "paper" && o.snn_dir.empty()) {
    std::cerr << "eval report: --preset paper: no paper-scale models are shipped (the presets "
                 "*_paper.yaml are not trained here, docs/snn.md); train them and pass "
                 "--snn-config DIR with configs that name them\n";
    return 2;
  }
  const std::string snn =
      o.snn_dir.empty() ? io::resolve_data("deploy/config/snn") : fs::absolute(o.snn_dir).string();
  const fs::path dir = fs::absolute(o.out);
  fs::create_directories(dir / "logs");
  const Sizes n = Sizes::of(o);
  std::vector<Step> steps;
  try {
    steps = plan_steps(o, n, dir, snn, read_models(snn));
  } catch (const std::exception& e) {
    std::cerr << "eval report: " << e.what() << "\n";
    return 2;
  }
  int failed = 0;
  const auto t0 = std::chrono::steady_clock::now();
  for (std::size_t i = 0; i < steps.size(); ++i) {
    Step& s = steps[i];
    const fs::path done = dir / "logs" / (s.id + ".done");
    // The step's own progress goes to its log: named here, so a long step can be followed.
    std::cout << "eval report: [" << i + 1 << "/" << steps.size() << "] " << s.title
              << " (logs/" << s.id << ".log) ... " << std::flush;
    if (o.resume && fs::exists(done)) {
      s.skipped = s.ok = true;
      std::cout << "done earlier\n";
      continue;
    }
    fs::remove(done);
    const auto start = std::chrono::steady_clock::now();
    const int rc = with_output_to(dir / "logs" / (s.id + ".log"), [&] {
      if (s.prepare) s.prepare(s);
      return run_args(s.args);
    });
    s.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    s.ok = rc == 0;
    if (s.ok) std::ofstream(done) << "ok\n";
    else ++failed;
    std::cout << (s.ok ? "ok" : "FAILED (exit " + std::to_string(rc) + ", logs/" + s.id + ".log)")
              << " (" << std::fixed << std::setprecision(1) << s.wall_s << " s)\n";
  }
  write_page(dir, o, n, steps);
  std::cout << "eval report: wrote " << (dir / "report.md").string() << " ("
            << std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count()
            << " s" << (failed ? ", " + std::to_string(failed) + " steps failed" : "") << ")\n";
  return failed ? 1 : 0;
}

}  // namespace neuroservo::cli
