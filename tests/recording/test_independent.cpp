// A recording read by an implementation that is not ours: Foxglove's @mcap/core (CRC validation),
// @foxglove/omgidl-parser and @foxglove/omgidl-serialization (tests/recording/independent,
// installed into the build tree by its install.sh, the RecordingNpm.Install fixture) decode every
// message of every declared topic with the recorded schemas alone, for every compression, and a
// SIGKILLed recording up to its last complete chunk, and reads `record --all`'s channel without a
// schema (schema id 0) beside the decoded ones. Without a reachable npm registry the packages
// are not installed and these cases skip, saying so (label `npm`).
#include <neuroservo/dds/node.hpp>
#include <neuroservo/dds/raw.hpp>
#include <neuroservo/loop/declaration.hpp>
#include <neuroservo/mcap/reader.hpp>
#include <neuroservo/msgs/msgs.hpp>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <functional>

#include "../support/service_test.hpp"

namespace neuroservo {
namespace {

using namespace std::chrono_literals;
using nlohmann::json;

const std::string kReaderDir = std::string(NEUROSERVO_BINARY_DIR) + "/tests/recording/independent";

/// Typed writers on every declared topic, each sample's header carrying its step.
class EveryTopic {
 public:
  explicit EveryTopic(dds::Node& node) {
    for (const auto& t : loop::Declaration::get().topics()) {
      const auto& m = t.message;
      if (m == "CameraPair") add<msg::CameraPair>(node, t, [](msg::CameraPair& p, std::uint64_t k) {
          p.camera1().width(8);
          p.camera1().height(4);
          p.camera1().data().assign(32, static_cast<std::uint8_t>(k));
          p.camera2().camera(2);
        });
      if (m == "RigTruth") add<msg::RigTruth>(node, t, [](msg::RigTruth& x, std::uint64_t k) { x.r(100.0 + k); });
      if (m == "Goal") add<msg::Goal>(node, t, [](msg::Goal& x, std::uint64_t k) { x.s_T(400.0 + k); });
      if (m == "ObjectState") add<msg::ObjectState>(node, t, [](msg::ObjectState& x, std::uint64_t k) {
          x.x()[11] = 0.5 * k;
          x.valid()[2] = true;
        });
      if (m == "Distance") add<msg::Distance>(node, t, [](msg::Distance& x, std::uint64_t k) { x.r(12.5 * k); });
      if (m == "MemberPrediction") add<msg::MemberPrediction>(node, t, [](msg::MemberPrediction& x, std::uint64_t k) {
          x.member(2);
          x.s().assign(6, 1.5 * k);
        });
      if (m == "PredictionSummary") add<msg::PredictionSummary>(node, t, [](msg::PredictionSummary& x, std::uint64_t k) {
          x.sigma().assign(2, 0.25 * k);
        });
      if (m == "Torque") add<msg::Torque>(node, t, [](msg::Torque& x, std::uint64_t k) { x.tau()[9] = -1.0 * k; });
      if (m == "Command") add<msg::Command>(node, t, [](msg::Command& x, std::uint64_t k) {
          x.mode(k % 2 ? msg::COMMAND_SAFE_STOP : msg::COMMAND_DRIVE);
        });
      if (m == "Shadow") add<msg::Shadow>(node, t, [](msg::Shadow& x, std::uint64_t k) {
          x.region("cerebellum");
          x.features().resize(1);
          x.features()[0].name("tau_tilde_x");
          x.features()[0].difference(-2.0 * k);
        });
      if (m == "Health") add<msg::Health>(node, t, [](msg::Health& x, std::uint64_t k) {
          x.level(msg::HEALTH_WARN);
          x.message("step " + std::to_string(k));
        });
    }
  }
  std::size_t size() const { return writes_.size(); }
  bool matched(std::chrono::milliseconds timeout) {
    for (auto& m : matched_)
      if (!m(timeout)) return false;
    return true;
  }
  /// Step k on every topic, each acknowledged (so keep-last histories drop nothing).
  bool write(std::uint64_t k) {
    for (auto& w : writes_)
      if (!w(k)) return false;
    return true;
  }

 private:
  template <class T, class Fill>
  void add(dds::Node& node, const loop::Topic& t, Fill fill) {
    auto w = std::make_shared<dds::Writer<T>>(node, t.name, t.qos);
    writes_.push_back([w, fill](std::uint64_t k) {
      T x;
      x.header(msg::make_header(k, "test"));
      fill(x, k);
      return w->write(x) && w->wait_for_acknowledgments(20s);
    });
    matched_.push_back([w](std::chrono::milliseconds timeout) { return w->wait_for_matched(1, timeout); });
  }
  std::vector<std::function<bool(std::uint64_t)>> writes_;
  std::vector<std::function<bool(std::chrono::milliseconds)>> matched_;
};

class RecordingNpm : public testing::ServiceTest {
 protected:
  RecordingNpm() : ServiceTest(190, "npm") {}
  void SetUp() override {
    if (!std::filesystem::exists(kReaderDir + "/node_modules/@mcap/core")) {
      GTEST_SKIP() << "Foxglove's npm packages are not in " << kReaderDir
                   << " (install.sh found no npm registry): the independent reader is not run";
    }
    ServiceTest::SetUp();
  }
  std::string file(const std::string& name) const { return (dir() / name).string(); }
  /// `node read_mcap.mjs FILE`: its JSON.
  json independent_read(const std::string& path) {
    auto& p = start({"/usr/bin/env", "node", kReaderDir + "/read_mcap.mjs", path},
                    "node-" + std::filesystem::path(path).filename().string() + ".log");
    EXPECT_TRUE(p.wait(120s).has_value());
    EXPECT_EQ(p.exit_code(), 0) << p.output();
    const std::string out = p.output();
    const auto brace = out.find('{');
    if (brace == std::string::npos) return json::object();
    return json::parse(out.substr(brace));
  }
};

TEST_F(RecordingNpm, DecodesEveryMessageOfEveryChannelForEveryCompression) {
  for (const std::string compression : {"zstd", "lz4", "none"}) {
    SCOPED_TRACE(compression);
    // Fresh writers each time: a latched sample of an earlier pass would reach the new recorder.
    EveryTopic writers(node());
    const std::string path = file("all-" + compression + ".mcap");
    auto& rec = start({testing::bin("neuroservo"), "record", "-o", path, "--compression", compression,
                       "--chunk-size", "4096"},
                      "record-" + compression + ".log");
    ASSERT_TRUE(writers.matched(30s)) << logs();
    for (std::uint64_t k = 0; k < 5; ++k) ASSERT_TRUE(writers.write(k));
    rec.signal(SIGINT);
    ASSERT_TRUE(rec.wait(30s).has_value());
    ASSERT_EQ(rec.exit_code(), 0) << logs();
    const json j = independent_read(path);
    EXPECT_TRUE(j.value("closed", false)) << j.dump();
    const auto& topics = j["topics"];
    ASSERT_EQ(topics.size(), writers.size());
    for (const auto& t : loop::Declaration::get().topics()) {
      SCOPED_TRACE(t.name);
      const auto& x = topics[t.name];
      EXPECT_EQ(x["count"], 5);
      EXPECT_EQ(x["steps"], json({0, 1, 2, 3, 4}));
      EXPECT_EQ(x["schema"], "neuroservo::msg::dds_::" + t.message + "_");
    }
    // A few decoded fields of the last (step 4) samples, as the test wrote them.
    EXPECT_EQ(topics["rig/frames"]["last"]["camera1"]["data"], json(std::vector<int>(32, 4)));
    EXPECT_EQ(topics["rig/frames"]["last"]["camera2"]["camera"], 2);
    EXPECT_EQ(topics["vh/distance"]["last"]["r"], 50.0);
    EXPECT_EQ(topics["v1/state"]["last"]["x"][11], 2.0);
    EXPECT_EQ(topics["v1/state"]["last"]["valid"][2], true);
    EXPECT_EQ(topics["pfc/prediction/member"]["last"]["s"], json(std::vector<double>(6, 6.0)));
    EXPECT_EQ(topics["gateway/command"]["last"]["mode"], 0);  // COMMAND_DRIVE
    EXPECT_EQ(topics["health"]["last"]["message"], "step 4");
    EXPECT_EQ(topics["task/goal"]["last"]["s_T"], 404.0);
    EXPECT_EQ(topics["cerebellum/shadow"]["last"]["features"][0]["name"], "tau_tilde_x");
    EXPECT_EQ(topics["cerebellum/shadow"]["last"]["features"][0]["difference"], -8.0);
  }
}

TEST_F(RecordingNpm, ReadsAChannelWithoutASchemaBesideTheDecodedOnes) {
  const std::string path = file("all.mcap");
  auto& rec = start({testing::bin("neuroservo"), "record", "-o", path, "--all"}, "record-all.log");
  const auto end = std::chrono::steady_clock::now() + 30s;
  while (rec.output().find("record: recording") == std::string::npos &&
         std::chrono::steady_clock::now() < end) {
    std::this_thread::sleep_for(20ms);
  }
  // A type outside idl/ on a topic the declaration does not have: recorded without a schema.
  dds::RawWriter blob(node(), "lab/blob", "acme::msg::dds_::Blob_", "state");
  const auto& goal_topic = loop::Declaration::get().topic("task/goal");
  dds::Writer<msg::Goal> goal(node(), goal_topic.name, goal_topic.qos);
  ASSERT_TRUE(blob.wait_for_matched(1, 30s)) << logs();
  ASSERT_TRUE(goal.wait_for_matched(1, 30s)) << logs();
  for (std::uint64_t k = 0; k < 7; ++k) {
    std::vector<std::uint8_t> b = {0x00, 0x01, 0x00, 0x00};  // CDR_LE encapsulation
    for (int i = 0; i < 8; ++i) b.push_back(static_cast<std::uint8_t>(k + i));
    ASSERT_TRUE(blob.write(b.data(), b.size()));
    ASSERT_TRUE(blob.wait_for_acknowledgments(20s));
  }
  msg::Goal g;
  g.header(msg::make_header(3, "test"));
  g.s_T(410.0);
  ASSERT_TRUE(goal.write(g));
  ASSERT_TRUE(goal.wait_for_acknowledgments(20s));
  rec.signal(SIGINT);
  ASSERT_TRUE(rec.wait(30s).has_value());
  ASSERT_EQ(rec.exit_code(), 0) << logs();
  const json j = independent_read(path);
  EXPECT_TRUE(j.value("closed", false)) << j.dump();
  ASSERT_TRUE(j.contains("topics") && j["topics"].contains("lab/blob")) << j.dump();
  const auto& x = j["topics"]["lab/blob"];
  EXPECT_EQ(x.value("count", 0), 7) << j.dump();
  EXPECT_EQ(x.value("undecoded", false), true);
  EXPECT_FALSE(x.contains("schema")) << x.dump();  // no schema record names it
  ASSERT_TRUE(j["topics"].contains("task/goal")) << j.dump();
  EXPECT_EQ(j["topics"]["task/goal"].value("count", 0), 1);
  EXPECT_EQ(j["topics"]["task/goal"]["last"].value("s_T", 0.0), 410.0);
}

TEST_F(RecordingNpm, ReadsAKilledRecordingUpToItsLastCompleteChunk) {
  EveryTopic writers(node());
  const std::string path = file("killed.mcap");
  auto& rec = start({testing::bin("neuroservo"), "record", "-o", path, "--flush-s", "0.05"}, "record.log");
  ASSERT_TRUE(writers.matched(30s)) << logs();
  for (std::uint64_t k = 0; k < 6; ++k) ASSERT_TRUE(writers.write(k));
  const std::uint64_t expected = 6 * writers.size();
  const auto end = std::chrono::steady_clock::now() + 20s;
  std::uint64_t seen = 0;
  while (std::chrono::steady_clock::now() < end &&
         (seen = mcap::Reader(path).summary().statistics.message_count) < expected) {
    std::this_thread::sleep_for(20ms);
  }
  ASSERT_EQ(seen, expected) << logs();
  rec.signal(SIGKILL);
  ASSERT_TRUE(rec.wait(10s).has_value());
  const json j = independent_read(path);
  EXPECT_FALSE(j.value("closed", true)) << j.dump();
  for (const auto& t : loop::Declaration::get().topics()) {
    EXPECT_EQ(j["topics"][t.name]["count"], 6) << t.name;
  }
}

}  // namespace
}  // namespace neuroservo
