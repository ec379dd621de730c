#include "neuroservo/regions/service_config.hpp"

#include <filesystem>

#ifndef NEUROSERVO_REGIONS_SOURCE_DIR
#define NEUROSERVO_REGIONS_SOURCE_DIR "."
#endif

namespace neuroservo::regions {

namespace fs = std::filesystem;

std::string read_backend(io::ConfigReader& cfg) {
  return cfg.get_choice("backend", "teacher", {"teacher"});
}

std::string read_path(io::ConfigReader& cfg, const std::string& key, const std::string& fallback) {
  if (!cfg.has(key)) {
    const fs::path f(fallback);
    return f.is_absolute() ? f.string() : (fs::path(NEUROSERVO_REGIONS_SOURCE_DIR) / f).string();
  }
  const fs::path p(cfg.get<std::string>(key, ""));
  if (p.empty()) cfg.fail(key, "must be a file path, got an empty string");
  if (p.is_absolute()) return p.string();
  const fs::path base = fs::path(cfg.origin()).parent_path();
  return (base / p).lexically_normal().string();
}

Calibration read_calibration(io::ConfigReader& cfg) {
  const std::string path = read_path(cfg, "calibration", "deploy/config/calibration.yaml");
  try {
    return load_calibration(path);
  } catch (const std::exception& e) {
    cfg.fail("calibration", e.what());
  }
}

control::ControlGains read_gains(io::ConfigReader& cfg) {
  const std::string path = read_path(cfg, "gains", "config/control/gains.yaml");
  try {
    return control::load_gains(path);
  } catch (const std::exception& e) {
    cfg.fail("gains", e.what());
  }
}

}  // namespace neuroservo::regions
