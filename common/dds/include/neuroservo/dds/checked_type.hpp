#pragma once
/// @file checked_type.hpp
/// The type support every message type registers (dds::TypeSupport<T>::type, msgs.hpp): the
/// fastddsgen PubSubType with a deserialize() that turns every Fast CDR error into "not a valid
/// sample". fastddsgen's own deserialize catches only NotEnoughMemoryException (SPEC §7), so a
/// received payload with, e.g., an unknown encapsulation id threw BadParamException out of Fast
/// DDS's receive path (found by tests/fuzz/fuzz_cdr). A false return makes Fast DDS drop the
/// sample; the reader never sees it.
#include <fastcdr/exceptions/Exception.h>
#include <fastdds/rtps/common/SerializedPayload.h>

namespace neuroservo::dds {

template <class Generated>
class CheckedType : public Generated {
 public:
  bool deserialize(eprosima::fastrtps::rtps::SerializedPayload_t* payload, void* data) override {
    try {
      return Generated::deserialize(payload, data);
    } catch (const eprosima::fastcdr::exception::Exception&) {
      return false;
    }
  }
};

}  // namespace neuroservo::dds
