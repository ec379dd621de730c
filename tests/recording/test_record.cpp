// `neuroservo record` and `neuroservo info` as processes: type-agnostic recording of declared
// topics (the bytes DDS carried, latched samples of late-joined writers included), a clean close on
// SIGINT, a SIGKILLed recording that still reads and says it was not closed, write errors that
// are errors, and `--all`: topics outside the declaration, discovered while recording.
#include <neuroservo/dds/node.hpp>
#include <neuroservo/dds/raw.hpp>
#include <neuroservo/mcap/reader.hpp>
#include <neuroservo/msgs/msgs.hpp>
#include <neuroservo/msgs/schemas.hpp>

#include <fastdds/rtps/common/SerializedPayload.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <mutex>
#include <set>
#include <thread>

#include "../support/declared.hpp"
#include "../support/service_test.hpp"

namespace neuroservo {
namespace {

using namespace std::chrono_literals;
using ::testing::HasSubstr;

template <class T>
std::vector<std::uint8_t> serialized(const T& m) {
  typename dds::TypeSupport<T>::type support;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(
      support.getSerializedSizeProvider(const_cast<T*>(&m))());
  EXPECT_TRUE(support.serialize(const_cast<T*>(&m), &payload));
  return {payload.data, payload.data + payload.length};
}

/// `got` are the payloads as DDS delivered `sent` (the serializer's bytes): equal, but for the
/// zero padding RTPS may add to end a payload on a 4-byte boundary.
void expect_delivered(const std::vector<std::vector<std::uint8_t>>& got,
                      const std::vector<std::vector<std::uint8_t>>& sent) {
  ASSERT_EQ(got.size(), sent.size());
  for (std::size_t i = 0; i < got.size(); ++i) {
    const auto& a = got[i];
    const auto& b = sent[i];
    ASSERT_GE(a.size(), b.size()) << i;
    ASSERT_LE(a.size(), (b.size() + 3) / 4 * 4) << i;
    EXPECT_TRUE(std::equal(b.begin(), b.end(), a.begin())) << i;
    EXPECT_TRUE(std::all_of(a.begin() + b.size(), a.end(), [](auto x) { return x == 0; })) << i;
  }
}

std::map<std::string, std::vector<std::vector<std::uint8_t>>> read_back(const mcap::Reader& r) {
  std::map<std::string, std::vector<std::vector<std::uint8_t>>> by_topic;
  r.read([&](const mcap::Channel& c, const mcap::MessageView& m) {
    const auto* p = reinterpret_cast<const std::uint8_t*>(m.data);
    by_topic[c.topic].emplace_back(p, p + m.size);
  });
  return by_topic;
}

class Record : public testing::ServiceTest {
 protected:
  Record() : ServiceTest(170, "record") {}
  std::string file() const { return (dir() / "rec.mcap").string(); }
  testing::Process& record(std::vector<std::string> args) {
    std::vector<std::string> argv = {testing::bin("neuroservo"), "record", "-o", file()};
    argv.insert(argv.end(), args.begin(), args.end());
    return start(argv, "record.log");
  }
  /// `neuroservo info FILE`: (exit code, output).
  std::pair<int, std::string> info() {
    auto& p = start({testing::bin("neuroservo"), "info", file()}, "info-" + std::to_string(++infos_) + ".log");
    const auto st = p.wait(30s);
    EXPECT_TRUE(st.has_value());
    return {p.exit_code().value_or(-100), p.output()};
  }
  int infos_ = 0;
  int started_ = 0;
};

msg::Command command(std::uint64_t k) {
  msg::Command c;
  c.header(msg::make_header(k, "gateway"));
  c.mode(k % 3 == 0 ? msg::COMMAND_SAFE_STOP : msg::COMMAND_DRIVE);
  c.tau()[k % 10] = 0.25 * static_cast<double>(k);
  return c;
}

msg::CameraPair frames(std::uint64_t k) {
  msg::CameraPair p;
  p.header(msg::make_header(k, "rig"));
  for (auto* c : {&p.camera1(), &p.camera2()}) {
    c->width(612);
    c->height(513);
    c->data().resize(612 * 513);
    for (std::size_t i = 0; i < c->data().size(); ++i) c->data()[i] = static_cast<std::uint8_t>(i % 251 + k);
  }
  return p;
}

TEST_F(Record, KeepsTheBytesOfEveryTopicAndClosesOnSigint) {
  const auto& d = loop::Declaration::get();
  // A latched goal written before the recorder joins: transient-local delivers it late.
  dds::Writer<msg::Goal> goal(node(), "task/goal", d.topic("task/goal").qos);
  msg::Goal g;
  g.header(msg::make_header(0, "rig"));
  g.s_T(12.5);
  g.tau_max(3.0);
  ASSERT_TRUE(goal.write(g));
  dds::Writer<msg::Command> commands(node(), "gateway/command", d.topic("gateway/command").qos);
  dds::Writer<msg::CameraPair> images(node(), "rig/frames", d.topic("rig/frames").qos);

  auto& rec = record({"--topics", "gateway/command", "rig/frames", "task/goal", "--compression", "lz4"});
  ASSERT_TRUE(commands.wait_for_matched(1, 20s)) << logs();
  ASSERT_TRUE(images.wait_for_matched(1, 20s)) << logs();
  ASSERT_TRUE(goal.wait_for_matched(1, 20s)) << logs();
  std::vector<std::vector<std::uint8_t>> sent_commands, sent_frames;
  for (std::uint64_t k = 0; k < 30; ++k) {
    const auto c = command(k);
    sent_commands.push_back(serialized(c));
    ASSERT_TRUE(commands.write(c));
    if (k % 10 == 0) {
      const auto f = frames(k);
      sent_frames.push_back(serialized(f));
      ASSERT_TRUE(images.write(f));
    }
    // As in lockstep, one step at a time: acknowledged by the recorder's reliable readers, so
    // the writers' keep-last histories (16 commands, 4 frames) never drop an unsent sample.
    ASSERT_TRUE(commands.wait_for_acknowledgments(20s));
    ASSERT_TRUE(images.wait_for_acknowledgments(20s));
  }
  ASSERT_TRUE(goal.wait_for_acknowledgments(20s));
  rec.signal(SIGINT);
  ASSERT_TRUE(rec.wait(30s).has_value()) << logs();
  ASSERT_EQ(rec.exit_code(), 0) << logs();
  EXPECT_THAT(rec.output(), ::testing::ContainsRegex("gateway/command +30 recorded\n"));
  EXPECT_THAT(rec.output(), ::testing::Not(HasSubstr("lost")));

  const mcap::Reader r(file());
  EXPECT_TRUE(r.closed());
  ASSERT_EQ(r.summary().channels.size(), 3u);
  for (const auto& [id, c] : r.summary().channels) {
    SCOPED_TRACE(c.topic);
    EXPECT_EQ(c.message_encoding, "cdr");
    EXPECT_EQ(c.metadata.at("qos_profile"), d.topic(c.topic).qos);
    const auto& schema = r.summary().schemas.at(c.schema_id);
    EXPECT_EQ(schema.encoding, "omgidl");
    EXPECT_EQ(schema.name, msgs::omgidl_schema(d.topic(c.topic).message).type_name);
    EXPECT_EQ(schema.data, msgs::omgidl_schema(d.topic(c.topic).message).text);
  }
  const auto got = read_back(r);
  expect_delivered(got.at("gateway/command"), sent_commands);
  expect_delivered(got.at("rig/frames"), sent_frames);
  expect_delivered(got.at("task/goal"), {serialized(g)});

  const auto [code, out] = info();
  EXPECT_EQ(code, 0) << out;
  EXPECT_THAT(out, HasSubstr("closed:      yes"));
  EXPECT_THAT(out, HasSubstr("messages:    34"));
  EXPECT_THAT(out, HasSubstr("lz4"));
  EXPECT_THAT(out, ::testing::ContainsRegex("gateway/command +30 msgs +[0-9.]+ Hz"));
  EXPECT_THAT(out, ::testing::ContainsRegex("task/goal +1 msgs +- Hz"));  // one message: no rate
  EXPECT_THAT(out, HasSubstr("neuroservo::msg::dds_::CameraPair_ [cdr/omgidl]  qos frames"));
}

TEST_F(Record, AKilledRecordingReadsUpToItsLastChunkAndSaysItWasNotClosed) {
  const auto& d = loop::Declaration::get();
  dds::Writer<msg::Command> commands(node(), "gateway/command", d.topic("gateway/command").qos);
  auto& rec = record({"--topics", "gateway/command", "--flush-s", "0.05"});
  ASSERT_TRUE(commands.wait_for_matched(1, 20s)) << logs();
  for (std::uint64_t k = 0; k < 12; ++k) ASSERT_TRUE(commands.write(command(k)));
  ASSERT_TRUE(commands.wait_for_acknowledgments(20s));
  // Wait (for the file's content, not a time) until the recorder has flushed all 12.
  const auto end = std::chrono::steady_clock::now() + 20s;
  std::uint64_t seen = 0;
  while (std::chrono::steady_clock::now() < end) {
    seen = mcap::Reader(file()).summary().statistics.message_count;
    if (seen == 12) break;
    std::this_thread::sleep_for(20ms);
  }
  ASSERT_EQ(seen, 12u) << logs();
  rec.signal(SIGKILL);
  ASSERT_TRUE(rec.wait(10s).has_value());

  const mcap::Reader r(file());
  EXPECT_FALSE(r.closed());
  EXPECT_EQ(read_back(r).at("gateway/command").size(), 12u);
  const auto [code, out] = info();
  EXPECT_EQ(code, 0) << out;
  EXPECT_THAT(out, HasSubstr("closed:      no: the file was not closed"));
  EXPECT_THAT(out, ::testing::ContainsRegex("gateway/command +12 msgs"));
}

TEST_F(Record, AllRecordsTopicsOutsideTheDeclarationThatAppearWhileRecording) {
  auto& rec = record({"--all", "--compression", "none"});
  // The recorder is running (and has made its readers of the declared topics) before these
  // writers exist, so they are picked up by discovery while it records.
  const auto end = std::chrono::steady_clock::now() + 30s;
  while (rec.output().find("record: recording") == std::string::npos &&
         std::chrono::steady_clock::now() < end) {
    std::this_thread::sleep_for(20ms);
  }
  ASSERT_THAT(rec.output(), HasSubstr("every topic discovered on the domain")) << logs();
  // A known type (Command) on a topic the declaration does not have, typed, reliable.
  dds::Writer<msg::Command> extra(node(), "lab/command", "control");
  // A type outside idl/ (raw CDR bytes), on another undeclared topic.
  const std::string blob_type = "acme::msg::dds_::Blob_";
  dds::RawWriter blob(node(), "lab/blob", blob_type, "state");
  ASSERT_TRUE(extra.wait_for_matched(1, 30s)) << logs();
  ASSERT_TRUE(blob.wait_for_matched(1, 30s)) << logs();
  std::vector<std::vector<std::uint8_t>> sent_commands, sent_blobs;
  for (std::uint64_t k = 0; k < 20; ++k) {
    const auto c = command(k);
    sent_commands.push_back(serialized(c));
    ASSERT_TRUE(extra.write(c));
    std::vector<std::uint8_t> b = {0x00, 0x01, 0x00, 0x00};  // CDR_LE encapsulation
    for (int i = 0; i < 12; ++i) b.push_back(static_cast<std::uint8_t>(k * 7 + i));
    sent_blobs.push_back(b);
    ASSERT_TRUE(blob.write(b.data(), b.size()));
    ASSERT_TRUE(extra.wait_for_acknowledgments(20s));
    ASSERT_TRUE(blob.wait_for_acknowledgments(20s));
  }
  rec.signal(SIGINT);
  ASSERT_TRUE(rec.wait(30s).has_value()) << logs();
  ASSERT_EQ(rec.exit_code(), 0) << logs();
  const std::string out = rec.output();
  EXPECT_THAT(out, HasSubstr("record: discovered lab/command (neuroservo::msg::dds_::Command_)"));
  const std::string warning = "warning: topic lab/blob has type " + blob_type +
                              ", which is not a message of idl/: recorded without a schema";
  EXPECT_THAT(out, HasSubstr(warning));
  EXPECT_EQ(out.find(warning), out.rfind(warning)) << "said more than once:\n" << out;
  EXPECT_THAT(out, ::testing::ContainsRegex("lab/command +20 recorded\n"));
  EXPECT_THAT(out, ::testing::ContainsRegex("lab/blob +20 recorded\n"));
  EXPECT_THAT(out, ::testing::Not(HasSubstr("lost")));

  const mcap::Reader r(file());
  ASSERT_TRUE(r.closed());
  const auto& d = loop::Declaration::get();
  std::set<std::string> channels;
  for (const auto& [id, c] : r.summary().channels) {
    channels.insert(c.topic);
    EXPECT_EQ(c.message_encoding, "cdr") << c.topic;
    if (c.topic == "lab/command") {
      EXPECT_EQ(r.summary().schemas.at(c.schema_id).name, msgs::omgidl_schema("Command").type_name);
      EXPECT_EQ(c.metadata.at("message"), "Command");
    } else if (c.topic == "lab/blob") {
      EXPECT_EQ(c.schema_id, 0u);  // MCAP: no schema
      EXPECT_EQ(c.metadata.at("dds_type"), blob_type);
      EXPECT_EQ(c.metadata.at("qos_profile"), "state");
    } else {
      EXPECT_EQ(c.metadata.at("qos_profile"), d.topic(c.topic).qos);  // a declared topic
    }
  }
  EXPECT_EQ(channels.size(), d.topics().size() + 2);
  const auto got = read_back(r);
  expect_delivered(got.at("lab/command"), sent_commands);
  expect_delivered(got.at("lab/blob"), sent_blobs);
  const auto [code, info_out] = info();
  EXPECT_EQ(code, 0) << info_out;
  EXPECT_THAT(info_out, ::testing::ContainsRegex("lab/blob +20 msgs"));

  // The schema-less channel replays under its recorded DDS type name.
  std::mutex mutex;
  std::vector<std::vector<std::uint8_t>> replayed;
  dds::RawReader again(node(), "lab/blob", blob_type, "state",
                       [&](dds::RawSample& s, const dds::SampleMeta&) {
                         std::lock_guard lock(mutex);
                         replayed.push_back(s.bytes);
                       });
  // At the recorded pace: the channel's "state" writer keeps the last 8 samples, so a reader
  // slower than an as-fast-as-possible replay may miss some (seen under load with --rate 0).
  auto& replay = start({testing::bin("neuroservo"), "replay", file(), "--rate", "1", "--topics",
                        "lab/blob", "--wait-readers", "1"}, "replay.log");
  ASSERT_TRUE(replay.wait(60s).has_value()) << logs();
  ASSERT_EQ(replay.exit_code(), 0) << logs();  // it exits once every sample is acknowledged
  std::lock_guard lock(mutex);
  // The recorded bytes, in order, the last one always (acknowledged before replay exits).
  ASSERT_FALSE(replayed.empty());
  std::size_t next = 0;
  for (const auto& b : replayed) {
    while (next < sent_blobs.size() && sent_blobs[next] != b) ++next;
    ASSERT_LT(next, sent_blobs.size()) << "a replayed sample that was not recorded, or out of order";
  }
  EXPECT_EQ(replayed.back(), sent_blobs.back());
  EXPECT_GE(replayed.size(), 8u);
}

/// Whether p's log gets `line` (within a generous bound: the event, not a time, is waited for).
bool said(testing::Process& p, const std::string& line) {
  const auto end = std::chrono::steady_clock::now() + 30s;
  while (p.output().find(line) == std::string::npos) {
    if (std::chrono::steady_clock::now() > end) return false;
    std::this_thread::sleep_for(20ms);
  }
  return true;
}

TEST_F(Record, WaitWritersReadsTheRigsTopicsOnlyOnceTheNamedTopicsHaveWriters) {
  // The rig's frames writer exists first; the recorder holds its reader back.
  auto rig_frames = testing::stand_in<msg::CameraPair>(node(), "v1", "frames");
  auto& rec = record({"--topics", "rig/frames", "vh/distance", "--wait-writers", "vh/distance",
                      "--compression", "none"});
  ASSERT_TRUE(said(rec, "waiting for the writers of vh/distance before reading the rig's topics"))
      << logs();
  // Nothing writes vh/distance yet, so no reader of rig/frames exists to match.
  EXPECT_EQ(rig_frames.matched(), 0);
  auto distance = testing::stand_in<msg::Distance>(node(), "cerebellum", "distance");
  ASSERT_TRUE(said(rec, "record: reading the rig's topics")) << logs();
  EXPECT_THAT(rec.output(), HasSubstr("record: vh/distance has 1 writer(s)"));
  ASSERT_TRUE(rig_frames.wait_for_matched(1, 30s)) << logs();
  for (std::uint64_t k = 0; k < 3; ++k) {
    ASSERT_TRUE(rig_frames.write(frames(k)));
    ASSERT_TRUE(rig_frames.wait_for_acknowledgments(20s));
  }
  rec.signal(SIGINT);
  ASSERT_TRUE(rec.wait(30s).has_value());
  ASSERT_EQ(rec.exit_code(), 0) << logs();
  {
    const mcap::Reader r(file());
    EXPECT_EQ(read_back(r)["rig/frames"].size(), 3u);
  }

  // What it cannot wait for is an error naming the item.
  for (const auto& [item, message] : std::vector<std::pair<std::string, std::string>>{
           {"rig/truth", "'rig/truth' is written by the rig"},
           {"pfc/torque", "'pfc/torque' is not a recorded topic"},
           {"vh/distance=0", "'vh/distance=0': N must be an integer in [1, 1000]"},
           {"vh/distance=2x", "N must be an integer"}}) {
    auto& bad = start({testing::bin("neuroservo"), "record", "-o", (dir() / "bad.mcap").string(),
                       "--topics", "rig/truth", "vh/distance", "--wait-writers", item},
                      "bad-" + std::to_string(started_++) + ".log");
    ASSERT_TRUE(bad.wait(30s).has_value());
    EXPECT_NE(bad.exit_code(), 0) << item;
    EXPECT_THAT(bad.output(), HasSubstr(message));
  }
}

TEST_F(Record, WaitWritersReadsARigTopicItDoesNotRecordSoAReplayCanCountIt) {
  // deploy/replay.yaml: the recorder keeps only the regions' answers, and the replay of rig/frames
  // waits for two readers (v1 and this recorder), which the recorder opens once it is ready.
  auto rig_frames = testing::stand_in<msg::CameraPair>(node(), "v1", "frames");
  auto& rec = record({"--topics", "vh/distance", "--wait-writers", "vh/distance", "--compression",
                      "none"});
  ASSERT_TRUE(said(rec, "waiting for the writers of vh/distance")) << logs();
  EXPECT_EQ(rig_frames.matched(), 0);
  auto distance = testing::stand_in<msg::Distance>(node(), "cerebellum", "distance");
  ASSERT_TRUE(said(rec, "record: reading rig/frames (not recorded")) << logs();
  ASSERT_TRUE(rig_frames.wait_for_matched(1, 30s)) << logs();
  ASSERT_TRUE(distance.wait_for_matched(1, 30s)) << logs();
  for (std::uint64_t k = 0; k < 3; ++k) {
    ASSERT_TRUE(rig_frames.write(frames(k)));
    msg::Distance d;
    d.header().step(k);
    ASSERT_TRUE(distance.write(d));
  }
  ASSERT_TRUE(distance.wait_for_acknowledgments(20s));
  rec.signal(SIGINT);
  ASSERT_TRUE(rec.wait(30s).has_value());
  ASSERT_EQ(rec.exit_code(), 0) << logs();
  const mcap::Reader r(file());
  auto kept = read_back(r);
  EXPECT_EQ(kept["vh/distance"].size(), 3u);
  EXPECT_EQ(kept.count("rig/frames"), 0u);  // read, not recorded
}

TEST_F(Record, AFullDiskOrAnUnwritablePathIsAnErrorWithAnExitCode) {
  auto& full = start({testing::bin("neuroservo"), "record", "-o", "/dev/full"}, "full.log");
  ASSERT_TRUE(full.wait(30s).has_value());
  EXPECT_EQ(full.exit_code(), 1);
  EXPECT_THAT(full.output(), HasSubstr("cannot write /dev/full: No space left on device"));
  const std::string nowhere = (dir() / "no" / "such" / "x.mcap").string();
  auto& bad = start({testing::bin("neuroservo"), "record", "-o", nowhere}, "bad.log");
  ASSERT_TRUE(bad.wait(30s).has_value());
  EXPECT_EQ(bad.exit_code(), 1);
  EXPECT_THAT(bad.output(), HasSubstr("cannot create " + nowhere));
  // info on something that is not MCAP names the record and offset.
  auto& foreign = start({testing::bin("neuroservo"), "info", testing::source("README.md")}, "foreign.log");
  ASSERT_TRUE(foreign.wait(30s).has_value());
  EXPECT_EQ(foreign.exit_code(), 1);
  EXPECT_THAT(foreign.output(), HasSubstr("record at offset 0: not an MCAP file"));
}

}  // namespace
}  // namespace neuroservo
