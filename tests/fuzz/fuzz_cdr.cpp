/// Fuzz target: CDR decoding of every message type from arbitrary bytes, through the dds layer's
/// type support (dds::TypeSupport<T>::type, the fastddsgen PubSubType a Reader<T> registers), the
/// way Fast DDS hands a received payload (encapsulation header included) to it. Byte 0 picks the
/// type; the rest is the serialized payload. deserialize() must return true or false: any
/// exception escaping it would reach Fast DDS's receive thread.
#include <fastdds/rtps/common/SerializedPayload.h>

#include <neuroservo/msgs/msgs.hpp>

#include <cstdio>
#include <cstdlib>
#include <cstring>

namespace {
template <class T>
void decode(const std::uint8_t* data, std::size_t size) {
  typename neuroservo::dds::TypeSupport<T>::type type;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(static_cast<std::uint32_t>(size));
  if (size > 0) std::memcpy(payload.data, data, size);
  payload.length = static_cast<std::uint32_t>(size);
  T sample;
  try {
    if (type.deserialize(&payload, &sample)) {
      // A decoded sample must serialize again (what a replay or the gateway does with it).
      eprosima::fastrtps::rtps::SerializedPayload_t out(
          type.getSerializedSizeProvider(&sample)());
      type.serialize(&sample, &out);
    }
  } catch (...) {
    std::fprintf(stderr, "fuzz finding: an exception escaped deserialize()\n");
    std::abort();
  }
}

using Decode = void (*)(const std::uint8_t*, std::size_t);
namespace m = neuroservo::msg;
constexpr Decode kTypes[] = {
    decode<m::CameraPair>,       decode<m::RigTruth>,          decode<m::ObjectState>,
    decode<m::Distance>,         decode<m::MemberPrediction>,  decode<m::PredictionSummary>,
    decode<m::Goal>,             decode<m::Torque>,            decode<m::Command>,
    decode<m::Health>,           decode<m::Shadow>,
};
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return -1;
  kTypes[data[0] % (sizeof(kTypes) / sizeof(kTypes[0]))](data + 1, size - 1);
  return 0;
}
