// Multi-process: the whole teacher loop (rig, gateway, v1, vh, 3 pfc_predict members,
// pfc_summary, pfc_plan, cerebellum, episode monitor) over loopback on a DDS domain of this test's
// own, for the default scenario (the demo's). Checks, from the rig's ground truth, that the goal is
// reached without collision, that the monitor's summary agrees, and that the in-process loop
// (neuroservo eval) follows the same trajectory. And the live ensemble (issue 14): a member
// SIGKILLed mid-episode and started again while the loop runs.
#include <neuroservo/dds/node.hpp>
#include <neuroservo/msgs/msgs.hpp>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <Eigen/Core>
#include <filesystem>
#include <condition_variable>
#include <fstream>
#include <mutex>

#include <neuroservo/evaluation/closed_loop.hpp>
#include <neuroservo/evaluation/config.hpp>
#include <neuroservo/sim/truth_distance.hpp>

#include "../support/declared.hpp"
#include "../support/service_test.hpp"

using neuroservo::testing::bin;
using neuroservo::testing::Process;
using neuroservo::testing::source;
namespace dds = neuroservo::dds;
namespace msg = neuroservo::msg;
namespace fs = std::filesystem;
using namespace std::chrono_literals;

namespace {

/// The teacher deployment on this case's own domain (suite base 80).
class TeacherLoop : public neuroservo::testing::ServiceTest {
 protected:
  TeacherLoop() : ServiceTest(80, "teacher") {}
};

/// Enough for the default scenario to reach its goal (it does in 103 steps: README); the monitor
/// ends the episode there.
constexpr int kSteps = 220;

TEST_F(TeacherLoop, ApproachesGoalWithoutCollision) {
  const std::string cfg = source("deploy/config/teacher/");
  const std::string summary = (dir() / "summary.json").string();
  const std::string monitor_cfg =
      write("monitor.yaml", "max_steps: " + std::to_string(kSteps) + "\nsummary: " + summary + "\n");
  std::mutex mutex;
  std::map<std::uint64_t, msg::RigTruth> truth;
  std::optional<msg::Goal> goal;
  auto truth_reader = neuroservo::testing::observe<msg::RigTruth>(node(), "rig", "truth",
                                          [&](const msg::RigTruth& t, const dds::SampleMeta&) {
                                            std::lock_guard lock(mutex);
                                            truth[t.header().step()] = t;
                                          });
  auto goal_reader = neuroservo::testing::observe<msg::Goal>(node(), "rig", "goal",
                                     [&](const msg::Goal& g, const dds::SampleMeta&) {
                                       std::lock_guard lock(mutex);
                                       goal = g;
                                     });
  int started = 0;
  auto service = [&](const std::string& exe, std::vector<std::string> args) -> Process& {
    std::vector<std::string> argv{bin(exe)};
    argv.insert(argv.end(), args.begin(), args.end());
    return start(argv, exe + std::to_string(started++) + ".log");
  };
  Process& monitor = service("neuroservo-episode-monitor", {"--config", monitor_cfg});
  service("neuroservo-gateway", {"--config", cfg + "gateway.yaml"});
  service("neuroservo-v1", {"--config", cfg + "v1.yaml"});
  service("neuroservo-vh", {"--config", cfg + "vh.yaml"});
  for (int m = 0; m < 3; ++m)
    service("neuroservo-pfc_predict", {"--config", cfg + "pfc_predict.yaml", "--member", std::to_string(m)});
  service("neuroservo-pfc_summary", {"--config", cfg + "pfc_summary.yaml"});
  service("neuroservo-pfc_plan", {"--config", cfg + "pfc_plan.yaml"});
  service("neuroservo-cerebellum", {"--config", cfg + "cerebellum.yaml"});
  std::this_thread::sleep_for(1s);
  // The rig starts stepping only once pfc_plan, the cerebellum, the gateway, the monitor and this
  // observer hold the goal, and the monitor and this observer read rig/truth.
  service("neuroservo-rig",
          {"--config", cfg + "rig.yaml", "--wait-goal-readers", "5", "--wait-readers", "2"});

  const auto status = monitor.wait(200s);
  // Stop every service (SIGTERM: each logs its totals, pfc_plan how many steps it planned
  // without prediction) and the readers before looking at what they published: a callback
  // blocked on `mutex` would deadlock the reader's destruction.
  stop_all(SIGTERM, 10s);
  const std::string all_logs = logs();
  truth_reader = {};
  goal_reader = {};
  ASSERT_TRUE(status.has_value()) << "episode did not end\n" << all_logs;

  std::lock_guard lock(mutex);
  ASSERT_TRUE(goal.has_value()) << all_logs;
  ASSERT_GE(truth.size(), 20u) << all_logs;
  auto goal_error = [&](const msg::RigTruth& t) {
    double e = 0;
    for (int i = 0; i < 8; ++i) e = std::max(e, std::abs(goal->x_d()[i] - t.x()[i]));
    return e;
  };
  const double e0 = goal_error(truth.begin()->second), e1 = goal_error(truth.rbegin()->second);
  double r_min = INFINITY;
  for (const auto& [k, t] : truth) {
    ASSERT_TRUE(t.distance_valid());
    EXPECT_FALSE(t.overlap()) << "collision at step " << k;
    r_min = std::min(r_min, t.r());
  }
  EXPECT_GT(r_min, 0.0);
  EXPECT_LT(e1, 0.05 * e0) << "max |x_d - x| " << e0 << " -> " << e1 << " px\n" << all_logs;

  std::ifstream in(summary);
  ASSERT_TRUE(in) << all_logs;
  const auto j = nlohmann::json::parse(in);
  EXPECT_EQ(j["collisions"].get<int>(), 0);
  EXPECT_TRUE(j["goal_reached"].get<bool>()) << j.dump();
  EXPECT_LT(j["goal_error_px"].get<double>(), j["goal_error_px_start"].get<double>());
  RecordProperty("goal_error_px_start", std::to_string(e0));
  RecordProperty("goal_error_px_end", std::to_string(e1));
  RecordProperty("r_min_um", std::to_string(r_min));
  std::cout << "teacher loop: " << truth.size() << " steps, max |x_d - x| " << e0 << " -> " << e1
            << " px, min r " << r_min << " um\n";

  // The same episode in one process (evaluation::run_episode, the loop behind `neuroservo eval`)
  // must give the same trajectory: same classes, same lockstep order, DDS only carries the
  // messages. On a loaded host a deadline may be missed (see below); then the trajectories may
  // part, and only the bounds above are checked.
  {
    namespace ev = neuroservo::evaluation;
    // The deployment's own files (deploy/config/teacher), as `neuroservo eval` reads them.
    ev::DeploymentConfig dc = ev::load_deployment(ev::LoopFiles::under(source("")));
    dc.loop.episode.max_steps = static_cast<int>(truth.rbegin()->first);
    neuroservo::sim::ScenarioSampler sampler(dc.loop.rig, dc.scenario);
    sampler.set_closest_distance(neuroservo::sim::certified_closest_distance());
    neuroservo::sim::Scenario sc;
    for (std::uint64_t e = 0; e <= dc.episode; ++e) sc = sampler.sample();
    const auto in_process =
        ev::run_episode(dc.loop, sc, 0, ev::Controller::predictive, ev::Perception::vision);
    // The services' loop is the in-process loop only if no step took a different branch: every
    // step planned with prediction and with the goal, and no gateway safe stop (a deadline missed
    // on a loaded host).
    std::string parted;
    if (all_logs.find("(0 without prediction") == std::string::npos)
      parted = "pfc_plan planned some steps without prediction";
    else if (all_logs.find("no task/goal yet") != std::string::npos)
      parted = "pfc_plan planned some steps without the goal";
    else if (all_logs.find("safe stops 0,") == std::string::npos)
      parted = "the gateway made safe stops";
    if (parted.empty()) {
      int compared = 0;
      for (const auto& rec : in_process.trace) {
        const auto it = truth.find(rec.k);
        if (it == truth.end()) continue;
        ASSERT_NEAR(it->second.r(), rec.r, 1e-6) << "step " << rec.k << "\n" << all_logs;
        ++compared;
      }
      // Every in-process step (it stops at the goal; the rig may step on until it is stopped)
      // has its published twin.
      EXPECT_EQ(compared, static_cast<int>(in_process.trace.size()));
      EXPECT_GE(compared, 20);
      std::cout << "in-process loop: same r as the services at " << compared << " steps\n";
    } else {
      std::cout << parted << " (loaded host): trajectories not compared\n";
    }
  }
}

/// Members are not required: SIGKILL one mid-episode, and the loop goes on. pfc_summary notices
/// its death by liveliness (health: 2 alive), answers at the two left (members = 2 in its
/// summaries), takes the member back when it is started again (3 alive, members = 3), and the
/// episode converges without a collision. Every wait is for an event on the topics.
TEST_F(TeacherLoop, AMemberKilledAndRestartedMidEpisodeNeverStopsTheLoop) {
  const std::string cfg = source("deploy/config/teacher/");
  // A goal tolerance no step meets: the monitor does not end the episode; the test does, once it
  // has seen what it waits for.
  const std::string monitor_cfg =
      write("monitor.yaml", "max_steps: 2000\ngoal_tolerance_px: 1.0e-9\n");
  std::mutex mutex;
  std::condition_variable changed;
  std::map<std::uint64_t, msg::RigTruth> truth;
  std::map<std::uint64_t, unsigned> members_of;  // step -> members of its (last) summary
  std::vector<std::string> membership;           // pfc_summary's health texts, in order
  auto truth_reader = neuroservo::testing::observe<msg::RigTruth>(
      node(), "rig", "truth", [&](const msg::RigTruth& t, const dds::SampleMeta&) {
        std::lock_guard lock(mutex);
        truth[t.header().step()] = t;
        changed.notify_all();
      });
  auto summary_reader = neuroservo::testing::observe<msg::PredictionSummary>(
      node(), "pfc_summary", "summary", [&](const msg::PredictionSummary& m, const dds::SampleMeta&) {
        std::lock_guard lock(mutex);
        members_of[m.header().step()] = m.members();
        changed.notify_all();
      });
  const auto& health = neuroservo::loop::Declaration::get().topic("health");
  dds::Reader<msg::Health> health_reader(
      node(), health.name, health.qos, [&](const msg::Health& h, const dds::SampleMeta&) {
        const std::string source = h.header().source().c_str(), text = h.message().c_str();
        if (source.rfind("pfc_summary", 0) != 0 || text.rfind("members: ", 0) != 0) return;
        std::lock_guard lock(mutex);
        membership.push_back(text);
        changed.notify_all();
      });
  int started = 0;
  auto service = [&](const std::string& exe, std::vector<std::string> args) -> Process& {
    std::vector<std::string> argv{bin(exe)};
    argv.insert(argv.end(), args.begin(), args.end());
    return start(argv, exe + std::to_string(started++) + ".log");
  };
  auto member = [&](int m) -> Process& {
    return service("neuroservo-pfc_predict",
                   {"--config", cfg + "pfc_predict.yaml", "--member", std::to_string(m)});
  };
  service("neuroservo-episode-monitor", {"--config", monitor_cfg});
  service("neuroservo-gateway", {"--config", cfg + "gateway.yaml"});
  service("neuroservo-v1", {"--config", cfg + "v1.yaml"});
  service("neuroservo-vh", {"--config", cfg + "vh.yaml"});
  member(0);
  Process& doomed = member(1);
  member(2);
  service("neuroservo-pfc_summary", {"--config", cfg + "pfc_summary.yaml"});
  service("neuroservo-pfc_plan", {"--config", cfg + "pfc_plan.yaml"});
  service("neuroservo-cerebellum", {"--config", cfg + "cerebellum.yaml"});
  std::this_thread::sleep_for(1s);
  service("neuroservo-rig",
          {"--config", cfg + "rig.yaml", "--wait-goal-readers", "4", "--wait-readers", "2"});

  std::unique_lock lock(mutex);
  auto await = [&](const char* what, auto done) {
    if (!changed.wait_for(lock, 120s, done)) {
      lock.unlock();
      stop_all(SIGTERM, 10s);
      FAIL() << "timed out waiting for " << what << "\n" << logs();
    }
  };
  auto said = [&](const std::string& text) {
    return std::find_if(membership.begin(), membership.end(), [&](const std::string& m) {
             return m.rfind(text, 0) == 0;
           }) != membership.end();
  };
  auto summary_with = [&](unsigned n, std::uint64_t after) {
    return std::any_of(members_of.begin(), members_of.end(),
                       [&](const auto& e) { return e.first > after && e.second == n; });
  };
  await("a full round at step 5", [&] { return summary_with(3, 4); });
  doomed.signal(SIGKILL);
  const std::uint64_t killed_at = members_of.rbegin()->first;
  await("liveliness to report the member lost",
        [&] { return said("members: 2 alive of 3 (heard 0, 2; lost 1)"); });
  if (HasFatalFailure()) return;
  const std::uint64_t noticed_at = truth.empty() ? 0 : truth.rbegin()->first;
  await("a summary of the 2 members left", [&] { return summary_with(2, noticed_at); });
  if (HasFatalFailure()) return;
  lock.unlock();
  member(1);  // the member again, as a launch restart (or a new host) would start it
  lock.lock();
  const std::size_t said_before = membership.size();
  await("the member back (3 alive)", [&] {
    return std::any_of(membership.begin() + static_cast<long>(said_before), membership.end(),
                       [](const std::string& m) { return m.rfind("members: 3 alive of 3", 0) == 0; });
  });
  if (HasFatalFailure()) return;
  const std::uint64_t back_at = truth.rbegin()->first;
  await("a full round after the restart", [&] { return summary_with(3, back_at); });
  if (HasFatalFailure()) return;
  // The default scenario reaches its goal in about 103 steps; let it get there.
  const std::uint64_t until = std::max<std::uint64_t>(back_at + 10, 130);
  await("the episode to run on", [&] { return !truth.empty() && truth.rbegin()->first >= until; });
  if (HasFatalFailure()) return;
  lock.unlock();
  stop_all(SIGTERM, 10s);
  const std::string all_logs = logs();
  truth_reader = {};
  summary_reader = {};
  health_reader = {};

  std::lock_guard done(mutex);
  std::cout << "member 1 killed after step " << killed_at << ", lost by liveliness at step "
            << noticed_at << ", back at step " << back_at << "; " << truth.size() << " steps\n";
  double r_min = INFINITY;
  for (const auto& [k, t] : truth) {
    EXPECT_FALSE(t.overlap()) << "collision at step " << k;
    r_min = std::min(r_min, t.r());
  }
  EXPECT_GT(r_min, 0.0);
  ASSERT_GE(truth.size(), 100u);
  double e0 = 0, e1 = 0;
  const auto& first = truth.begin()->second;
  const auto& last = truth.rbegin()->second;
  // Goal from the monitor's point of view is the rig's goal; the rig's truth carries x only, so
  // compare against the last state's progress: converged = the last 10 steps hardly move.
  const auto& tenth_last = std::prev(truth.end(), 10)->second;
  for (int i = 0; i < 8; ++i) {
    e0 = std::max(e0, std::abs(last.x()[i] - first.x()[i]));
    e1 = std::max(e1, std::abs(last.x()[i] - tenth_last.x()[i]));
  }
  EXPECT_LT(e1, 0.05 * e0) << "still moving at the end: " << e1 << " of " << e0 << " px\n"
                           << all_logs;
  EXPECT_NE(all_logs.find("lost 1)"), std::string::npos) << all_logs;
  if (std::getenv("NS_SHOW_LOGS")) std::cout << all_logs;
}

}  // namespace
