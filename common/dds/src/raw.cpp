#include "neuroservo/dds/raw.hpp"

#include <fastdds/dds/topic/TopicDataType.hpp>
#include <fastdds/rtps/common/SerializedPayload.h>

#include <cstring>
#include <stdexcept>

namespace fdds = eprosima::fastdds::dds;
using eprosima::fastrtps::rtps::InstanceHandle_t;
using eprosima::fastrtps::rtps::SerializedPayload_t;

namespace neuroservo::dds {
namespace {

/// A TopicDataType whose samples are RawSample: serialize copies the bytes into the payload,
/// deserialize copies the payload out. Unbounded (is_bounded() stays false), so the history's
/// PREALLOCATED_WITH_REALLOC pools grow to the largest sample; NO_KEY.
class RawPubSubType : public fdds::TopicDataType {
 public:
  explicit RawPubSubType(const std::string& type_name) {
    setName(type_name.c_str());
    m_typeSize = 4 + 1024;  // the initial payload size of a pool; larger samples reallocate
    m_isGetKeyDefined = false;
  }
  bool serialize(void* data, SerializedPayload_t* payload) override {
    const auto& bytes = static_cast<RawSample*>(data)->bytes;
    if (bytes.size() < SerializedPayload_t::representation_header_size ||
        bytes.size() > payload->max_size) {
      return false;
    }
    std::memcpy(payload->data, bytes.data(), bytes.size());
    payload->length = static_cast<std::uint32_t>(bytes.size());
    // The representation identifier's low bit is the byte order (CDR_LE = 0x0001, PL_CDR_LE = 3).
    payload->encapsulation = (bytes[1] & 1) ? CDR_LE : CDR_BE;
    return true;
  }
  bool deserialize(SerializedPayload_t* payload, void* data) override {
    static_cast<RawSample*>(data)->bytes.assign(payload->data, payload->data + payload->length);
    return true;
  }
  std::function<std::uint32_t()> getSerializedSizeProvider(void* data) override {
    const auto n = static_cast<std::uint32_t>(static_cast<RawSample*>(data)->bytes.size());
    return [n] { return n; };
  }
  void* createData() override { return new RawSample(); }
  void deleteData(void* data) override { delete static_cast<RawSample*>(data); }
  bool getKey(void*, InstanceHandle_t*, bool) override { return false; }
};

}  // namespace

RawReader::RawReader(Node& node, const std::string& topic, const std::string& type_name,
                     const std::string& profile, Callback on_sample, StatusHooks hooks,
                     bool keep_all)
    : RawReader(node, topic, type_name, profile, std::move(on_sample), std::move(hooks),
                ReaderQos{keep_all, std::nullopt, std::nullopt, true}) {}

RawReader::RawReader(Node& node, const std::string& topic, const std::string& type_name,
                     const std::string& profile, Callback on_sample, StatusHooks hooks,
                     ReaderQos changes) {
  changes.any_size = true;
  std::function<void(detail::ReaderCore&)> on_data;
  if (on_sample) {
    on_data = [cb = std::move(on_sample)](detail::ReaderCore& core) {
      RawSample sample;
      SampleMeta meta;
      while (core.take(&sample, &meta)) cb(sample, meta);
    };
  }
  core_ = node.make_reader(topic, new RawPubSubType(type_name), profile, std::move(hooks),
                           std::move(on_data), changes);
}
int RawReader::matched() const { return core_->matched(); }
bool RawReader::wait_for_matched(int count, std::chrono::milliseconds timeout) const {
  return core_->wait_for_matched(count, timeout);
}

RawWriter::RawWriter(Node& node, const std::string& topic, const std::string& type_name,
                     const std::string& profile, StatusHooks hooks)
    : core_(node.make_writer(topic, new RawPubSubType(type_name), profile, std::move(hooks),
                             /*any_size=*/true)) {}

bool RawWriter::write(const std::uint8_t* data, std::size_t size) {
  if (size < SerializedPayload_t::representation_header_size) {
    throw std::invalid_argument("raw sample of " + std::to_string(size) +
                                " bytes: shorter than the 4-byte encapsulation header");
  }
  RawSample sample;
  sample.bytes.assign(data, data + size);
  return core_->write(&sample);
}
int RawWriter::matched() const { return core_->matched(); }
bool RawWriter::wait_for_matched(int count, std::chrono::milliseconds timeout) const {
  return core_->wait_for_matched(count, timeout);
}
bool RawWriter::wait_for_acknowledgments(std::chrono::milliseconds timeout) const {
  return core_->wait_for_acknowledgments(timeout);
}

}  // namespace neuroservo::dds
