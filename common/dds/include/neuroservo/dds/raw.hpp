#pragma once
/// @file raw.hpp
/// Type-agnostic readers and writers: they carry a topic's samples as the serialized payload DDS
/// delivers (the 4-byte encapsulation header included), without knowing the message type. This
/// is what a recorder keeps and a replayer sends back: the bytes are never decoded, so a
/// recording holds exactly what was on the wire and a replay sends exactly what was recorded.
///
/// Fast DDS (2.9) matches a reader and a writer only when the type name and the key kind agree;
/// the type name is given (for NeuroServo's messages: neuroservo::msg::dds_::T_, see
/// <neuroservo/msgs/schemas.hpp>) and the key kind is NO_KEY, which every message of idl/ is (a
/// keyed type would need its key computed from the payload, which a type-agnostic reader cannot).
#include <neuroservo/dds/node.hpp>

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace neuroservo::dds {

/// One sample's serialized payload, the encapsulation header first. As delivered: RTPS may end a
/// payload on a 4-byte boundary, so a received payload can carry up to 3 zero bytes after what
/// the type's serializer wrote (CDR decoders ignore them).
struct RawSample {
  std::vector<std::uint8_t> bytes;
};

class RawReader {
 public:
  /// The sample is the callback's to keep: it may move the bytes out (a recorder does, so a
  /// full-resolution frame is not copied again on the DDS thread).
  using Callback = std::function<void(RawSample&, const SampleMeta&)>;
  RawReader() = default;
  /// Reads `topic` of type `type_name` with the data_reader profile `profile`. `keep_all` widens
  /// the profile's history to KEEP_ALL (a recorder: nothing delivered is dropped on its side).
  /// `on_sample` runs on the DDS listener thread for every valid sample.
  RawReader(Node& node, const std::string& topic, const std::string& type_name,
            const std::string& profile, Callback on_sample, StatusHooks hooks = {},
            bool keep_all = true);
  /// The same with every QoS change of ReaderQos (payload pools always grow: any_size is set).
  RawReader(Node& node, const std::string& topic, const std::string& type_name,
            const std::string& profile, Callback on_sample, StatusHooks hooks, ReaderQos changes);
  int matched() const;
  bool wait_for_matched(int count, std::chrono::milliseconds timeout) const;
  explicit operator bool() const { return static_cast<bool>(core_); }

 private:
  std::shared_ptr<detail::ReaderCore> core_;
};

class RawWriter {
 public:
  RawWriter() = default;
  /// Writes `topic` of type `type_name` with the data_writer profile `profile`.
  RawWriter(Node& node, const std::string& topic, const std::string& type_name,
            const std::string& profile, StatusHooks hooks = {});
  /// Publishes one serialized payload (encapsulation header first, at least 4 bytes); false when
  /// DDS refused it.
  bool write(const std::uint8_t* data, std::size_t size);
  int matched() const;
  bool wait_for_matched(int count, std::chrono::milliseconds timeout) const;
  /// See Writer<T>::wait_for_acknowledgments.
  bool wait_for_acknowledgments(std::chrono::milliseconds timeout) const;
  explicit operator bool() const { return static_cast<bool>(core_); }

 private:
  std::shared_ptr<detail::WriterCore> core_;
};

}  // namespace neuroservo::dds
