// common/dds: typed round trip, both reader styles, profile errors, status hooks.
#include <neuroservo/dds/node.hpp>
#include <neuroservo/dds/shm_ports.hpp>
#include <neuroservo/msgs/msgs.hpp>

#include <gtest/gtest.h>

#include <atomic>
#include <fstream>
#include <mutex>
#include <thread>
#include <vector>

#include "../support/process.hpp"

namespace dds = neuroservo::dds;
namespace msg = neuroservo::msg;
using namespace std::chrono_literals;

namespace {
const std::string kProfiles = std::string(NEUROSERVO_SOURCE_DIR) + "/tests/dds/profiles.xml";
int domain() { return neuroservo::testing::test_domain(100); }
dds::NodeOptions opts() { return {kProfiles, "loopback"}; }

template <class F>
bool eventually(F f, std::chrono::milliseconds t = 5000ms) {
  const auto end = std::chrono::steady_clock::now() + t;
  while (!f()) {
    if (std::chrono::steady_clock::now() > end) return false;
    std::this_thread::sleep_for(5ms);
  }
  return true;
}
}  // namespace

TEST(Dds, WireNamesFollowRos2) {
  EXPECT_EQ(dds::wire_topic_name("rig/frames"), "rt/rig/frames");
  EXPECT_EQ(dds::wire_topic_name("rt/x"), "rt/x");
  EXPECT_THROW(dds::wire_topic_name(""), std::invalid_argument);
}

TEST(Dds, TypedRoundTripWithCallbackAndWaitStyles) {
  dds::Node a("a", domain(), opts()), b("b", domain(), opts());
  std::atomic<int> got{0};
  std::atomic<std::uint64_t> last_step{0};
  dds::Writer<msg::Torque> w(a, "test/torque", "plain");
  dds::Reader<msg::Torque> cb(b, "test/torque", "plain",
                              [&](const msg::Torque& t, const dds::SampleMeta& m) {
                                EXPECT_GT(m.receive_stamp_ns, 0);
                                last_step = t.header().step();
                                ++got;
                              });
  dds::Reader<msg::Torque> polled(b, "test/torque", "plain");
  ASSERT_TRUE(w.wait_for_matched(2, 10s));
  EXPECT_FALSE(polled.wait_take(50ms));  // nothing yet: times out
  for (std::uint64_t k = 1; k <= 5; ++k) {
    msg::Torque t;
    t.header(msg::make_header(k, "test"));
    t.tau()[3] = 0.5 * k;
    ASSERT_TRUE(w.write(t));
  }
  ASSERT_TRUE(eventually([&] { return got == 5; }));
  EXPECT_EQ(last_step, 5u);
  for (std::uint64_t k = 1; k <= 5; ++k) {
    auto t = polled.wait_take(2s);
    ASSERT_TRUE(t);
    EXPECT_EQ(t->header().step(), k);  // in order
    EXPECT_DOUBLE_EQ(t->tau()[3], 0.5 * k);
    EXPECT_EQ(t->header().source(), "test");
  }
}

TEST(Dds, UnknownProfilesAndFilesAreNamed) {
  try {
    dds::Node n("x", domain(), {"/nonexistent/profiles.xml", "loopback"});
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/profiles.xml"), std::string::npos);
  }
  try {
    dds::Node n("x", domain(), {kProfiles, "no-such-participant"});
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("no-such-participant"), std::string::npos);
  }
  dds::Node n("x", domain(), opts());
  try {
    dds::Writer<msg::Torque> w(n, "test/t2", "no-such-writer-profile");
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("no-such-writer-profile"), std::string::npos);
  }
  EXPECT_THROW(dds::Node("x", 233, opts()), std::invalid_argument);
}

TEST(Dds, OneTopicOneType) {
  dds::Node n("x", domain(), opts());
  dds::Writer<msg::Torque> w(n, "test/typed", "plain");
  EXPECT_THROW((dds::Writer<msg::Command>(n, "test/typed", "plain")), std::invalid_argument);
}

TEST(Dds, DeadlineAndLivelinessHooksFire) {
  dds::Node a("a", domain(), opts()), b("b", domain(), opts());
  std::atomic<int> writer_deadline{0}, reader_deadline{0}, lost{0}, not_alive{0};
  dds::StatusHooks wh;
  wh.deadline_missed = [&] { ++writer_deadline; };
  wh.liveliness_lost = [&] { ++lost; };
  dds::StatusHooks rh;
  rh.deadline_missed = [&] { ++reader_deadline; };
  rh.liveliness_changed = [&](int, int dead) { not_alive = dead; };
  dds::Writer<msg::Torque> w(a, "test/watched", "watched", wh);
  dds::Reader<msg::Torque> r(b, "test/watched", "watched",
                             [](const msg::Torque&, const dds::SampleMeta&) {}, rh);
  ASSERT_TRUE(w.wait_for_matched(1, 10s));
  msg::Torque t;
  t.header(msg::make_header(1, "test"));
  ASSERT_TRUE(w.write(t));
  // Then silence: the 100 ms deadline is missed on both sides, the 300 ms manual lease expires.
  EXPECT_TRUE(eventually([&] { return writer_deadline > 0 && reader_deadline > 0; }));
  EXPECT_TRUE(eventually([&] { return lost > 0; }));
  EXPECT_TRUE(eventually([&] { return not_alive > 0; }));
}

// The deployment's own profiles (deploy/fastdds/profiles.xml): they parse, and a latched sample
// reaches a reader that joins after it was written; once the writer has matched the reader and
// wait_for_acknowledgments returned, the reader holds it (the rig relies on this before step 0).
TEST(Dds, LatchedSampleIsAcknowledgedByALateReader) {
  const dds::NodeOptions deploy{std::string(NEUROSERVO_SOURCE_DIR) + "/deploy/fastdds/profiles.xml",
                                "loopback"};
  dds::Node a("a", domain(), deploy);
  dds::Writer<msg::Goal> w(a, "test/goal", "latched");
  msg::Goal g;
  g.header(msg::make_header(7, "test"));
  g.s_T(123.0);
  ASSERT_TRUE(w.write(g));
  EXPECT_TRUE(w.wait_for_acknowledgments(100ms));  // no readers: nothing to wait for
  dds::Node b("b", domain(), deploy);
  dds::Reader<msg::Goal> r(b, "test/goal", "latched");
  ASSERT_TRUE(w.wait_for_matched(1, 10s));
  ASSERT_TRUE(w.wait_for_acknowledgments(10s));
  const auto got = r.wait_take(200ms);
  ASSERT_TRUE(got);
  EXPECT_EQ(got->header().step(), 7u);
  EXPECT_DOUBLE_EQ(got->s_T(), 123.0);
}

// A callback reader made while samples arrive: the ones that came before its listener was attached
// (served by the constructor's dispatch) and the ones delivered meanwhile on Fast DDS's threads
// (which call on_data_available holding the reader's mutex) all reach the callback, once each, in
// order, and never two callbacks at once. The dispatch used to hold a mutex around take(): under
// the tsan preset that was a lock-order inversion with the reader's mutex (tests/README.md).
TEST(Dds, ACallbackReaderJoiningWhileSamplesArriveGetsEveryOneOnceInOrder) {
  constexpr std::uint64_t kBefore = 5, kTotal = 60;  // kTotal <= the "kept" depth (64)
  dds::Node a("a", domain(), opts()), b("b", domain(), opts());
  dds::Writer<msg::Torque> w(a, "test/kept", "kept");
  auto write = [&](std::uint64_t k) {
    msg::Torque t;
    t.header(msg::make_header(k, "test"));
    return w.write(t);
  };
  for (std::uint64_t k = 1; k <= kBefore; ++k) ASSERT_TRUE(write(k));
  std::mutex m;
  std::vector<std::uint64_t> steps;
  std::atomic<bool> in_callback{false};
  std::atomic<int> overlaps{0};
  auto on_sample = [&](const msg::Torque& t, const dds::SampleMeta&) {
    if (in_callback.exchange(true)) ++overlaps;
    {
      std::lock_guard lock(m);
      steps.push_back(t.header().step());
    }
    in_callback = false;
  };
  // One reader in the writer's participant (intra-process delivery on the writing thread) and
  // one in another participant (delivered by its receive threads), both made while a thread
  // keeps writing.
  std::thread writer([&] {
    for (std::uint64_t k = kBefore + 1; k <= kTotal; ++k) EXPECT_TRUE(write(k));
  });
  dds::Reader<msg::Torque> local(a, "test/kept", "kept", on_sample);
  std::mutex m2;
  std::vector<std::uint64_t> steps2;
  dds::Reader<msg::Torque> remote(b, "test/kept", "kept",
                                  [&](const msg::Torque& t, const dds::SampleMeta&) {
                                    std::lock_guard lock(m2);
                                    steps2.push_back(t.header().step());
                                  });
  writer.join();
  ASSERT_TRUE(eventually([&] {
    std::scoped_lock lock(m, m2);
    return steps.size() >= kTotal && steps2.size() >= kTotal;
  }, 20000ms));
  std::vector<std::uint64_t> expected(kTotal);
  for (std::uint64_t k = 0; k < kTotal; ++k) expected[k] = k + 1;
  std::scoped_lock lock(m, m2);
  EXPECT_EQ(steps, expected);
  EXPECT_EQ(steps2, expected);
  EXPECT_EQ(overlaps, 0);
}

// A SIGKILLed participant leaves its shared-memory port segments (and their unlocked _el locks).
// Fast DDS 2.9.1 would take those ports again and recreate the segments, while the live processes
// keep pushing into the old ones they have mapped: the new participant hears nothing (the Faults
// planner-kill case, 1 run in 3 under load). A Node must leave them alone and take the next id.
TEST(Dds, ANewParticipantLeavesThePortsAKilledOneLeftAlone) {
  const int d = domain();
  dds::remove_shm_ports(d);
  ASSERT_EQ(dds::first_clean_participant_id(d), 0);
  const int port = 7410 + 250 * d;  // participant id 0: metatraffic, +1 user traffic
  // The segments only: a killed participant's _el lock is free, and `fastdds shm clean`, which
  // other tests run meanwhile (testing::clean_dds_shm), removes a port whose lock is free. Fast
  // DDS would still take these over (it recreates a segment it cannot read).
  for (const int p : {port, port + 1})
    std::ofstream("/dev/shm/fastrtps_port" + std::to_string(p)) << "left by the dead";
  ASSERT_EQ(dds::first_clean_participant_id(d), 1);
  {
    const dds::NodeOptions shm{  // the services' profile: shared memory + UDP on 127.0.0.1
        std::string(NEUROSERVO_SOURCE_DIR) + "/deploy/fastdds/profiles.xml", "loopback"};
    dds::Node a("a", d, shm);
    EXPECT_EQ(dds::first_clean_participant_id(d), 2);  // a took id 1
    for (const int p : {port, port + 1}) {
      std::ifstream in("/dev/shm/fastrtps_port" + std::to_string(p));
      std::string text;
      std::getline(in, text);
      EXPECT_TRUE(text == "left by the dead") << "port " << p << " was taken over";
    }
  }
  EXPECT_GE(dds::remove_shm_ports(d), 2);
  EXPECT_EQ(dds::first_clean_participant_id(d), 0);
}
