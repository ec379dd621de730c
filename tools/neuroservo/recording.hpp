#pragma once
/// @file recording.hpp
/// What `neuroservo record`, `replay` and `info` agree on about a recording: the topics come from
/// the loop declaration (loop::Declaration; one MCAP channel per topic, named as declared, message
/// encoding `cdr`), each channel's metadata names the topic's QoS profile and message type, and
/// each type's schema is its omgidl text generated from idl/ (<neuroservo/msgs/schemas.hpp>).
#include <neuroservo/loop/declaration.hpp>

#include <cstdlib>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

namespace neuroservo::cli::recording {

inline constexpr const char* kMessageEncoding = "cdr";
inline constexpr const char* kSchemaEncoding = "omgidl";
/// Channel metadata keys.
inline constexpr const char* kQosKey = "qos_profile";  ///< the topic's declared QoS profile
inline constexpr const char* kMessageKey = "message";  ///< idl/ message name, e.g. CameraPair
/// The DDS type name of a channel without a schema (`record --all` of a type outside idl/).
inline constexpr const char* kTypeKey = "dds_type";

/// The declared topics named by `names` (empty: all of them), in declaration order. Throws
/// std::invalid_argument naming an unknown topic and the declared ones.
inline std::vector<loop::Topic> declared_topics(const std::vector<std::string>& names) {
  const auto& all = loop::Declaration::get().topics();
  std::set<std::string> wanted(names.begin(), names.end());
  for (const auto& n : wanted) {
    bool known = false;
    for (const auto& t : all) known = known || t.name == n;
    if (!known) {
      std::string list;
      for (const auto& t : all) list += (list.empty() ? "" : ", ") + t.name;
      throw std::invalid_argument("--topics: '" + n + "' is not a topic of the loop (" + list + ")");
    }
  }
  std::vector<loop::Topic> out;
  for (const auto& t : all) {
    if (wanted.empty() || wanted.count(t.name)) out.push_back(t);
  }
  return out;
}

}  // namespace neuroservo::cli::recording
