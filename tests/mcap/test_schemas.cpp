// The omgidl schemas generated from idl/: one per message of the loop declaration, named as DDS
// names the type, self-contained, and in the subset of IDL Foxglove's parser reads.
#include <neuroservo/loop/declaration.hpp>
#include <neuroservo/msgs/msgs.hpp>
#include <neuroservo/msgs/schemas.hpp>

#include <gtest/gtest.h>

#include <regex>
#include <sstream>
#include <string>

namespace neuroservo::msgs {
namespace {

template <class T>
std::string dds_type_name() {
  typename dds::TypeSupport<T>::type support;
  return support.getName();
}

TEST(OmgIdlSchemas, EveryDeclaredTopicsMessageHasOneNamedAsDdsNamesIt) {
  const std::map<std::string, std::string> dds_names = {
      {"CameraPair", dds_type_name<msg::CameraPair>()},
      {"RigTruth", dds_type_name<msg::RigTruth>()},
      {"ObjectState", dds_type_name<msg::ObjectState>()},
      {"Distance", dds_type_name<msg::Distance>()},
      {"MemberPrediction", dds_type_name<msg::MemberPrediction>()},
      {"PredictionSummary", dds_type_name<msg::PredictionSummary>()},
      {"Goal", dds_type_name<msg::Goal>()},
      {"Torque", dds_type_name<msg::Torque>()},
      {"Command", dds_type_name<msg::Command>()},
      {"Health", dds_type_name<msg::Health>()},
      {"Shadow", dds_type_name<msg::Shadow>()}};
  for (const auto& topic : loop::Declaration::get().topics()) {
    SCOPED_TRACE(topic.name);
    const OmgIdlSchema& s = omgidl_schema(topic.message);
    ASSERT_TRUE(dds_names.count(topic.message)) << topic.message;
    EXPECT_EQ(s.type_name, dds_names.at(topic.message));
    EXPECT_NE(s.text.find("struct " + topic.message + "_ {"), std::string_view::npos);
  }
  EXPECT_THROW(omgidl_schema("NoSuchMessage"), std::out_of_range);
}

TEST(OmgIdlSchemas, EachTextDeclaresWhatItUsesBeforeUseAndNothingElse) {
  const std::regex decl(R"(^(struct|enum) ([A-Za-z_][A-Za-z0-9_]*) \{$)");
  const std::regex member(
      R"(^  (?:sequence<)?([A-Za-z_][A-Za-z0-9_]*_)>? [A-Za-z_][A-Za-z0-9_]*(\[[0-9]+\])?;$)");
  for (const auto& s : omgidl_schemas()) {
    SCOPED_TRACE(std::string(s.message));
    const std::string text(s.text);
    // No preprocessor lines or comments; none of what the parser refuses.
    EXPECT_EQ(text.find('#'), std::string::npos);
    EXPECT_EQ(text.find("//"), std::string::npos);
    EXPECT_EQ(text.find("::"), std::string::npos);
    EXPECT_FALSE(std::regex_search(text, std::regex("0[xX][0-9a-fA-F]")));
    EXPECT_EQ(text.rfind("module neuroservo {\nmodule msg {\nmodule dds_ {\n", 0), 0u);
    std::set<std::string> declared, used;
    std::istringstream lines(text);
    for (std::string line; std::getline(lines, line);) {
      std::smatch m;
      if (std::regex_match(line, m, decl)) {
        declared.insert(m[2]);
      } else if (std::regex_match(line, m, member)) {
        EXPECT_TRUE(declared.count(m[1])) << m[1] << " is used before it is declared";
        used.insert(m[1]);
      }
    }
    // Every declared type but the root is used by a later one.
    used.insert(std::string(s.message) + "_");
    EXPECT_EQ(declared, used);
  }
  const std::string pair(omgidl_schema("CameraPair").text);
  EXPECT_NE(pair.find("struct CameraImage_ {\n  unsigned long camera;\n"), std::string::npos);
  EXPECT_NE(pair.find("  sequence<octet> data;\n"), std::string::npos);
  EXPECT_NE(pair.find("struct MessageHeader_ {"), std::string::npos);
  const std::string command(omgidl_schema("Command").text);
  EXPECT_NE(command.find("enum CommandMode_ {\n  COMMAND_DRIVE,\n  COMMAND_SAFE_STOP\n};"),
            std::string::npos);
  EXPECT_NE(command.find("  CommandMode_ mode;\n"), std::string::npos);
}

}  // namespace
}  // namespace neuroservo::msgs
