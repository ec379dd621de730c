/// The in-process teacher loop (evaluation::run_episode), its scores, and `neuroservo eval
/// avoidance` end to end (files written, errors named). Perception "features" keeps these fast;
/// the vision loop is exercised by one short episode.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <set>
#include <string>
#include <sys/wait.h>
#include <unistd.h>

#include "neuroservo/evaluation/closed_loop.hpp"
#include "neuroservo/evaluation/config.hpp"
#include "neuroservo/evaluation/report.hpp"
#include "neuroservo/io/config.hpp"
#include "neuroservo/regions/planning.hpp"
#include "neuroservo/sim/rig.hpp"
#include "neuroservo/sim/scenario.hpp"
#include "neuroservo/sim/truth_distance.hpp"

namespace fs = std::filesystem;
using namespace neuroservo;
using evaluation::Controller;
using evaluation::Perception;

namespace {

const std::string kSource = NEUROSERVO_SOURCE_DIR;
const std::string kCli = NEUROSERVO_BINARY_DIR "/bin/neuroservo";

/// The teacher deployment's files, the source tree's (`neuroservo eval`'s defaults in a build tree).
evaluation::LoopFiles teacher_files() { return evaluation::LoopFiles::under(kSource); }
/// The teacher deployment's setup (cameras binned 4x, the shipped calibration and gains, the
/// gateway's axis bounds, the regions' parameters).
evaluation::DeploymentConfig deployment() { return evaluation::load_deployment(teacher_files()); }
evaluation::LoopConfig teacher_config() { return deployment().loop; }

/// The first `n` scenarios of the deployment's seeded sequence, as the rig service plays them.
std::vector<sim::Scenario> scenarios(const evaluation::LoopConfig& c, int n) {
  sim::ScenarioSampler s(c.rig, deployment().scenario);
  s.set_closest_distance(sim::certified_closest_distance());
  std::vector<sim::Scenario> out;
  for (int i = 0; i < n; ++i) out.push_back(s.sample());
  return out;
}

/// The first crossing scenario of seed 1 (without avoidance its straight path intrudes).
sim::Scenario first_crossing(const evaluation::LoopConfig& c, int* index = nullptr) {
  const auto sc = scenarios(c, 20);
  for (int i = 0; i < static_cast<int>(sc.size()); ++i)
    if (sc[i].crossing) {
      if (index) *index = i;
      return sc[i];
    }
  ADD_FAILURE() << "no crossing scenario among the first 20 of seed 1";
  return sc[0];
}

struct Cli {
  int rc = 0;
  std::string output;
};

Cli cli(const std::string& args) {
  const std::string cmd = "cd '" + kSource + "' && '" + kCli + "' " + args + " 2>&1";
  Cli r;
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return {-1, "popen failed"};
  char buf[4096];
  std::size_t n;
  while ((n = fread(buf, 1, sizeof buf, p)) > 0) r.output.append(buf, n);
  const int st = pclose(p);
  r.rc = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return r;
}

fs::path temp_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() /
                     ("neuroservo_test_eval_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  return d;
}

}  // namespace

TEST(ClosedLoop, PredictiveTeacherReachesTheGoalOfACrossingEpisodeWithoutCollision) {
  const auto cfg = teacher_config();
  const sim::Scenario sc = first_crossing(cfg);
  const auto r = evaluation::run_episode(cfg, sc, 0, Controller::predictive, Perception::features);
  EXPECT_EQ(r.collision_steps, 0);
  EXPECT_TRUE(r.goal_reached) << "final goal error " << r.goal_error_px << " px";
  EXPECT_GT(r.goal_error_px_start, 10 * cfg.episode.goal_tolerance_px);  // a real move, not a no-op
  EXPECT_LE(r.goal_error_px, cfg.episode.goal_tolerance_px);
  EXPECT_EQ(r.safe_stops, 0);
  ASSERT_EQ(static_cast<int>(r.trace.size()), r.steps);
  // Scores agree with the trace they summarise.
  double r_min = INFINITY;
  for (const auto& s : r.trace) r_min = std::min(r_min, s.r);
  EXPECT_DOUBLE_EQ(r.r_min, r_min);
  EXPECT_DOUBLE_EQ(r.deepest_intrusion_um, std::max(0.0, cfg.task.s_T - r_min));
}

TEST(ClosedLoop, BaselineComesCloserThanThePredictiveControllerOnACrossingEpisode) {
  const auto cfg = teacher_config();
  const sim::Scenario sc = first_crossing(cfg);
  const auto p = evaluation::run_episode(cfg, sc, 0, Controller::predictive, Perception::features);
  const auto b = evaluation::run_episode(cfg, sc, 0, Controller::baseline, Perception::features);
  EXPECT_LT(b.r_min, cfg.task.s_T) << "the baseline acts only inside s_T: it must intrude here";
  EXPECT_LT(b.r_min, p.r_min);
  // The baseline has no predictive term.
  for (const auto& s : b.trace) ASSERT_EQ(s.tau_predictive, 0.0);
  for (const auto& s : b.trace) ASSERT_TRUE(std::isnan(s.r_pred));
}

TEST(ClosedLoop, ASecondRunGivesTheSameTrace) {
  auto cfg = teacher_config();
  cfg.episode.max_steps = 30;
  const sim::Scenario sc = first_crossing(cfg);
  for (Perception per : {Perception::features, Perception::vision}) {
    const auto a = evaluation::run_episode(cfg, sc, 0, Controller::predictive, per);
    const auto b = evaluation::run_episode(cfg, sc, 0, Controller::predictive, per);
    ASSERT_EQ(a.trace.size(), b.trace.size());
    for (std::size_t i = 0; i < a.trace.size(); ++i) {
      ASSERT_EQ(a.trace[i].r, b.trace[i].r) << to_string(per) << " step " << i;
      ASSERT_EQ(a.trace[i].tau, b.trace[i].tau) << to_string(per) << " step " << i;
    }
  }
}

TEST(ClosedLoop, TheCommandRespectsTheGatewayBounds) {
  auto cfg = teacher_config();
  cfg.episode.max_steps = 60;
  const sim::Scenario sc = first_crossing(cfg);
  for (Controller c : {Controller::predictive, Controller::baseline}) {
    const auto r = evaluation::run_episode(cfg, sc, 0, c, Perception::features);
    for (const auto& s : r.trace) {
      ASSERT_LE(s.tau.norm(), cfg.task.tau_max * (1 + 1e-12));
      for (int i = 0; i < 10; ++i) ASSERT_LE(std::abs(s.tau[i]), cfg.axis_max[i] * (1 + 1e-12));
    }
  }
}

TEST(ClosedLoop, TheShippedCalibrationMatchesTheSimulatedTeacherRig) {
  // deploy/config/calibration.yaml is a `neuroservo calibrate` run on this rig: its regressed
  // Jacobians must agree with the simulator's exact ones (else the regions steer a different rig).
  const auto cfg = teacher_config();
  const sim::Rig rig(cfg.rig);
  const sim::Truth t = rig.truth();
  EXPECT_LT((cfg.calibration.J_u - t.J_u).norm() / t.J_u.norm(), 0.01);
  for (int o = 0; o < 2; ++o) {
    EXPECT_LT((cfg.calibration.J_alpha[o] - t.J_alpha[o]).norm() / t.J_alpha[o].norm(), 0.01) << o;
    EXPECT_NEAR(cfg.calibration.radius_um[o], rig.object(o).radius_um, 0.01 * rig.object(o).radius_um);
  }
}

TEST(ClosedLoop, BadConfigNamesTheField) {
  auto cfg = teacher_config();
  cfg.summary.expected_members = 0;
  const sim::Scenario sc = scenarios(cfg, 1)[0];
  try {
    evaluation::run_episode(cfg, sc, 0, Controller::predictive, Perception::features);
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("members"), std::string::npos) << e.what();
  }
  cfg = teacher_config();
  cfg.predictor.horizon = cfg.summary.horizon + 1;  // the summary would reject every member
  try {
    evaluation::run_episode(cfg, sc, 0, Controller::predictive, Perception::features);
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("horizon"), std::string::npos) << e.what();
  }
  EXPECT_THROW(evaluation::controller_from_string("pid"), std::invalid_argument);
  EXPECT_THROW(evaluation::perception_from_string("lidar"), std::invalid_argument);
}

TEST(ClosedLoop, RegionParametersComeFromTheServicesFilesCheckedAsTheServicesCheckThem) {
  const fs::path dir = temp_dir("regions");
  fs::create_directories(dir);
  evaluation::LoopFiles files = teacher_files();
  files.pfc_plan = (dir / "pfc_plan.yaml").string();
  files.v1 = (dir / "v1.yaml").string();
  files.vh = (dir / "vh.yaml").string();
  std::ofstream(files.pfc_plan) << "stall_steps: 0\nretreat_along: both_views\nsaturation: joint\n"
                                   "deadline_s: 0.3\n";
  std::ofstream(files.v1) << "hidden_motion: velocity\ngate_px: 8\n";
  std::ofstream(files.vh) << "direction: eq10\n";
  files.pfc_summary = (dir / "pfc_summary.yaml").string();
  std::ofstream(files.pfc_summary) << "members: 5\nhorizon: 3\n";
  files.episode_monitor = (dir / "monitor.yaml").string();
  std::ofstream(files.episode_monitor) << "max_steps: 50\nsettle_steps: 5\nsummary: x.json\n";
  const evaluation::LoopConfig lc = evaluation::load_deployment(files).loop;
  EXPECT_EQ(lc.planner.stall_steps, 0);
  EXPECT_EQ(lc.planner.retreat_along, "both_views");
  EXPECT_EQ(lc.planner.saturation, "joint");
  EXPECT_EQ(lc.planner.max_retreats, regions::PlanningTeacher::Params{}.max_retreats);
  EXPECT_EQ(lc.v1.hidden_motion, "velocity");
  EXPECT_EQ(lc.v1.gate_px, 8.0);
  EXPECT_EQ(lc.vh.direction, "eq10");
  EXPECT_EQ(lc.summary.expected_members, 5);
  EXPECT_EQ(lc.episode.max_steps, 50);
  EXPECT_EQ(lc.episode.settle_steps, 5);
  // A typo is rejected naming the file and the key, as neuroservo-pfc_plan rejects it.
  std::ofstream(files.pfc_plan) << "stall_step: 3\n";
  try {
    evaluation::load_deployment(files);
    FAIL() << "no throw";
  } catch (const io::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("stall_step"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("pfc_plan.yaml"), std::string::npos) << e.what();
  }
  std::ofstream(files.pfc_plan) << "retreat_along: sideways\n";
  EXPECT_THROW(evaluation::load_deployment(files), io::ConfigError);
  fs::remove_all(dir);
}

// The shipped snn v1 file reaches the in-process loop whole: its foveal stages (coarse to fine)
// and their passes, not only the global model (an in-process V1 without them measured ≈ 50 px).
TEST(LoadDeployment, TheSnnV1FilesFovealStagesReachTheLoop) {
  evaluation::LoopFiles files = teacher_files();
  files.v1 = std::string(NEUROSERVO_SOURCE_DIR) + "/deploy/config/snn/v1.yaml";
  const evaluation::LoopConfig lc = evaluation::load_deployment(files).loop;
  ASSERT_EQ(lc.backends.v1.backend, regions::Backend::snn);
  ASSERT_EQ(lc.backends.v1_stages.fovea.size(), 2u);
  EXPECT_NE(lc.backends.v1_stages.fovea[0].find("v1_fovea_wide_compact.nsm"), std::string::npos);
  EXPECT_NE(lc.backends.v1_stages.fovea[1].find("v1_fovea_compact.nsm"), std::string::npos);
  EXPECT_EQ(lc.backends.v1_snn.fovea_passes, 2);
}

TEST(Report, IntrusionIsAveragedOverTheEpisodesWhereEitherIntrudes) {
  auto ep = [](int e, Controller c, double depth) {
    evaluation::EpisodeResult r;
    r.episode = e;
    r.controller = c;
    r.deepest_intrusion_um = depth;
    r.r_min = 400.0 - depth;
    return r;
  };
  // Episode 0: neither intrudes (left out); 1: both; 2: only the baseline; 3: unpaired.
  const std::vector<evaluation::EpisodeResult> p = {ep(0, Controller::predictive, 0),
                                                    ep(1, Controller::predictive, 20),
                                                    ep(2, Controller::predictive, 0),
                                                    ep(3, Controller::predictive, 90)};
  const std::vector<evaluation::EpisodeResult> b = {ep(0, Controller::baseline, 0),
                                                    ep(1, Controller::baseline, 100),
                                                    ep(2, Controller::baseline, 60)};
  const auto c = evaluation::compare(p, b);
  EXPECT_EQ(c.paired_episodes, 3);
  EXPECT_EQ(c.episodes_either_intrudes, 2);
  EXPECT_DOUBLE_EQ(c.predictive_mean_intrusion_um, 10.0);
  EXPECT_DOUBLE_EQ(c.baseline_mean_intrusion_um, 80.0);
  EXPECT_DOUBLE_EQ(c.ratio, 0.125);
  EXPECT_EQ(c.predictive_shallower, 2);
  const auto s = evaluation::summarise(p);
  EXPECT_EQ(s.episodes_intruding, 2);
  EXPECT_DOUBLE_EQ(s.max_deepest_intrusion_um, 90.0);
}

TEST(Report, Fig13IsTheEpisodeOfTheMedianIntrusionElseTheFirst) {
  auto ep = [](int e, double depth) {
    evaluation::EpisodeResult r;
    r.episode = e;
    r.controller = Controller::predictive;
    r.deepest_intrusion_um = depth;
    return r;
  };
  // Inside s_T: 7 (30 um), 9 (5 um), 4 (80 um): the median is episode 7's; 8 never came inside.
  EXPECT_EQ(evaluation::fig13_episode({ep(8, 0), ep(7, 30), ep(9, 5), ep(4, 80)}), 7);
  EXPECT_EQ(evaluation::fig13_episode({ep(8, 0), ep(7, 30), ep(9, 5)}), 7);  // the upper median
  EXPECT_EQ(evaluation::fig13_episode({ep(5, 0), ep(6, 0)}), 5);
  EXPECT_EQ(evaluation::fig13_episode({}), -1);
}

TEST(Report, TraceCsvHasOneFieldPerColumnAndEmptyForUnknown) {
  evaluation::EpisodeResult r;
  evaluation::StepRecord s;
  s.r = 512.5;  // r_est, r_pred, sigma_pred stay NaN
  r.trace = {s, s};
  std::ostringstream out;
  evaluation::write_trace_csv(out, r);
  std::istringstream in(out.str());
  std::string header, row;
  std::getline(in, header);
  auto fields = [](const std::string& l) { return std::count(l.begin(), l.end(), ',') + 1; };
  int rows = 0;
  while (std::getline(in, row)) {
    ++rows;
    EXPECT_EQ(fields(row), fields(header));
    EXPECT_NE(row.find("512.5"), std::string::npos);
    EXPECT_NE(row.find(",,"), std::string::npos) << "NaN must be an empty field: " << row;
    EXPECT_EQ(row.find("nan"), std::string::npos) << row;
  }
  EXPECT_EQ(rows, 2);
}

// A trace read back is the trace written (to test a region on the states a loop visited): every
// field, NaN and unknown features as empty; a foreign file is refused naming what is wrong.
TEST(Report, TraceCsvReadsBackWhatWasWritten) {
  evaluation::EpisodeResult r;
  evaluation::StepRecord a;
  a.k = 7;
  a.r = 212.25;
  a.s = {-100.5, 150.0, 80.125};
  a.overlap = false;
  a.r_est = 330.0;  // r_pred, sigma_pred stay NaN
  a.views_valid = {true, false, true, true};
  a.x_true = task::StateX::Zero();
  a.x_true[8] = 3.125;
  a.x_est = a.x_true;
  a.x_est[0] = NAN;  // V1 did not see u_a1
  a.tau[9] = -2.5;
  a.safe_stop = true;
  evaluation::StepRecord b = a;
  b.k = 8;
  b.overlap = true;
  r.trace = {a, b};
  std::ostringstream out;
  evaluation::write_trace_csv(out, r);
  std::istringstream in(out.str());
  const std::vector<evaluation::StepRecord> back = evaluation::read_trace_csv(in, "t");
  ASSERT_EQ(back.size(), 2u);
  EXPECT_EQ(back[0].k, 7u);
  EXPECT_EQ(back[0].r, 212.25);
  EXPECT_EQ(back[0].s, a.s);
  EXPECT_EQ(back[0].r_est, 330.0);
  EXPECT_TRUE(std::isnan(back[0].r_pred));
  EXPECT_EQ(back[0].views_valid, a.views_valid);
  EXPECT_EQ(back[0].x_true[8], 3.125);
  EXPECT_TRUE(std::isnan(back[0].x_est[0]));
  EXPECT_EQ(back[0].x_est[1], 0.0);
  EXPECT_EQ(back[0].tau[9], -2.5);
  EXPECT_TRUE(back[0].safe_stop);
  EXPECT_FALSE(back[0].overlap);
  EXPECT_TRUE(back[1].overlap);

  auto error_of = [](const std::string& text) {
    std::istringstream i(text);
    try {
      evaluation::read_trace_csv(i, "t.csv");
    } catch (const std::runtime_error& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(error_of("k,r_um\n1,2\n").find("t.csv: not a trace of this build: no column 's_x_um'"),
            std::string::npos);
  std::string bad = out.str();
  bad.replace(bad.find("212.25"), 6, "2x2.25");
  EXPECT_NE(error_of(bad).find("t.csv:2: column 'r_um' is not a number: '2x2.25'"),
            std::string::npos)
      << error_of(bad);
  std::string short_row = out.str();
  short_row.erase(short_row.find("\n8,") - 2);
  EXPECT_NE(error_of(short_row).find("t.csv:2: "), std::string::npos) << error_of(short_row);
}

TEST(EvalCli, WritesASummaryAndATracePerRunAndRefusesToOverwrite) {
  const fs::path out = temp_dir("cli");
  const auto r = cli("eval avoidance --episodes 2 --perception features --max-steps 40 --jobs 2 --out " +
                     out.string());
  ASSERT_EQ(r.rc, 0) << r.output;
  std::ifstream f(out / "summary.json");
  ASSERT_TRUE(f) << r.output;
  const auto j = nlohmann::json::parse(f);
  EXPECT_EQ(j["episodes"], 2);
  ASSERT_EQ(j["runs"].size(), 4u);
  EXPECT_EQ(j["controllers"]["predictive"]["episodes"], 2);
  EXPECT_EQ(j["controllers"]["baseline"]["episodes"], 2);
  EXPECT_TRUE(j.contains("comparison"));
  for (const auto& run : j["runs"]) {
    char name[64];
    std::snprintf(name, sizeof name, "episode_%04d_%s.csv", run["episode"].get<int>(),
                  run["controller"].get<std::string>().c_str());
    std::ifstream t(out / "traces" / name);
    ASSERT_TRUE(t) << name;
    int lines = 0;
    for (std::string l; std::getline(t, l);) ++lines;
    EXPECT_EQ(lines, run["steps"].get<int>() + 1) << name;  // header + one row per step
  }
  EXPECT_FALSE(fs::exists(out / "summary.json.part"));

  const auto again = cli("eval avoidance --episodes 1 --perception features --out " + out.string());
  EXPECT_EQ(again.rc, 1);
  EXPECT_NE(again.output.find("--force"), std::string::npos) << again.output;
  fs::remove_all(out);
}

TEST(EvalCli, RejectsBadOptionsNamingThem) {
  const fs::path out = temp_dir("bad");
  auto r = cli("eval avoidance --perception lidar --out " + out.string());
  EXPECT_NE(r.rc, 0);
  EXPECT_NE(r.output.find("--perception"), std::string::npos) << r.output;
  r = cli("eval avoidance --episodes 1 --gains /nonexistent.yaml --out " + out.string());
  EXPECT_EQ(r.rc, 1);
  EXPECT_NE(r.output.find("--gains"), std::string::npos) << r.output;
  r = cli("eval avoidance --episodes 1");
  EXPECT_NE(r.rc, 0);
  EXPECT_NE(r.output.find("--out"), std::string::npos) << r.output;
  fs::remove_all(out);
}

// --backends snn takes the six region files from deploy/config/snn/ (the demo's loop), and a file
// named on the command line stays as given.
TEST(EvalCli, BackendsSnnTakesTheRegionFilesFromTheSnnConfigsButAGivenFileWins) {
  const fs::path out = temp_dir("backends");
  const std::string teacher_vh = kSource + "/deploy/config/teacher/vh.yaml";
  const auto r = cli("eval avoidance --backends snn --vh " + teacher_vh +
                     " --episodes 1 --perception features --max-steps 3 --controllers predictive "
                     "--no-traces --jobs 1 --out " + out.string());
  ASSERT_EQ(r.rc, 0) << r.output;
  std::ifstream f(out / "summary.json");
  const auto c = nlohmann::json::parse(f)["config"];
  EXPECT_EQ(c["backends"], "snn");
  for (const char* region : {"v1", "pfc_plan", "pfc_predict", "pfc_summary", "cerebellum"}) {
    EXPECT_EQ(c[region], kSource + "/deploy/config/snn/" + region + ".yaml") << region;
    EXPECT_EQ(c[std::string(region) + "_backend"], "snn") << region;
  }
  EXPECT_EQ(c["vh"], teacher_vh);
  EXPECT_EQ(c["vh_backend"], "teacher");

  const auto bad = cli("eval avoidance --backends brain --episodes 1 --out " + out.string());
  EXPECT_NE(bad.rc, 0);
  EXPECT_NE(bad.output.find("--backends"), std::string::npos) << bad.output;
  fs::remove_all(out);
}

TEST(ClosedLoop, TheInProcessLoopRunsTheDeclaredNodesInTheDeclaredOrder) {
  // A node added to the loop declaration (common/loop) fails this until the in-process loop runs
  // it too: eval, datasets and benches must not drift from the services' wiring.
  const std::vector<std::string> declared = neuroservo::loop::Declaration::get().step_order();
  ASSERT_EQ(declared.size(), evaluation::InProcessLoop::kStages.size());
  for (std::size_t i = 0; i < declared.size(); ++i)
    EXPECT_EQ(declared[i], evaluation::InProcessLoop::kStages[i]) << "stage " << i;
}

// Fig. 13's rasters: with record_spikes every step keeps what each network region fired (its
// output layer), the teacher regions nothing; without it the records carry none.
TEST(ClosedLoop, RecordSpikesKeepsEachNetworkRegionsOutputSpikesPerStep) {
  evaluation::LoopFiles files = teacher_files();
  files.pfc_plan = kSource + "/deploy/config/snn/pfc_plan.yaml";
  files.cerebellum = kSource + "/deploy/config/snn/cerebellum.yaml";
  evaluation::LoopConfig lc = evaluation::load_deployment(files).loop;
  lc.episode.max_steps = 6;
  const sim::Scenario sc = first_crossing(lc);
  const auto quiet = evaluation::run_episode(lc, sc, 0, Controller::predictive, Perception::features);
  ASSERT_FALSE(quiet.trace.empty());
  for (const auto& r : quiet.trace) EXPECT_TRUE(r.spikes.empty());
  lc.record_spikes = true;
  const auto res = evaluation::run_episode(lc, sc, 0, Controller::predictive, Perception::features);
  ASSERT_EQ(res.trace.size(), quiet.trace.size());
  for (const auto& r : res.trace) {
    std::set<std::string> networks;
    for (const auto& n : r.spikes) {
      networks.insert(n.network);
      EXPECT_GT(n.T, 0) << n.network;
      for (const auto& s : n.spikes) {
        EXPECT_GE(s.t, 0);
        EXPECT_LT(s.t, n.T);
        EXPECT_LT(s.neuron, n.neurons) << n.network;
      }
    }
    // The planner runs attraction and saturation every step, the cerebellum its network; the
    // teacher regions (VH, the members, the summary) are no spike sources.
    EXPECT_TRUE(networks.count("pfc_plan/attraction")) << "step " << r.k;
    EXPECT_TRUE(networks.count("pfc_plan/saturation")) << "step " << r.k;
    EXPECT_TRUE(networks.count("cerebellum")) << "step " << r.k;
    EXPECT_FALSE(networks.count("vh"));
  }
  // Recording changes nothing the loop does.
  for (std::size_t i = 0; i < res.trace.size(); ++i)
    EXPECT_EQ(res.trace[i].tau, quiet.trace[i].tau) << "step " << i;
}
