// The rig service's and the episode monitor's files, and the key documentation of every shipped
// config file: each key a reader accepts is declared (range, unit, doc) where its Params are.
#include <neuroservo/control/gains.hpp>
#include <neuroservo/gateway/config.hpp>
#include <neuroservo/loop/episode_rules.hpp>
#include <neuroservo/regions/service_config.hpp>
#include <neuroservo/sim/rig_service.hpp>

#include <gtest/gtest.h>

#include "../support/config_error.hpp"

#include <filesystem>
#include <functional>
#include <map>
#include <set>

using namespace neuroservo;
namespace fs = std::filesystem;

namespace {

using test::load;
const auto error_of = test::config_error;

/// Every key path of a YAML document that holds a value (maps and lists of maps are descended;
/// a list of plain values, or a plain value in a list, belongs to the list's key).
void leaf_keys(const YAML::Node& n, const std::string& path, std::set<std::string>& out) {
  if (n.IsMap()) {
    for (const auto& kv : n) leaf_keys(kv.second, io::join_key(path, kv.first.as<std::string>()), out);
  } else if (n.IsSequence()) {
    bool plain = false;
    for (std::size_t i = 0; i < n.size(); ++i) {
      if (n[i].IsMap()) {
        leaf_keys(n[i], path + io::index_suffix(i), out);
      } else {
        plain = true;
      }
    }
    if (plain || n.size() == 0) out.insert(path);
  } else {
    out.insert(path);
  }
}

}  // namespace

TEST(RigServiceConfig, BadValuesAndUnknownKeysNameTheFullKey) {
  const auto ok = load(sim::load_rig_service_config,
                       "mode: realtime\nscenario: {seed: 4, episode: 2}\ntask: {s_T: 300}\n", "rig.yaml");
  EXPECT_EQ(ok.mode, "realtime");
  ASSERT_TRUE(ok.scenario);
  EXPECT_EQ(ok.scenario->seed, 4u);
  EXPECT_EQ(ok.scenario->s_T_um, 300.0);  // from the task
  EXPECT_EQ(ok.episode, 2u);
  EXPECT_EQ(error_of([] { load(sim::load_rig_service_config, "rig: {cameras: [{}, {downscale: 65}]}\n", "rig.yaml"); }),
            "rig.yaml: key 'rig.cameras[1].downscale' must be in [1, 64], got 65");
  EXPECT_EQ(error_of([] { load(sim::load_rig_service_config, "scenario: {episode: -1}\n", "rig.yaml"); }),
            "rig.yaml: key 'scenario.episode' must be >= 0, got -1");
  EXPECT_EQ(error_of([] { load(sim::load_rig_service_config, "task: {s_T: 0}\n", "rig.yaml"); }),
            "rig.yaml: key 'task.s_T' must be > 0 and finite, got 0");
  EXPECT_EQ(error_of([] { load(sim::load_rig_service_config, "steps: -3\n", "rig.yaml"); }),
            "rig.yaml: key 'steps' must be >= 0, got -3");
  EXPECT_EQ(error_of([] { load(sim::load_rig_service_config, "scenario: {pitch_min_rad: 0.3}\n", "rig.yaml"); }),
            "rig.yaml: key 'scenario.pitch_min_rad' must be <= pitch_max_rad (0.25), got 0.3");
  EXPECT_NE(error_of([] { load(sim::load_rig_service_config, "scenario: {seeds: 1}\n", "rig.yaml"); })
                .find("unknown key(s) 'scenario.seeds'; allowed keys: episode, seed,"),
            std::string::npos);
  EXPECT_EQ(error_of([] { load(sim::load_rig_service_config, "scenario: {s_T_um: 300}\n", "rig.yaml"); }),
            "rig.yaml: key 'scenario.s_T_um' is the task's, not the scenario's: set task.s_T (the "
            "scenarios take it from there)");
  EXPECT_NE(error_of([] { load(sim::load_rig_service_config, "task: {tau: 1}\n", "rig.yaml"); })
                .find("unknown key(s) 'task.tau'"),
            std::string::npos);
}

TEST(EpisodeMonitorConfig, BadValuesAndUnknownKeysAndTheSameRangeAsValidate) {
  const auto ok = load(loop::load_episode_monitor_config, "max_steps: 50\nsummary: x.json\n", "m.yaml");
  EXPECT_EQ(ok.rules.max_steps, 50);
  EXPECT_EQ(ok.summary, "x.json");
  EXPECT_EQ(error_of([] { load(loop::load_episode_monitor_config, "settle_steps: 0\n", "m.yaml"); }),
            "m.yaml: key 'settle_steps' must be in [1, 1e+06], got 0");
  EXPECT_EQ(error_of([] { load(loop::load_episode_monitor_config, "max_steps: 12.5\n", "m.yaml"); }),
            "m.yaml: key 'max_steps' must be an integer, got '12.5'");
  EXPECT_NE(error_of([] { load(loop::load_episode_monitor_config, "max_step: 5\n", "m.yaml"); })
                .find("unknown key(s) 'max_step'"),
            std::string::npos);
  loop::EpisodeRules r;
  r.settle_steps = 0;
  try {
    r.validate();
    FAIL();
  } catch (const io::ParamError& e) {
    EXPECT_EQ(std::string(e.what()), "EpisodeRules.settle_steps must be in [1, 1e+06], got 0");
  }
}

// Key documentation: every key of every shipped config file is declared with a doc, by the
// reader the services use (what a reader read through a declaration is in documented()).
TEST(ShippedConfig, EveryKeyIsDocumented) {
  const fs::path src(NEUROSERVO_SOURCE_DIR);
  using Loader = std::function<void(io::ConfigReader&)>;
  const std::map<std::string, Loader> loaders = {
      {"rig", [](io::ConfigReader& c) { sim::load_rig_service_config(c); }},
      {"gateway", [](io::ConfigReader& c) { gateway::load_params(c); }},
      {"calibration", [](io::ConfigReader& c) { regions::parse_calibration(c); }},
      {"gains", [](io::ConfigReader& c) { control::parse_gains(c); }},
      {"v1", [](io::ConfigReader& c) { regions::load_visual_cortex_config(c); }},
      {"vh", [](io::ConfigReader& c) { regions::load_high_visual_cortex_config(c); }},
      {"pfc_plan", [](io::ConfigReader& c) { regions::load_planning_config(c); }},
      {"pfc_predict", [](io::ConfigReader& c) { regions::load_prediction_member_config(c); }},
      {"pfc_summary", [](io::ConfigReader& c) { regions::load_prediction_summary_config(c); }},
      {"episode_monitor", [](io::ConfigReader& c) { loop::load_episode_monitor_config(c); }},
      {"cerebellum", [](io::ConfigReader& c) { regions::load_cerebellum_config(c); }},
  };
  // neuroservo-driver's keys (topic, segments) are read in its main.cpp, not declared.
  const std::set<std::string> undeclared = {"driver"};
  int files = 0;
  for (const fs::path& dir : {src / "deploy" / "config", src / "config"}) {
    for (const auto& e : fs::recursive_directory_iterator(dir)) {
      if (e.path().extension() != ".yaml") continue;
      const std::string kind = e.path().stem().string();
      if (undeclared.count(kind)) continue;
      ASSERT_TRUE(loaders.count(kind)) << "no reader known for " << e.path();
      auto cfg = io::ConfigReader::from_file(e.path().string());
      loaders.at(kind)(cfg);
      std::set<std::string> keys;
      leaf_keys(cfg.node(), "", keys);
      for (const auto& k : keys) {
        const auto it = cfg.documented().find(k);
        ASSERT_NE(it, cfg.documented().end()) << e.path() << ": key '" << k << "' is not declared";
        EXPECT_FALSE(it->second.doc.empty()) << e.path() << ": key '" << k << "' has no doc";
      }
      ++files;
    }
  }
  EXPECT_GE(files, 15);
}
