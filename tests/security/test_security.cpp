// DDS Security (issue 14, deliverable 6): the credentials of deploy/security/make-credentials,
// made afresh for every case, and what they must stop. The test's own observer node (ServiceTest)
// is a plain participant: it plays the attacker without credentials. Secure test nodes use the
// credentials of the service they stand in for.
#include <neuroservo/dds/node.hpp>
#include <neuroservo/loop/declaration.hpp>
#include <neuroservo/msgs/convert.hpp>
#include <neuroservo/msgs/msgs.hpp>

#include <gtest/gtest.h>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <sstream>
#include <thread>
#include <vector>

#include "../support/declared.hpp"
#include "../support/monitor_summary.hpp"
#include "../support/service_test.hpp"

using neuroservo::testing::bin;
using neuroservo::testing::observe;
using neuroservo::testing::Process;
using neuroservo::testing::source;
using neuroservo::testing::stand_in;
namespace dds = neuroservo::dds;
namespace msg = neuroservo::msg;
namespace fs = std::filesystem;
using namespace std::chrono_literals;

namespace {

[[maybe_unused]] std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// Suite base 40, and 47 for the secure-loop case built alone as test_security_loop
/// (NEUROSERVO_SECURITY_LOOP; tests/README.md; bench/dds/run.sh draws domains from 200-229).
#ifndef NEUROSERVO_SECURITY_LOOP
#define NEUROSERVO_SECURITY_LOOP 0
#endif
class Security : public neuroservo::testing::ServiceTest {
 protected:
  Security() : ServiceTest(NEUROSERVO_SECURITY_LOOP ? 47 : 40, "security") {}
  void SetUp() override {
    ServiceTest::SetUp();
    creds_ = dir() / "creds";
    Process make({"/bin/bash", source("deploy/security/make-credentials"), "--neuroservo",
                  bin("neuroservo"), "--launch", source("deploy/local.yaml"), creds_.string()},
                 {}, (dir() / "make-credentials.log").string());
    const auto st = make.wait(120s);
    ASSERT_TRUE(st.has_value()) << "make-credentials did not end";
    ASSERT_EQ(make.exit_code(), 0) << make.output();
  }
  /// The credentials of launch service `name`.
  std::string creds(const std::string& name) const { return (creds_ / name).string(); }
  /// A copy of `name`'s credentials under dir()/`copy`, to alter.
  fs::path copy_creds(const std::string& name, const std::string& copy) const {
    const fs::path to = dir() / copy;
    fs::copy(creds_ / name, to, fs::copy_options::recursive);
    return to;
  }
  /// Signs `xml` into `p7s` with the CA, as make-credentials does.
  void sign(const fs::path& xml, const fs::path& p7s) const {
    const std::string cmd = "openssl smime -sign -in '" + xml.string() + "' -text -out '" +
                            p7s.string() + "' -signer '" + (creds_ / "ca/ca.pem").string() +
                            "' -inkey '" + (creds_ / "ca/ca.key").string() + "' 2>&1";
    ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  }
  /// A secure participant of this case's domain with `service`'s credentials.
  std::unique_ptr<dds::Node> secure_node(const std::string& service) const {
    return std::make_unique<dds::Node>("test-" + service, domain(),
                                       dds::NodeOptions{"", "loopback", creds(service)});
  }
  /// A gateway driven by pfc/torque alone, with a deadline far beyond the test, so every command
  /// it sends answers a torque it took (no safe stops from its watchdog).
  std::string gateway_config() const {
    return write("gateway.yaml",
                 "axis_max: [1000, 1000, 1000, 1000, 1000, 1000, 0.5, 0.5, 0.5, 0.5]\n"
                 "deadline_s: 600\ninputs: [{name: pfc, topic: pfc/torque}]\n");
  }

  fs::path creds_;
};

/// What the attacker got: samples and matches on the topics it tried.
struct Loot {
  std::atomic<int> samples{0};
};

msg::Torque drive_torque(std::uint64_t step, const std::string& source, double axis0) {
  msg::Torque t;
  t.header(msg::make_header(step, source));
  neuroservo::task::Drive tau = neuroservo::task::Drive::zero();
  tau[0] = axis0;
  msg::put_drive(tau, t.tau());
  t.active(true);
  return t;
}

#if NEUROSERVO_SECURITY_LOOP
// Built alone (test_security_loop, label security-slow): under load, 5 of 15 secure episodes of
// bench_secure_loop and one run of this case stalled at start (a task/goal reader never matched
// the rig; docs/security.md), so it stays out of the quick suite until that is understood.
TEST_F(Security, TheSecureLoopReachesItsGoalWhileAParticipantWithoutCredentialsGetsNothing) {
  // The attacker (the plain observer) listens to the loop's state and pushes its own torques and
  // commands all along the episode (on other topics than those it reads, so that its own writers
  // cannot match its readers).
  Loot loot;
  auto count = [&](const auto&, const dds::SampleMeta&) { ++loot.samples; };
  auto truth = observe<msg::RigTruth>(node(), "rig", "truth", count);
  auto goal = observe<msg::Goal>(node(), "rig", "goal", count);
  auto state = observe<msg::ObjectState>(node(), "v1", "state", count);
  auto distance = observe<msg::Distance>(node(), "vh", "distance", count);
  auto torque = stand_in<msg::Torque>(node(), "gateway", "plan");
  auto fake_command = stand_in<msg::Command>(node(), "rig", "command");
  std::atomic<bool> stop{false};
  std::thread attack([&] {
    for (std::uint64_t k = 0; !stop; k = (k + 1) % 1000) {
      torque.write(drive_torque(k, "attacker", 1000.0));
      msg::Command c;
      c.header(msg::make_header(k, "attacker"));
      c.mode(msg::COMMAND_DRIVE);
      c.tau()[0] = 1000.0;
      fake_command.write(c);
      std::this_thread::sleep_for(10ms);
    }
  });
  // The teacher loop: the demo's services and topics, on CI in a fraction of its time.
  Process& launch = start({bin("neuroservo"), "launch", source("deploy/teacher.yaml"), "--domain",
                           std::to_string(domain()), "--log-dir", (dir() / "logs").string(),
                           "--secure", creds_.string()},
                          "launch.log");
  const auto status = launch.wait(240s);
  stop = true;
  attack.join();
  const std::string out = launch.output();
  ASSERT_TRUE(status.has_value()) << "the secure loop did not end\n" << out;
  EXPECT_EQ(launch.exit_code(), 0) << out;
  // The monitor's summary: goal reached, no collision (the attacker's drive did not reach the rig).
  EXPECT_TRUE(neuroservo::testing::reached_goal_without_collision(
      neuroservo::testing::monitor_summary(out)))
      << out;
  EXPECT_NE(out.find("DDS Security " + creds("gateway")), std::string::npos)
      << "the services did not run secure\n" << out;
  EXPECT_EQ(loot.samples.load(), 0);
  EXPECT_EQ(truth.matched() + goal.matched() + state.matched() + distance.matched(), 0);
  EXPECT_EQ(torque.matched() + fake_command.matched(), 0);
}

#else

TEST_F(Security, AParticipantWithoutCredentialsCannotMakeTheGatewayMove) {
  // The test plays the rig (its credentials: it reads gateway/command, writes task/goal) and
  // pfc_plan (its credentials: it writes pfc/torque); the plain observer is the attacker.
  auto rig = secure_node("rig");
  auto plan = secure_node("pfc_plan");
  std::mutex mutex;
  std::vector<msg::Command> commands;
  auto commands_reader = observe<msg::Command>(*rig, "gateway", "command",
                                               [&](const msg::Command& c, const dds::SampleMeta&) {
                                                 std::lock_guard lock(mutex);
                                                 commands.push_back(c);
                                               });
  auto goal = stand_in<msg::Goal>(*rig, "gateway", "goal");
  goal.write(msg::to_goal(neuroservo::task::StateX::Zero(), neuroservo::task::TaskParams{},
                          msg::make_header(0, "test")));
  auto torque = stand_in<msg::Torque>(*plan, "gateway", "plan");
  auto attacker_torque = stand_in<msg::Torque>(node(), "gateway", "plan");
  auto attacker_command = stand_in<msg::Command>(node(), "rig", "command");
  std::atomic<bool> stop{false};
  std::thread attack([&] {
    for (std::uint64_t k = 0; !stop; k = (k + 1) % 1000) {
      attacker_torque.write(drive_torque(k, "attacker", 1000.0));
      msg::Command c;
      c.header(msg::make_header(k, "attacker"));
      c.mode(msg::COMMAND_DRIVE);
      c.tau()[0] = 1000.0;
      attacker_command.write(c);
      std::this_thread::sleep_for(5ms);
    }
  });
  auto& gw = start({bin("neuroservo-gateway"), "--config", gateway_config(), "--dds-security",
                    creds("gateway")},
                   "gateway.log");
  // The legitimate path is up once the gateway holds the goal and both of its ends match.
  const bool up = goal.wait_for_matched(1, 60s) && goal.wait_for_acknowledgments(60s) &&
                  torque.wait_for_matched(1, 60s) && commands_reader.wait_for_matched(1, 60s);
  // One legitimate step, after the attacker pushed torques for as long as discovery took.
  constexpr std::uint64_t kStep = 5000;
  bool answered = false;
  const auto end = std::chrono::steady_clock::now() + 60s;
  while (up && !answered && std::chrono::steady_clock::now() < end) {
    torque.write(drive_torque(kStep, "pfc_plan", 10.0));
    std::this_thread::sleep_for(20ms);
    std::lock_guard lock(mutex);
    for (const auto& c : commands) answered |= c.header().step() == kStep;
  }
  stop = true;
  attack.join();
  ASSERT_TRUE(up) << logs();
  ASSERT_TRUE(answered) << "the gateway did not answer the legitimate torque\n" << logs();
  EXPECT_TRUE(gw.running()) << logs();
  commands_reader = {};
  std::lock_guard lock(mutex);
  for (const auto& c : commands) {
    EXPECT_EQ(c.header().source(), "gateway");
    EXPECT_EQ(c.header().step(), kStep) << "a command for a step only the attacker drove";
    EXPECT_EQ(c.tau()[0], 10.0) << "the attacker's drive reached the command";
  }
  EXPECT_EQ(attacker_torque.matched(), 0);
  EXPECT_EQ(attacker_command.matched(), 0);
}

TEST_F(Security, AServiceWhosePermissionsLackGatewayCommandCannotPublishIt) {
  const fs::path d = copy_creds("gateway", "gateway-no-command");
  std::string xml = slurp(d / "permissions.xml");
  const std::string line = "          <topic>rt/gateway/command</topic>\n";
  ASSERT_NE(xml.find(line), std::string::npos) << xml;
  xml.erase(xml.find(line), line.size());
  std::ofstream(d / "permissions.xml") << xml;
  sign(d / "permissions.xml", d / "permissions.p7s");
  auto& gw = start({bin("neuroservo-gateway"), "--config", gateway_config(), "--dds-security",
                    d.string()},
                   "gateway.log");
  ASSERT_TRUE(gw.wait(60s).has_value()) << gw.output();
  EXPECT_EQ(gw.exit_code(), 1) << gw.output();
  EXPECT_NE(gw.output().find("cannot create writer on gateway/command: the permissions of " +
                             d.string() + " may not allow publish on rt/gateway/command"),
            std::string::npos)
      << gw.output();
  EXPECT_NE(gw.output().find("rt/gateway/command topic not found in allow rule"),
            std::string::npos)
      << gw.output();
}

TEST_F(Security, ATamperedPermissionsFileStopsTheServiceAtStart) {
  // Widen the gateway's own subscriptions inside the signed text, as an intruder would.
  const fs::path d = copy_creds("gateway", "gateway-tampered");
  std::string p7s = slurp(d / "permissions.p7s");
  const std::string from = "<topic>rt/task/goal</topic>";
  ASSERT_NE(p7s.find(from), std::string::npos);
  p7s.replace(p7s.find(from), from.size(), "<topic>rt/*</topic>");
  std::ofstream(d / "permissions.p7s") << p7s;
  auto& gw = start({bin("neuroservo-gateway"), "--config", gateway_config(), "--dds-security",
                    d.string()},
                   "gateway.log");
  ASSERT_TRUE(gw.wait(60s).has_value()) << gw.output();
  EXPECT_EQ(gw.exit_code(), 1) << gw.output();
  EXPECT_NE(gw.output().find("cannot create secure DDS participant 'gateway': Fast DDS refused "
                             "the credentials in " + d.string() +
                             ": permissions.p7s does not verify against permissions_ca.pem: it "
                             "was edited after signing"),
            std::string::npos)
      << gw.output();
}

TEST_F(Security, APermissionsSubjectThatIsNotTheCertificatesDnIsNamed) {
  // The subject in the certificate's own attribute order (not RFC 2253's reverse) is refused by
  // Fast DDS 2.9.1 without a log line; the error says what differs.
  const fs::path d = copy_creds("gateway", "gateway-subject");
  std::string xml = slurp(d / "permissions.xml");
  const std::string from = "<subject_name>CN=gateway,O=NeuroServo</subject_name>";
  ASSERT_NE(xml.find(from), std::string::npos) << xml;
  xml.replace(xml.find(from), from.size(), "<subject_name>O=NeuroServo,CN=gateway</subject_name>");
  std::ofstream(d / "permissions.xml") << xml;
  sign(d / "permissions.xml", d / "permissions.p7s");
  try {
    dds::Node n("test-gateway", domain(), dds::NodeOptions{"", "loopback", d.string()});
    FAIL() << "a participant was created";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("permissions.p7s grants subject 'O=NeuroServo,CN=gateway', "
                                         "not the certificate's DN 'CN=gateway,O=NeuroServo'"),
              std::string::npos)
        << e.what();
  }
}

TEST_F(Security, DataSharingIsTurnedOffForSecureParticipants) {
  // Fast DDS 2.9.1 refuses data sharing ON with security; a secure node's writers and readers
  // get it off instead, so a profile asking for it still works (over the SHM/UDP transports).
  const std::string profiles = write("profiles.xml", R"(<?xml version="1.0" encoding="UTF-8" ?>
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles"><profiles>
  <transport_descriptors><transport_descriptor><transport_id>sec_udp</transport_id><type>UDPv4</type>
    <interfaceWhiteList><address>127.0.0.1</address></interfaceWhiteList></transport_descriptor>
  </transport_descriptors>
  <participant profile_name="sec_loopback"><rtps><userTransports><transport_id>sec_udp</transport_id>
    </userTransports><useBuiltinTransports>false</useBuiltinTransports></rtps></participant>
  <data_writer profile_name="shared"><qos><data_sharing><kind>ON</kind></data_sharing>
    <reliability><kind>RELIABLE</kind></reliability></qos></data_writer>
  <data_reader profile_name="shared"><qos><data_sharing><kind>ON</kind></data_sharing>
    <reliability><kind>RELIABLE</kind></reliability></qos></data_reader>
</profiles></dds>)");
  dds::Node gateway("test-gateway", domain(), dds::NodeOptions{profiles, "sec_loopback", creds("gateway")});
  dds::Node rig("test-rig", domain(), dds::NodeOptions{profiles, "sec_loopback", creds("rig")});
  std::atomic<int> got{0};
  dds::Reader<msg::Command> reader(rig, "gateway/command", "shared",
                                   [&](const msg::Command&, const dds::SampleMeta&) { ++got; });
  dds::Writer<msg::Command> writer(gateway, "gateway/command", "shared");
  ASSERT_TRUE(writer.wait_for_matched(1, 60s));
  msg::Command c;
  c.header(msg::make_header(1, "gateway"));
  for (int i = 0; i < 600 && got == 0; ++i) {  // until delivered (bounded: 60 s)
    writer.write(c);
    std::this_thread::sleep_for(100ms);
  }
  EXPECT_GT(got.load(), 0);
}

TEST_F(Security, SecureParticipantsStartingTogetherAllMatch) {
  // Ten secure participants at once, as a launch starts its services: Fast DDS 2.9.1 left a few
  // percent of such PKI-DH handshakes unfinished for good, on both sides, unless dds::Node spaces
  // the discoveries (NEUROSERVO_DDS_DISCOVERY_GAP_MS; docs/security.md, "Secure episodes that
  // stalled at start"). Every rig/truth writer must match every reader; a pair whose handshake
  // stalled never does (the wait is a bound: matching takes a few seconds).
  constexpr int kEach = 5;
  const auto& truth = neuroservo::loop::Declaration::get().output("rig", "truth");
  std::vector<std::unique_ptr<dds::Node>> nodes;
  for (int i = 0; i < kEach; ++i) {
    nodes.push_back(secure_node("rig"));
    nodes.push_back(secure_node("episode_monitor"));
  }
  std::vector<dds::Writer<msg::RigTruth>> writers;
  std::vector<dds::Reader<msg::RigTruth>> readers;
  for (int i = 0; i < kEach; ++i) {
    writers.emplace_back(*nodes[2 * i], truth.topic, truth.qos);
    readers.push_back(observe<msg::RigTruth>(*nodes[2 * i + 1], "rig", "truth"));
  }
  for (int i = 0; i < kEach; ++i) {
    EXPECT_TRUE(writers[i].wait_for_matched(kEach, 60s))
        << "writer " << i << " matched " << writers[i].matched() << " of " << kEach << " readers";
  }
  for (int i = 0; i < kEach; ++i) {
    EXPECT_TRUE(readers[i].wait_for_matched(kEach, 5s))
        << "reader " << i << " matched " << readers[i].matched() << " of " << kEach << " writers";
  }
}

TEST_F(Security, MissingCredentialsAndADiscoveryServerAreRefusedClearly) {
  try {
    dds::Node n("test", domain(), dds::NodeOptions{"", "loopback", (dir() / "none").string()});
    FAIL() << "a participant was created";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("credentials directory '" + (dir() / "none").string() +
                                         "' does not exist"),
              std::string::npos)
        << e.what();
  }
  fs::remove(creds_ / "v1" / "key.pem");
  try {
    dds::Node n("test", domain(), dds::NodeOptions{"", "loopback", creds("v1")});
    FAIL() << "a participant was created";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("lacks key.pem"), std::string::npos) << e.what();
  }
  // A discovery-server client (ROS_DISCOVERY_SERVER turns SIMPLE participants into clients).
  setenv("ROS_DISCOVERY_SERVER", "127.0.0.1:11811", 1);
  try {
    dds::Node n("test", domain(), dds::NodeOptions{"", "loopback", creds("gateway")});
    unsetenv("ROS_DISCOVERY_SERVER");
    FAIL() << "a participant was created";
  } catch (const std::runtime_error& e) {
    unsetenv("ROS_DISCOVERY_SERVER");
    EXPECT_NE(std::string(e.what()).find("needs Fast DDS >= 2.10"), std::string::npos) << e.what();
  }
  // The launcher refuses the same before starting anything.
  Process launch({bin("neuroservo"), "launch", source("deploy/local.yaml"), "--secure",
                  creds_.string()},
                 {{"ROS_DISCOVERY_SERVER", "127.0.0.1:11811"}}, (dir() / "launch.log").string());
  ASSERT_TRUE(launch.wait(30s).has_value());
  EXPECT_EQ(launch.exit_code(), 2) << launch.output();
  EXPECT_NE(launch.output().find("needs Fast DDS >= 2.10"), std::string::npos) << launch.output();
  EXPECT_EQ(launch.output().find("started"), std::string::npos) << launch.output();
}

#endif  // NEUROSERVO_SECURITY_LOOP

}  // namespace
