// Several hosts on one machine (issue 14): the teacher loop placed by deploy/hosts/ over network
// namespaces (scripts/hosts), every service in its host's namespace, participant `lan` (UDPv4
// only). Each positive case has its negative: with the links cut, or without multicast for SIMPLE
// discovery, the episode never starts, which shows the traffic crossed the (virtual) network and
// not the shared memory the namespaces share. The discovery-server cases need no cut twin of their
// own for that: `lan` and `lan_client` have no shared-memory transport at all (UDPv4 only), and
// with multicast off the server's UDP is their only way to discovery. Label `hosts` (needs root);
// skipped, saying so, only without it. Domains: suite base 60 (60-65).
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <csignal>
#include <fstream>
#include <sstream>

#include "../support/hosts.hpp"
#include "../support/monitor_summary.hpp"

using neuroservo::testing::Process;
using neuroservo::testing::source;
using namespace std::chrono_literals;

namespace {

class Hosts : public neuroservo::testing::HostsTest {
 protected:
  Hosts() : HostsTest(60, "hosts") {}

  /// The episode monitor's summary line of the last launch (null when it printed none).
  nlohmann::json summary(const std::string& logs = "logs") const {
    return neuroservo::testing::monitor_summary(log("episode_monitor", logs));
  }

  /// Runs `file` to its end (the monitor's exit) and checks the goal was reached without collision.
  void expect_goal(const std::string& file) {
    Process& launcher = launch(file);
    const auto status = launcher.wait(240s);
    ASSERT_TRUE(status.has_value()) << "the launch did not end\n" << log("rig");
    const auto s = summary();
    ASSERT_FALSE(s.is_null()) << log("episode_monitor") << log("rig");
    EXPECT_EQ(launcher.exit_code(), 0) << launcher.output();
    EXPECT_TRUE(neuroservo::testing::reached_goal_without_collision(s));
    EXPECT_GT(s["steps"].get<int>(), 20) << s.dump();
  }

  /// Runs `file` with the hosts unable to find each other: the rig (h1) waits for its goal
  /// readers on the other hosts, so no step is taken. Proving "never" needs a bound: 20 s, twice
  /// what the linked three-host episode takes from start to goal on this 2-core machine (9 s).
  void expect_no_episode(const std::string& file) {
    Process& launcher = launch(file);
    ASSERT_TRUE(wait_for_log(launcher, "rig", "task/goal readers", 60s)) << launcher.output();
    const auto ended = launcher.wait(20s);
    EXPECT_FALSE(ended.has_value()) << "the launch ended though the hosts cannot reach each other\n"
                                    << launcher.output();
    launcher.signal(SIGINT);
    ASSERT_TRUE(launcher.wait(30s).has_value()) << launcher.output();
    // Every service stopped when asked, the rig too while it waited for its readers.
    EXPECT_EQ(launcher.exit_code(), 0) << launcher.output();
    EXPECT_NE(log("rig").find("stopped before step 0"), std::string::npos) << log("rig");
    const auto s = summary();  // the monitor prints it when stopped, too
    ASSERT_FALSE(s.is_null()) << log("episode_monitor");
    EXPECT_EQ(s["steps"].get<int>(), 0) << s.dump();
    EXPECT_FALSE(s["goal_reached"].get<bool>()) << s.dump();
  }
};

TEST_F(Hosts, ThreeHostsReachTheGoal) {
  hosts("up 3");
  expect_goal(source("deploy/hosts/three_hosts.yaml"));
  // Frames between hosts in lockstep, none lost: v1 (h2) answered every step the rig (h1) took,
  // each after its frame pair arrived over UDP (a lost pair would stall the step until the rig
  // re-published it, and v1 counts a re-published step once).
  const std::string v1 = log("v1"), key = "answered ";
  const auto at = v1.find(key);
  ASSERT_NE(at, std::string::npos) << v1;
  EXPECT_GE(std::stoi(v1.substr(at + key.size())), summary()["steps"].get<int>()) << v1;
}

TEST_F(Hosts, EachHostRunsTheSameFileWithItsOwnHost) {
  // As on three machines: one launcher per host, each inside its namespace with --host. h3 holds
  // the main service (the episode monitor): its launch ends at the goal; h1 and h2 have none and
  // run until stopped.
  hosts("up 3");
  const std::string file = source("deploy/hosts/three_hosts.yaml");
  Process& h1 = launch_on("h1", file);
  Process& h2 = launch_on("h2", file);
  Process& h3 = launch_on("h3", file);
  const auto status = h3.wait(240s);
  ASSERT_TRUE(status.has_value()) << h3.output() << log("rig", "logs-h1");
  EXPECT_EQ(h3.exit_code(), 0) << h3.output();
  const auto s = summary("logs-h3");
  ASSERT_FALSE(s.is_null()) << h3.output();
  EXPECT_TRUE(s["goal_reached"].get<bool>()) << s.dump();
  EXPECT_EQ(s["collisions"].get<int>(), 0) << s.dump();
  // Only each host's own services ran there.
  EXPECT_NE(h1.output().find("starting 2 services"), std::string::npos) << h1.output();
  EXPECT_NE(h2.output().find("starting 2 services"), std::string::npos) << h2.output();
  EXPECT_NE(h3.output().find("starting 7 services"), std::string::npos) << h3.output();
  EXPECT_TRUE(h1.running()) << h1.output();  // no main service: runs until stopped
  EXPECT_TRUE(h2.running()) << h2.output();
  for (Process* p : {&h1, &h2}) {
    p->signal(SIGTERM);
    ASSERT_TRUE(p->wait(30s).has_value()) << p->output();
    EXPECT_EQ(p->exit_code(), 0) << p->output();
  }
}

TEST_F(Hosts, ThreeHostsWithTheLinksCutNeverStartTheEpisode) {
  hosts("up 3");
  hosts("cut");
  expect_no_episode(source("deploy/hosts/three_hosts.yaml"));
}

TEST_F(Hosts, WithoutMulticastSimpleDiscoveryFindsNoOtherHost) {
  hosts("up 3");
  hosts("multicast off");
  expect_no_episode(source("deploy/hosts/three_hosts.yaml"));
}

TEST_F(Hosts, ADiscoveryServerThroughRosDiscoveryServerCarriesTheLoopWithoutMulticast) {
  hosts("up 3");
  hosts("multicast off");
  expect_goal(source("deploy/hosts/discovery.yaml"));
  EXPECT_NE(log("discovery_server").find("Server is running"), std::string::npos)
      << log("discovery_server");
}

TEST_F(Hosts, ADiscoveryServerThroughTheClientProfileCarriesTheLoopWithoutMulticast) {
  // discovery.yaml with participant lan_client (the server's address in the XML profile) instead
  // of lan + ROS_DISCOVERY_SERVER.
  std::ifstream in(source("deploy/hosts/discovery.yaml"));
  std::string text((std::istreambuf_iterator<char>(in)), {});
  auto replace = [&](const std::string& from, const std::string& to) {
    const auto at = text.find(from);
    ASSERT_NE(at, std::string::npos) << from;
    text.replace(at, from.size(), to);
  };
  replace("participant: lan\n", "participant: lan_client\n");
  replace("env:\n  ROS_DISCOVERY_SERVER: \"10.231.0.1:11811\"\n", "");
  for (std::size_t at; (at = text.find("${LAUNCH_DIR}")) != std::string::npos;)
    text.replace(at, 13, source("deploy/hosts"));
  hosts("up 3");
  hosts("multicast off");
  expect_goal(write("discovery_client.yaml", text));
}

}  // namespace
