// `neuroservo replay` as a process: the teacher loop recorded live is replayed, rig/frames only and
// in lockstep, into fresh v1 -> vh, and the distances vh publishes equal the recorded vh/distance
// step for step. Corrupt and foreign files are errors
// naming the record and offset.
#include <neuroservo/dds/node.hpp>
#include <neuroservo/mcap/reader.hpp>
#include <neuroservo/msgs/msgs.hpp>

#include <fastdds/rtps/common/SerializedPayload.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fstream>
#include <map>
#include <set>
#include <mutex>

#include "../support/declared.hpp"
#include "../support/service_test.hpp"

namespace neuroservo {
namespace {

using namespace std::chrono_literals;
using ::testing::HasSubstr;
using testing::bin;
using testing::source;

class Replay : public testing::ServiceTest {
 protected:
  Replay() : ServiceTest(180, "replay") {}
  testing::Process& service(const std::string& exe, std::vector<std::string> args) {
    std::vector<std::string> argv{bin(exe)};
    argv.insert(argv.end(), args.begin(), args.end());
    return start(argv, exe + std::to_string(started_++) + ".log");
  }
  /// Waits for `done()` up to `timeout` (polling an event's effect, not sleeping a guess).
  template <class F>
  static bool eventually(F done, std::chrono::milliseconds timeout) {
    const auto end = std::chrono::steady_clock::now() + timeout;
    while (!done()) {
      if (std::chrono::steady_clock::now() > end) return false;
      std::this_thread::sleep_for(20ms);
    }
    return true;
  }
  int started_ = 0;
};

template <class T>
T decode(const mcap::MessageView& m) {
  typename dds::TypeSupport<T>::type support;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(static_cast<std::uint32_t>(m.size));
  std::memcpy(payload.data, m.data, m.size);
  payload.length = static_cast<std::uint32_t>(m.size);
  T d;
  EXPECT_TRUE(support.deserialize(&payload, &d));
  return d;
}
msg::Distance decode_distance(const mcap::MessageView& m) { return decode<msg::Distance>(m); }

TEST_F(Replay, RecordedFramesReplayedIntoV1AndVhGiveTheRecordedDistances) {
  const std::string cfg = source("deploy/config/");
  const std::string file = (dir() / "loop.mcap").string();
  std::mutex mutex;
  {
    // --- Record the teacher loop (deploy/record.yaml's services, a short episode): every region
    // is in the lockstep chain, so every recorded frame has its recorded vh/distance.
    const std::string monitor_cfg = write("monitor.yaml", "max_steps: 60\n");
    // --wait-writers: the recorder reads the rig's topics, and so the rig starts, only once v1's
    // and vh's writers reach it (else vh's first distances can go out before vh matched it).
    auto& recorder = service("neuroservo", {"record", "-o", file, "--topics", "rig/frames", "rig/truth",
                                            "task/goal", "v1/state", "vh/distance", "--wait-writers",
                                            "v1/state", "vh/distance"});
    ASSERT_TRUE(eventually([&] { return recorder.output().find("record: recording") != std::string::npos; }, 30s))
        << logs();
    auto& monitor = service("neuroservo-episode-monitor", {"--config", monitor_cfg});
    service("neuroservo-gateway", {"--config", cfg + "teacher/gateway.yaml"});
    service("neuroservo-v1", {"--config", cfg + "teacher/v1.yaml"});
    service("neuroservo-vh", {"--config", cfg + "teacher/vh.yaml"});
    for (int m = 0; m < 3; ++m) {
      service("neuroservo-pfc_predict",
              {"--config", cfg + "teacher/pfc_predict.yaml", "--member", std::to_string(m)});
    }
    service("neuroservo-pfc_summary", {"--config", cfg + "teacher/pfc_summary.yaml"});
    service("neuroservo-pfc_plan", {"--config", cfg + "teacher/pfc_plan.yaml"});
    service("neuroservo-cerebellum", {"--config", cfg + "teacher/cerebellum.yaml"});
    // Step 0 waits until pfc_plan, the cerebellum, the gateway, the monitor and the recorder hold
    // the goal, and the monitor and the recorder read rig/truth (as in deploy/record.yaml).
    service("neuroservo-rig", {"--config", cfg + "teacher/rig.yaml", "--wait-goal-readers", "5",
                               "--wait-readers", "2"});
    ASSERT_TRUE(monitor.wait(240s).has_value()) << logs();
    recorder.signal(SIGINT);
    ASSERT_TRUE(recorder.wait(30s).has_value()) << logs();
    ASSERT_EQ(recorder.exit_code(), 0) << logs();
    stop_all(SIGTERM, 10s);
  }
  std::map<std::uint64_t, msg::Distance> recorded;
  // Steps of the recorded frames: a rig under load re-publishes a step that is not answered in
  // time, so there can be more frame samples than steps (the replay groups them by step).
  std::set<std::uint64_t> frame_steps;
  {
    const mcap::Reader r(file);
    ASSERT_TRUE(r.closed());
    r.read([&](const mcap::Channel& c, const mcap::MessageView& m) {
      if (c.topic == "vh/distance") {
        const msg::Distance d = decode_distance(m);
        recorded[d.header().step()] = d;
      }
      if (c.topic == "rig/frames") frame_steps.insert(decode<msg::CameraPair>(m).header().step());
    });
  }
  const std::size_t recorded_frames = frame_steps.size();
  ASSERT_GE(recorded_frames, 50u) << logs();
  // The recorder stopped while the loop still ran: the last frames may lack their distance.
  ASSERT_GE(recorded.size() + 3, recorded_frames) << logs();

  // --- Replay rig/frames alone, lockstep, into fresh v1 -> vh (no rig, no gateway).
  std::map<std::uint64_t, msg::Distance> replayed;
  auto distances = testing::observe<msg::Distance>(node(), "vh", "distance",
                                                   [&](const msg::Distance& d, const dds::SampleMeta&) {
                                                     std::lock_guard lock(mutex);
                                                     replayed[d.header().step()] = d;
                                                   });
  auto& v1 = service("neuroservo-v1", {"--config", cfg + "teacher/v1.yaml"});
  auto& vh = service("neuroservo-vh", {"--config", cfg + "teacher/vh.yaml"});
  ASSERT_TRUE(distances.wait_for_matched(1, 30s)) << logs();
  // The writers' side of the matches (what a volatile writer sends depends on it): v1 has matched
  // vh, and vh this test's reader, before the first replayed frame.
  const auto said = [](testing::Process& p, const std::string& line) {
    return [&p, line] { return p.output().find(line) != std::string::npos; };
  };
  ASSERT_TRUE(eventually(said(v1, "v1/state: 1 reader(s) matched"), 30s)) << logs();
  ASSERT_TRUE(eventually(said(vh, "vh/distance: 1 reader(s) matched"), 30s)) << logs();
  auto& replay = service("neuroservo", {"replay", file, "--step", "--topics", "rig/frames"});
  ASSERT_TRUE(replay.wait(180s).has_value()) << logs();
  ASSERT_EQ(replay.exit_code(), 0) << logs();
  EXPECT_THAT(replay.output(), HasSubstr("a step is answered on v1/state"));
  EXPECT_THAT(replay.output(), HasSubstr(std::to_string(recorded_frames) + " steps"));
  // vh answers after v1 (the replay waits for v1 only).
  eventually([&] {
    std::lock_guard lock(mutex);
    return replayed.size() >= recorded_frames;
  }, 30s);
  stop_all(SIGTERM, 10s);
  distances = {};

  std::lock_guard lock(mutex);
  EXPECT_EQ(replayed.size(), recorded_frames) << logs();
  std::size_t compared = 0;
  for (const auto& [k, d] : recorded) {
    const auto it = replayed.find(k);
    if (it == replayed.end()) continue;
    SCOPED_TRACE("step " + std::to_string(k));
    const msg::Distance& e = it->second;
    EXPECT_EQ(e.s(), d.s());
    EXPECT_EQ(e.r(), d.r());
    EXPECT_EQ(e.theta(), d.theta());
    EXPECT_EQ(e.phi(), d.phi());
    EXPECT_EQ(e.overlap(), d.overlap());
    EXPECT_EQ(e.valid(), d.valid());
    ++compared;
  }
  EXPECT_EQ(compared, recorded.size());
  std::cout << "replay round trip: " << recorded_frames << " frames, " << compared
            << " distances compared\n";
}

TEST_F(Replay, CorruptTruncatedAndForeignFilesAreErrorsNamingTheRecord) {
  // A small recording of one topic.
  const std::string file = (dir() / "small.mcap").string();
  {
    auto writer = testing::stand_in<msg::Command>(node(), "rig", "command");
    auto& recorder = service("neuroservo", {"record", "-o", file, "--topics", "gateway/command",
                                            "--compression", "none", "--chunk-size", "1024"});
    ASSERT_TRUE(writer.wait_for_matched(1, 30s)) << logs();
    for (std::uint64_t k = 0; k < 40; ++k) {
      msg::Command c;
      c.header(msg::make_header(k, "gateway"));
      ASSERT_TRUE(writer.write(c));
      ASSERT_TRUE(writer.wait_for_acknowledgments(20s));
    }
    recorder.signal(SIGINT);
    ASSERT_TRUE(recorder.wait(30s).has_value());
    ASSERT_EQ(recorder.exit_code(), 0) << logs();
  }
  const mcap::Reader r(file);
  ASSERT_GE(r.summary().chunk_indexes.size(), 2u);
  const auto chunk = r.summary().chunk_indexes[1];
  // A flipped byte inside the second chunk's records.
  const std::string flipped = (dir() / "flipped.mcap").string();
  std::filesystem::copy_file(file, flipped);
  {
    std::fstream f(flipped, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(static_cast<std::streamoff>(chunk.chunk_start_offset + chunk.chunk_length - 20));
    f.put('\x7f');
  }
  auto& bad = service("neuroservo", {"replay", flipped, "--rate", "0"});
  ASSERT_TRUE(bad.wait(60s).has_value());
  EXPECT_EQ(bad.exit_code(), 1);
  EXPECT_THAT(bad.output(), HasSubstr("Chunk record at offset " + std::to_string(chunk.chunk_start_offset)));
  EXPECT_THAT(bad.output(), HasSubstr("CRC mismatch"));
  // Cut inside that chunk: what precedes it replays, with a warning that names where it ends.
  const std::string cut = (dir() / "cut.mcap").string();
  std::filesystem::copy_file(file, cut);
  std::filesystem::resize_file(cut, chunk.chunk_start_offset + 30);
  auto& partial = service("neuroservo", {"replay", cut, "--rate", "0"});
  ASSERT_TRUE(partial.wait(60s).has_value());
  EXPECT_EQ(partial.exit_code(), 0) << partial.output();
  EXPECT_THAT(partial.output(), HasSubstr("was not closed (the file ends at offset " +
                                          std::to_string(chunk.chunk_start_offset + 30) +
                                          " inside a Chunk record at offset " +
                                          std::to_string(chunk.chunk_start_offset)));
  auto& foreign = service("neuroservo", {"replay", source("README.md")});
  ASSERT_TRUE(foreign.wait(60s).has_value());
  EXPECT_EQ(foreign.exit_code(), 1);
  EXPECT_THAT(foreign.output(), HasSubstr("Magic record at offset 0: not an MCAP file"));
}

}  // namespace
}  // namespace neuroservo
