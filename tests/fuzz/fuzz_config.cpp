/// Fuzz target: every configuration reader, through the one strict reader (io::ConfigReader).
/// Byte 0 picks the reader (byte % kReaders, order below), the rest is the YAML text. A bad file
/// must give io::ConfigError, nothing else.
#include <neuroservo/control/gains.hpp>
#include <neuroservo/gateway/config.hpp>
#include <neuroservo/io/config.hpp>
#include <neuroservo/loop/episode_rules.hpp>
#include <neuroservo/regions/calibration.hpp>
#include <neuroservo/regions/service_config.hpp>
#include <neuroservo/sim/config.hpp>
#include <neuroservo/sim/rig_service.hpp>
#include <neuroservo/sim/scenario.hpp>
#include <neuroservo/snn/description.hpp>

#include "fuzz_support.hpp"

namespace {
using neuroservo::io::ConfigReader;
namespace r = neuroservo::regions;
namespace s = neuroservo::sim;

// a: rig (sim), b: rig service, c: gains, d: calibration, e: gateway, f: episode monitor, g: v1,
// h: vh, i: pfc_predict member, j: pfc_summary, k: pfc_plan, l: cerebellum, m: SNN description,
// n: scenario sampler.
void (*const kReaders[])(ConfigReader&) = {
    [](ConfigReader& c) { s::read_rig_config(c); c.finish(); },
    [](ConfigReader& c) { s::load_rig_service_config(c); },
    [](ConfigReader& c) { neuroservo::control::parse_gains(c); c.finish(); },
    [](ConfigReader& c) { r::parse_calibration(c); c.finish(); },
    [](ConfigReader& c) { neuroservo::gateway::load_params(c); },
    [](ConfigReader& c) { neuroservo::loop::load_episode_monitor_config(c); },
    [](ConfigReader& c) { r::load_visual_cortex_config(c); },
    [](ConfigReader& c) { r::load_high_visual_cortex_config(c); },
    [](ConfigReader& c) { r::load_prediction_member_config(c); },
    [](ConfigReader& c) { r::load_prediction_summary_config(c); },
    [](ConfigReader& c) { r::load_planning_config(c); },
    [](ConfigReader& c) { r::load_cerebellum_config(c); },
    [](ConfigReader& c) { neuroservo::snn::parse_description(c); c.finish(); },
    [](ConfigReader& c) { s::read_sampler_config(c); c.finish(); },
};
constexpr std::size_t kCount = sizeof(kReaders) / sizeof(kReaders[0]);
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return -1;
  const auto reader = kReaders[data[0] % kCount];
  const std::string yaml(reinterpret_cast<const char*>(data) + 1, size - 1);
  try {
    auto cfg = ConfigReader::from_string(yaml, "fuzz.yaml");
    reader(cfg);
  } catch (const neuroservo::io::ConfigError&) {
  } catch (const std::exception& e) {
    neuroservo::fuzz::finding(e);
  }
  return 0;
}
