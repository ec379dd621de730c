// The gateway's config file: read with GatewayParams' own declarations.
#include <neuroservo/gateway/config.hpp>

#include <gtest/gtest.h>

#include "../support/config_error.hpp"

#include <functional>

using namespace neuroservo;

namespace {
gateway::GatewayParams load(const std::string& yaml) {
  return test::load(gateway::load_params, yaml, "gateway.yaml");
}
std::string error_of(const std::string& yaml) {
  return test::config_error([&] { load(yaml); });
}
}  // namespace

TEST(GatewayConfig, ShippedFilesLoad) {
  for (const char* f : {"deploy/config/gateway.yaml", "deploy/config/teacher/gateway.yaml",
                        "deploy/config/calibrate/gateway.yaml"}) {
    auto cfg = io::ConfigReader::from_file(std::string(NEUROSERVO_SOURCE_DIR) + "/" + f);
    EXPECT_NO_THROW(gateway::load_params(cfg)) << f;
  }
  const auto p = load("axis_max: [1, 2, 3, 4, 5, 6, 7, 8, 9, 10]\ninputs: [{name: a, topic: t}]\n");
  EXPECT_EQ(p.axis_max[9], 10.0);
  ASSERT_EQ(p.inputs.size(), 1u);
  EXPECT_TRUE(p.inputs[0].required);
}

TEST(GatewayConfig, BadValuesNameTheFileTheKeyAndTheRange) {
  EXPECT_EQ(error_of("axis_max: [1, 2, 3, 4, 5, 6, 7, -8, 9, 10]\n"),
            "gateway.yaml: key 'axis_max[7]' must be > 0 and finite, got -8");
  EXPECT_EQ(error_of("inputs: [{name: pfc, topic: pfc/torque, required: false}]\n"),
            "gateway.yaml: key 'inputs' must have at least one required input (it paces the commands)");
  EXPECT_EQ(error_of("inputs: [{name: pfc}]\n"), "gateway.yaml: key 'inputs[0].topic' is required");
  EXPECT_NE(error_of("deadline: 1\n").find("unknown key(s) 'deadline'; allowed keys: axis_max, deadline_s"),
            std::string::npos);
  EXPECT_NE(error_of("inputs: [{name: a, topic: t, optional: true}]\n").find("unknown key(s) 'inputs[0].optional'"),
            std::string::npos);
}

// One declaration, two users: GatewayParams::validate refuses what the file refuses.
TEST(GatewayConfig, ValidateUsesTheSameRanges) {
  gateway::GatewayParams p;
  p.deadline_s = -1;
  try {
    gateway::Gateway gw(p);
    FAIL();
  } catch (const io::ParamError& e) {
    EXPECT_EQ(std::string(e.what()), "GatewayParams.deadline_s must be > 0 and finite, got -1");
  }
  EXPECT_NE(error_of("deadline_s: -1\n").find("'deadline_s' must be > 0 and finite, got -1"), std::string::npos);
}
