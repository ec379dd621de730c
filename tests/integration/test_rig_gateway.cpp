// Multi-process: rig + gateway + scripted driver as separate processes over loopback, on a DDS
// domain of this test's own. Checks frame order, the direction commands move the objects, and
// that killing the driver makes the gateway stop the motion. Each test declares its readers after
// the state their callbacks fill, so they are destroyed (callbacks stopped) before it is.
#include <neuroservo/dds/node.hpp>
#include <neuroservo/io/config.hpp>
#include <neuroservo/loop/declaration.hpp>
#include <neuroservo/msgs/msgs.hpp>
#include <neuroservo/sim/rig_service.hpp>
#include <neuroservo/sim/scenario.hpp>
#include <neuroservo/sim/truth_distance.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <condition_variable>
#include <filesystem>
#include <fstream>
#include <mutex>

#include "../support/declared.hpp"
#include "../support/service_test.hpp"

using neuroservo::testing::bin;
using neuroservo::testing::Process;
namespace dds = neuroservo::dds;
namespace msg = neuroservo::msg;
namespace fs = std::filesystem;
using namespace std::chrono_literals;

namespace {

/// Rig, gateway and driver on this case's own domain (suite base 150).
class RigGatewayTest : public neuroservo::testing::ServiceTest {
 protected:
  RigGatewayTest() : ServiceTest(150, "it") {}
  /// Starts service `exe` with `config`, logging at debug level to dir()/<exe>.log.
  Process& start_service(const std::string& exe, const std::string& config) {
    return start({bin(exe), "--config", config, "--log-level", "debug"}, exe + ".log");
  }
};

constexpr const char* kRigLockstep = R"(mode: lockstep
period_s: 0.05
seed: 3
command_timeout_s: 0.3
rig:
  cameras: [{downscale: 8}, {downscale: 8}]
)";

}  // namespace

TEST_F(RigGatewayTest, LockstepFramesInOrderAndCommandsMoveObjectsTheRightWay) {
  std::mutex m;
  std::vector<std::uint64_t> frame_steps;
  std::vector<std::pair<std::uint32_t, std::uint32_t>> sizes;
  std::map<std::uint64_t, msg::RigTruth> truth;
  auto frames_reader = neuroservo::testing::observe<msg::CameraPair>(
      node(), "rig", "frames", [&](const msg::CameraPair& f, const dds::SampleMeta&) {
        std::lock_guard l(m);
        frame_steps.push_back(f.header().step());
        sizes.emplace_back(f.camera1().width(), f.camera1().height());
        EXPECT_EQ(f.camera1().data().size(), std::size_t(f.camera1().width()) * f.camera1().height());
        EXPECT_EQ(f.camera2().camera(), 2u);
      });
  auto truth_reader = neuroservo::testing::observe<msg::RigTruth>(
      node(), "rig", "truth", [&](const msg::RigTruth& t, const dds::SampleMeta&) {
        std::lock_guard l(m);
        truth.emplace(t.header().step(), t);
      });

  start_service("neuroservo-rig", write("rig.yaml", kRigLockstep));
  start_service("neuroservo-gateway",
        write("gw.yaml", "deadline_s: 1.0\ninputs: [{name: pfc, topic: pfc/torque}]\n"));
  // The observer must see every step: wait until it is matched with the rig before driving.
  ASSERT_TRUE(truth_reader.wait_for_matched(1, 20s)) << logs();
  ASSERT_TRUE(frames_reader.wait_for_matched(1, 20s)) << logs();
  auto& driver = start_service("neuroservo-driver",
                       write("drv.yaml",
                             "segments:\n"
                             "  - {steps: 30, tau: [200, 0, 0,  0, 0, 0,  0, 0, 0, 0]}\n"
                             "  - {steps: 30, tau: [0, 0, 0,  0, -150, 0,  0, 0, 0, 0]}\n"));
  auto rc = driver.wait(60s);
  ASSERT_TRUE(rc) << "driver did not finish\n" << logs();
  ASSERT_EQ(driver.exit_code(), 0) << logs();
  std::this_thread::sleep_for(300ms);

  std::lock_guard l(m);
  // Frames arrive in order: steps never go back (a re-published step may repeat). This observer
  // is outside the loop (the rig does not wait for it), so on a loaded machine its keep-last
  // history may drop some; most must arrive.
  ASSERT_GT(frame_steps.size(), 45u) << logs();
  for (std::size_t i = 1; i < frame_steps.size(); ++i) {
    EXPECT_GE(frame_steps[i], frame_steps[i - 1])
        << "frame " << i << ": step " << frame_steps[i - 1] << " then " << frame_steps[i];
  }
  EXPECT_EQ(sizes.front().first, 306u);  // 2448 / 8
  // The driver synchronises on the first truth it sees; find its first step.
  ASSERT_FALSE(truth.empty());
  auto p = [](const msg::ObjectPose& o) { return std::array<double, 3>{o.p()[0], o.p()[1], o.p()[2]}; };
  // Take the steps where drive was applied and check each segment's effect.
  double dax = 0, day = 0, dbx = 0, dby = 0;
  int seg1 = 0, seg2 = 0;
  for (auto it = std::next(truth.begin()); it != truth.end(); ++it) {
    const auto& prev = std::prev(it)->second;
    const auto& cur = it->second;
    if (cur.header().step() != prev.header().step() + 1) continue;
    const double drive_ax = cur.drive()[0], drive_by = cur.drive()[4];
    const auto a0 = p(prev.a()), a1 = p(cur.a()), b0 = p(prev.b()), b1 = p(cur.b());
    if (drive_ax > 0) {
      ++seg1;
      dax += a1[0] - a0[0];
      dby += b1[1] - b0[1];
      EXPECT_DOUBLE_EQ(a1[1], a0[1]);
      EXPECT_DOUBLE_EQ(a1[2], a0[2]);
    }
    if (drive_by < 0) {
      ++seg2;
      dbx += b1[0] - b0[0];
      day += a1[1] - a0[1];
      EXPECT_LT(b1[1], b0[1] + 1e-9);  // b moves -y
    }
  }
  EXPECT_EQ(seg1, 30);
  EXPECT_EQ(seg2, 30);
  EXPECT_GT(dax, 200.0 * 30 * 0.05 * 0.8);  // a moved +x by most of 300 µm (lag)
  EXPECT_NEAR(dby, 0.0, 1e-9);                // b did not move during a's segment
  EXPECT_NEAR(dbx, 0.0, 1e-9);
  EXPECT_NEAR(day, 0.0, 1.0);                 // a only coasts out its lag in y: none
}

TEST_F(RigGatewayTest, KillingTheDriverMakesTheGatewayStopTheMotion) {
  constexpr double kPeriod = 0.1, kDeadline = 0.15;
  std::mutex m;
  std::vector<std::pair<std::int64_t, msg::Command>> commands;  // receive time, command
  std::vector<msg::RigTruth> truth;
  auto command_reader = neuroservo::testing::observe<msg::Command>(
      node(), "gateway", "command", [&](const msg::Command& c, const dds::SampleMeta& meta) {
        std::lock_guard l(m);
        commands.emplace_back(meta.receive_stamp_ns, c);
      });
  auto truth_reader = neuroservo::testing::observe<msg::RigTruth>(
      node(), "rig", "truth", [&](const msg::RigTruth& t, const dds::SampleMeta&) {
        std::lock_guard l(m);
        truth.push_back(t);
      });
  start_service("neuroservo-rig", write("rig.yaml", "mode: realtime\nperiod_s: 0.1\nframes: false\n"));
  start_service("neuroservo-gateway", write("gw.yaml", "deadline_s: 0.15\ninputs: [{name: pfc, topic: pfc/torque}]\n"));
  ASSERT_TRUE(truth_reader.wait_for_matched(1, 20s)) << logs();
  ASSERT_TRUE(command_reader.wait_for_matched(1, 20s)) << logs();
  auto& driver = start_service("neuroservo-driver",
                       write("drv.yaml", "segments: [{steps: 100000, tau: [300, 0, 0, 0, 0, 0, 0, 0, 0, 0]}]\n"));
  // Let it drive for a while: until the gateway itself has commanded 10 drive steps. (Not the
  // driver's torques as this observer sees them: on a loaded host either reader may match the
  // driver well after the other, and a gateway that never drove is never armed.) Every time below
  // is this observer's receive time of the gateway's commands.
  const auto drives = [&] {
    return std::count_if(commands.begin(), commands.end(), [](const auto& tc) {
      return tc.second.mode() == msg::COMMAND_DRIVE;
    });
  };
  for (int i = 0; i < 1000; ++i) {
    {
      std::lock_guard l(m);
      if (drives() >= 10) break;
    }
    std::this_thread::sleep_for(20ms);
  }
  {
    std::lock_guard l(m);
    ASSERT_GE(drives(), 10) << logs();
  }
  driver.signal(SIGKILL);
  ASSERT_TRUE(driver.wait(5s));
  std::this_thread::sleep_for(1500ms);

  std::lock_guard l(m);
  // The last drive command (the gateway's answer to the driver's last input), and the first
  // safe stop after it.
  std::int64_t last_drive = 0;
  for (const auto& [t, c] : commands)
    if (c.mode() == msg::COMMAND_DRIVE) last_drive = t;
  std::optional<std::int64_t> stop_time;
  for (const auto& [t, c] : commands) {
    if (c.mode() == msg::COMMAND_SAFE_STOP && t >= last_drive) {
      stop_time = t;
      for (double v : c.tau()) EXPECT_EQ(v, 0.0);
      break;
    }
  }
  ASSERT_TRUE(stop_time) << "no safe stop after the driver died\n" << logs();
  const double gap = (*stop_time - last_drive) * 1e-9;
  EXPECT_GT(gap, kDeadline * 0.9);             // not before the deadline
  EXPECT_LT(gap, kDeadline + kPeriod / 2);     // and at once after it
  // The rig applied the stale drive for at most one more control period after the safe stop
  // was issued, then zero; object a came to rest.
  std::size_t first_zero = truth.size();
  for (std::size_t i = 0; i < truth.size(); ++i) {
    if (truth[i].header().stamp_ns() > *stop_time && truth[i].drive()[0] == 0.0) {
      first_zero = i;
      break;
    }
  }
  ASSERT_LT(first_zero, truth.size()) << logs();
  ASSERT_GT(first_zero, 0u) << truth.size() << " truths, first at " << (truth.front().header().stamp_ns() - *stop_time) * 1e-9 << " s after the stop; commands " << commands.size() << "\n" << logs();
  EXPECT_LE(truth[first_zero].header().stamp_ns() - *stop_time, static_cast<std::int64_t>(kPeriod * 1.5e9));
  for (std::size_t i = first_zero; i < truth.size(); ++i) EXPECT_EQ(truth[i].drive()[0], 0.0);
  const auto& last = truth.back();
  const auto& before = truth[truth.size() - 2];
  EXPECT_NEAR(last.a().p()[0], before.a().p()[0], 1.0);  // at rest (lag decayed)
  // The gateway said why on the health topic / in its log.
  EXPECT_NE(logs().find("missed its deadline"), std::string::npos);
}

// --episodes (the soak's loop, bench/soak): when an episode ends (here after the rules' max_steps,
// with no command at all) the rig places the objects at the next seeded episode's start and
// publishes its goal; after the asked number of episodes it stops.
TEST_F(RigGatewayTest, EpisodesInARowStartTheNextSeededEpisode) {
  constexpr const char* kRig = R"(mode: realtime
period_s: 0.05
seed: 3
frames: false
command_timeout_s: 0.3
rig:
  cameras: [{downscale: 4}, {downscale: 4}]  # the teacher's (the sampler's image margin is in px)
scenario:
  seed: 1
  episode: 0
)";
  // The episodes the rig must play: the first two of the seeded sequence.
  auto cfg_reader = neuroservo::io::ConfigReader::from_string(kRig);
  const auto cfg = neuroservo::sim::load_rig_service_config(cfg_reader);
  neuroservo::sim::ScenarioSampler sampler(cfg.rig, *cfg.scenario);
  sampler.set_closest_distance(neuroservo::sim::certified_closest_distance());
  const auto sc0 = sampler.sample(), sc1 = sampler.sample();
  ASSERT_GT((sc0.start[0].position_um - sc1.start[0].position_um).norm(), 1.0);

  std::mutex m;
  std::vector<msg::Goal> goals;
  std::vector<msg::RigTruth> truth;
  auto goal_reader = neuroservo::testing::observe<msg::Goal>(
      node(), "rig", "goal", [&](const msg::Goal& g, const dds::SampleMeta&) {
        std::lock_guard l(m);
        goals.push_back(g);
      });
  auto truth_reader = neuroservo::testing::observe<msg::RigTruth>(
      node(), "rig", "truth", [&](const msg::RigTruth& t, const dds::SampleMeta&) {
        std::lock_guard l(m);
        truth.push_back(t);
      });
  // Episode 0 is steps 0-5 (ended after max_steps 5), episode 1 starts at step 6 and ends at 11.
  auto& rig = start({bin("neuroservo-rig"), "--config", write("rig.yaml", kRig), "--episodes", "2",
                     "--episode-rules", write("rules.yaml", "max_steps: 5\n"),
                     "--wait-goal-readers", "1", "--wait-readers", "1"},
                    "rig.log");
  ASSERT_TRUE(rig.wait(60s)) << "the rig did not stop after 2 episodes\n" << logs();
  ASSERT_EQ(rig.exit_code(), 0) << logs();
  EXPECT_NE(rig.output().find("episode 0 ended at step 5: goal NOT reached, 5 steps"),
            std::string::npos) << rig.output();
  EXPECT_NE(rig.output().find("episode 1 ended at step 11: goal NOT reached, 5 steps"),
            std::string::npos) << rig.output();
  EXPECT_NE(rig.output().find("episodes: 2 ended, 0 goals reached"), std::string::npos)
      << rig.output();

  std::lock_guard l(m);
  ASSERT_FALSE(goals.empty());
  EXPECT_EQ(goals.back().header().step(), 6u) << "the second episode's goal, from its first step";
  if (goals.size() >= 2) {
    double d = 0;
    for (int i = 0; i < 12; ++i)
      if (std::isfinite(goals.front().x_d()[i]) && std::isfinite(goals.back().x_d()[i]))
        d = std::max(d, std::abs(goals.front().x_d()[i] - goals.back().x_d()[i]));
    EXPECT_GT(d, 1.0) << "the second goal is the first one again";
  }
  // No drive: each episode's objects stay where it started them.
  int seen0 = 0, seen1 = 0;
  for (const auto& t : truth) {
    const auto& sc = t.header().step() < 6 ? sc0 : sc1;
    (t.header().step() < 6 ? seen0 : seen1)++;
    for (int i = 0; i < 3; ++i) {
      EXPECT_NEAR(t.a().p()[i], sc.start[0].position_um[i], 1e-6) << "step " << t.header().step();
      EXPECT_NEAR(t.b().p()[i], sc.start[1].position_um[i], 1e-6) << "step " << t.header().step();
    }
  }
  EXPECT_GT(seen0, 0);
  EXPECT_GT(seen1, 0);
  EXPECT_LE(truth.back().header().step(), 11u);
}

// The real-time staleness bound (sim/realtime_commands.hpp) in the rig process: the test plays
// the gateway. A drive for the step the rig just published is applied; a drive computed for a
// step more than max_command_age periods back is refused, the stages halt where they are (no
// coasting), the rig says so on the health topic and counts it. Waits on events (truth, health),
// not on times; the bound is wide (40 periods = 2 s) so a loaded host's delivery delay does not
// make the fresh command stale.
TEST_F(RigGatewayTest, RealtimeRigRefusesACommandOlderThanTheBoundAndHalts) {
  constexpr const char* kRig = R"(mode: realtime
period_s: 0.05
seed: 3
frames: false
command_timeout_s: 30
max_command_age: 40
rig:
  cameras: [{downscale: 8}, {downscale: 8}]
)";
  std::mutex m;
  std::condition_variable changed;
  std::vector<msg::RigTruth> truth;
  std::vector<std::string> warnings;
  auto truth_reader = neuroservo::testing::observe<msg::RigTruth>(
      node(), "rig", "truth", [&](const msg::RigTruth& t, const dds::SampleMeta&) {
        std::lock_guard l(m);
        truth.push_back(t);
        changed.notify_all();
      });
  const auto& health = neuroservo::loop::Declaration::get().topic("health");
  dds::Reader<msg::Health> health_reader(
      node(), health.name, health.qos, [&](const msg::Health& h, const dds::SampleMeta&) {
        if (std::string(h.header().source().c_str()) != "rig" || h.level() != msg::HEALTH_WARN)
          return;
        std::lock_guard l(m);
        warnings.emplace_back(h.message().c_str());
        changed.notify_all();
      });
  auto command = neuroservo::testing::stand_in<msg::Command>(node(), "rig", "command");
  auto& rig = start_service("neuroservo-rig", write("rig.yaml", kRig));
  ASSERT_TRUE(command.wait_for_matched(1, 30s)) << logs();
  ASSERT_TRUE(health_reader.wait_for_matched(1, 30s)) << logs();
  auto drive_of = [](std::uint64_t step, double tau_ax) {
    msg::Command c;
    c.header(msg::make_header(step, "gateway"));
    c.mode(msg::COMMAND_DRIVE);
    c.tau()[0] = tau_ax;
    return c;
  };
  std::unique_lock l(m);
  // Past step 45, so step 0 is older than the bound.
  ASSERT_TRUE(changed.wait_for(l, 60s, [&] { return !truth.empty() && truth.back().header().step() > 45; }))
      << logs();
  // A fresh drive (the step just seen) is applied.
  ASSERT_TRUE(command.write(drive_of(truth.back().header().step(), 300)));
  ASSERT_TRUE(changed.wait_for(l, 30s, [&] { return truth.back().drive()[0] == 300.0; }))
      << "a fresh command was not applied\n" << logs();
  // A drive computed for step 0 (> 45 periods old) is refused: the rig halts, warns, and never
  // applies it.
  const std::size_t before = truth.size();
  ASSERT_TRUE(command.write(drive_of(0, 500)));
  ASSERT_TRUE(changed.wait_for(l, 30s, [&] {
    return std::any_of(warnings.begin(), warnings.end(),
                       [](const std::string& w) { return w.find("stale commands") != std::string::npos; });
  })) << "no stale-command warning\n" << logs();
  const std::uint64_t warned_at = truth.back().header().step();
  ASSERT_TRUE(changed.wait_for(l, 30s, [&] { return truth.back().header().step() >= warned_at + 5; }))
      << logs();
  std::size_t first_zero = truth.size();
  for (std::size_t i = before; i < truth.size(); ++i) {
    EXPECT_NE(truth[i].drive()[0], 500.0) << "the stale drive was applied at step "
                                          << truth[i].header().step();
    if (first_zero == truth.size() && truth[i].drive()[0] == 0.0) first_zero = i;
  }
  ASSERT_LT(first_zero, truth.size()) << logs();
  // Halted, not coasting: object a is where the halt left it from the first zero-drive step on.
  for (std::size_t i = first_zero; i < truth.size(); ++i) {
    EXPECT_EQ(truth[i].drive()[0], 0.0) << "step " << truth[i].header().step();
    EXPECT_EQ(truth[i].a().p()[0], truth[first_zero].a().p()[0]) << "step " << truth[i].header().step();
  }
  l.unlock();
  rig.signal(SIGINT);
  ASSERT_TRUE(rig.wait(30s)) << logs();
  EXPECT_EQ(rig.exit_code(), 0) << logs();
  EXPECT_NE(rig.output().find("1 stale commands refused"), std::string::npos) << rig.output();
  EXPECT_NE(rig.output().find("drive command ages on arrival"), std::string::npos) << rig.output();
}
