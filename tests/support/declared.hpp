#pragma once
/// @file declared.hpp
/// Test-side readers and writers on the loop's declared topics (common/loop): a test observes
/// what a node writes (`observe<T>(node, "rig", "truth", cb)`) or stands in for a node's writer
/// (`stand_in<T>(node, "calibrate", "state")`: a writer on the topic that node reads), with the
/// declared topic and QoS profile, so no test spells a topic or a profile again.
#include <neuroservo/dds/node.hpp>
#include <neuroservo/loop/declaration.hpp>

#include <string_view>

namespace neuroservo::testing {

/// A reader of node `node`'s output `port`.
template <class T>
dds::Reader<T> observe(dds::Node& dds_node, std::string_view node, std::string_view port,
                       typename dds::Reader<T>::Callback cb = {}) {
  const loop::Binding& b = loop::Declaration::get().output(node, port);
  return dds::Reader<T>(dds_node, b.topic, b.qos, std::move(cb));
}

/// A writer on the topic of node `node`'s input `port` (the test plays that input's writer).
template <class T>
dds::Writer<T> stand_in(dds::Node& dds_node, std::string_view node, std::string_view port) {
  const loop::Binding& b = loop::Declaration::get().input(node, port);
  return dds::Writer<T>(dds_node, b.topic, b.qos);
}

}  // namespace neuroservo::testing
