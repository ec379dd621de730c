#pragma once
/// @file schemas.hpp
/// Every message type's MCAP schema (encoding `omgidl`): generated from idl/ at build time
/// (idl/omgidl_schemas.cmake), so a recording describes the messages exactly as this build sends
/// them. Each text is self-contained (the struct and every type it references), declares the type
/// under the name DDS carries (neuroservo::msg::dds_::T_), and has no preprocessor lines, so
/// Foxglove's omgidl parser and CDR decoder read the recorded payloads with it alone.
#include <span>
#include <string_view>

namespace neuroservo::msgs {

struct OmgIdlSchema {
  std::string_view message;    ///< idl/ name, as in loop::Topic::message: "CameraPair"
  std::string_view type_name;  ///< DDS type name and MCAP schema name: neuroservo::msg::dds_::CameraPair_
  std::string_view text;       ///< the IDL text
};

/// One per struct of idl/, in declaration order.
std::span<const OmgIdlSchema> omgidl_schemas();
/// The schema of `message`; throws std::out_of_range naming it when idl/ has no such struct.
const OmgIdlSchema& omgidl_schema(std::string_view message);

}  // namespace neuroservo::msgs
