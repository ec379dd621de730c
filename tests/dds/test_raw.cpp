// common/dds raw readers and writers: the bytes a typed writer sends arrive unchanged (encapsulation
// header included), and bytes a raw writer sends decode as the typed message, large frames too.
#include <neuroservo/dds/raw.hpp>
#include <neuroservo/msgs/msgs.hpp>
#include <neuroservo/msgs/schemas.hpp>

#include <fastdds/rtps/common/SerializedPayload.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <mutex>
#include <thread>

#include "../support/process.hpp"

namespace dds = neuroservo::dds;
namespace msg = neuroservo::msg;
using namespace std::chrono_literals;

namespace {
const std::string kProfiles = std::string(NEUROSERVO_SOURCE_DIR) + "/deploy/fastdds/profiles.xml";
int domain() { return neuroservo::testing::test_domain(120); }
dds::NodeOptions opts() { return {kProfiles, "loopback"}; }

template <class F>
bool eventually(F f, std::chrono::milliseconds t = 10000ms) {
  const auto end = std::chrono::steady_clock::now() + t;
  while (!f()) {
    if (std::chrono::steady_clock::now() > end) return false;
    std::this_thread::sleep_for(5ms);
  }
  return true;
}

/// The payload the typed PubSubType serializes for `m` (what DDS puts on the wire).
template <class T>
std::vector<std::uint8_t> serialized(const T& m) {
  typename dds::TypeSupport<T>::type support;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(
      support.getSerializedSizeProvider(const_cast<T*>(&m))());
  EXPECT_TRUE(support.serialize(const_cast<T*>(&m), &payload));
  return {payload.data, payload.data + payload.length};
}

/// The message the typed PubSubType decodes from raw bytes.
template <class T>
T deserialized(const std::vector<std::uint8_t>& bytes) {
  typename dds::TypeSupport<T>::type support;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(static_cast<std::uint32_t>(bytes.size()));
  std::memcpy(payload.data, bytes.data(), bytes.size());
  payload.length = static_cast<std::uint32_t>(bytes.size());
  T m;
  EXPECT_TRUE(support.deserialize(&payload, &m));
  return m;
}

msg::CameraPair frames(std::uint64_t step, std::uint32_t width, std::uint32_t height) {
  msg::CameraPair p;
  p.header(msg::make_header(step, "test"));
  for (auto* c : {&p.camera1(), &p.camera2()}) {
    c->width(width);
    c->height(height);
    c->magnification(2.0);
    c->data().resize(std::size_t(width) * height);
    for (std::size_t i = 0; i < c->data().size(); ++i) c->data()[i] = static_cast<std::uint8_t>(i * 7 + step);
  }
  p.camera2().camera(2);
  return p;
}

std::string type_name(const char* message) {
  return std::string(neuroservo::msgs::omgidl_schema(message).type_name);
}
}  // namespace

TEST(DdsRaw, RawReaderKeepsTheTypedWritersBytesWithTheEncapsulationHeader) {
  dds::Node a("a", domain(), opts()), b("b", domain(), opts());
  std::mutex m;
  std::vector<std::vector<std::uint8_t>> got;
  dds::Writer<msg::CameraPair> w(a, "rig/frames", "frames");
  dds::RawReader r(b, "rig/frames", type_name("CameraPair"), "frames",
                   [&](dds::RawSample& s, const dds::SampleMeta& meta) {
                     EXPECT_GT(meta.receive_stamp_ns, 0);
                     std::lock_guard lock(m);
                     got.push_back(s.bytes);
                   });
  ASSERT_TRUE(w.wait_for_matched(1, 10s));
  std::vector<std::vector<std::uint8_t>> sent;
  for (std::uint64_t k = 0; k < 4; ++k) {
    // Full-resolution-sized images, beyond any preallocated payload.
    const auto p = frames(k, k == 2 ? 2448 : 63, k == 2 ? 2050 : 47);  // odd sizes: padded
    sent.push_back(serialized(p));
    ASSERT_TRUE(w.write(p));
  }
  ASSERT_TRUE(eventually([&] {
    std::lock_guard lock(m);
    return got.size() == sent.size();
  }));
  std::lock_guard lock(m);
  for (std::size_t i = 0; i < sent.size(); ++i) {
    // As delivered: the serializer's bytes, then any zero padding RTPS added to end the payload
    // on a 4-byte boundary. CDR's alignment gaps inside the stream are not written by the
    // serializer: a writer reusing a pool buffer leaves what was there (seen: 6 bytes of the
    // previous, larger sample in the gaps after camera1's odd-sized image). So the bytes are
    // compared as the message they encode, re-serialized into a zeroed buffer, which must give
    // exactly the serializer's bytes.
    ASSERT_GE(got[i].size(), sent[i].size()) << i;
    ASSERT_LE(got[i].size(), (sent[i].size() + 3) / 4 * 4) << i;
    const std::vector<std::uint8_t> canonical = serialized(deserialized<msg::CameraPair>(got[i]));
    EXPECT_TRUE(canonical == sent[i]) << i;
    EXPECT_TRUE(std::all_of(got[i].begin() + sent[i].size(), got[i].end(), [](auto b) { return b == 0; }));
    ASSERT_GE(got[i].size(), 4u);
    EXPECT_EQ(got[i][0], 0x00);  // CDR_LE encapsulation
    EXPECT_EQ(got[i][1], 0x01);
  }
}

TEST(DdsRaw, RawWriterBytesArriveAsTheTypedMessage) {
  dds::Node a("a", domain(), opts()), b("b", domain(), opts());
  dds::RawWriter w(a, "gateway/command", type_name("Command"), "control");
  dds::Reader<msg::Command> r(b, "gateway/command", "control");
  ASSERT_TRUE(w.wait_for_matched(1, 10s));
  msg::Command c;
  c.header(msg::make_header(42, "gateway"));
  c.mode(msg::COMMAND_SAFE_STOP);
  c.tau()[4] = -1.25;
  c.saturated(true);
  const auto bytes = serialized(c);
  ASSERT_TRUE(w.write(bytes.data(), bytes.size()));
  const auto got = r.wait_take(10s);
  ASSERT_TRUE(got);
  EXPECT_EQ(*got, c);
  EXPECT_TRUE(w.wait_for_acknowledgments(10s));
  EXPECT_THROW(w.write(bytes.data(), 3), std::invalid_argument);
}

TEST(DdsRaw, ATypeNameOtherThanTheWritersDoesNotMatch) {
  dds::Node a("a", domain(), opts()), b("b", domain(), opts()), c("c", domain(), opts());
  dds::Writer<msg::Command> w(a, "gateway/command", "control");
  dds::RawReader wrong(c, "gateway/command", "neuroservo::msg::dds_::Torque_", "control",
                       [](dds::RawSample&, const dds::SampleMeta&) {});
  dds::RawReader right(b, "gateway/command", type_name("Command"), "control",
                       [](dds::RawSample&, const dds::SampleMeta&) {});
  ASSERT_TRUE(right.wait_for_matched(1, 10s));
  EXPECT_EQ(wrong.matched(), 0);
}
