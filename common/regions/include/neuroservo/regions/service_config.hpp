#pragma once
/// @file service_config.hpp
/// Config keys every teacher service shares, read with the strict io::ConfigReader: `backend`
/// (only `teacher` for now), file paths resolved against the config file's folder, and the
/// calibration and gains files.
#include <string>

#include <neuroservo/control/gains.hpp>
#include <neuroservo/io/config.hpp>
#include <neuroservo/regions/calibration.hpp>

namespace neuroservo::regions {

/// `backend: teacher` (default). Any other value fails naming `backend` and the allowed values:
/// the snn backend is not built yet.
std::string read_backend(io::ConfigReader& cfg);

/// A path key: absolute as given, relative to the config file's folder otherwise (so a deploy
/// folder can be moved as a whole). `fallback` is relative to the source tree when not absolute.
std::string read_path(io::ConfigReader& cfg, const std::string& key, const std::string& fallback);

/// `calibration: FILE` (default: deploy/config/calibration.yaml of the source tree); errors of the
/// file become io::ConfigError naming the key.
Calibration read_calibration(io::ConfigReader& cfg);
/// `gains: FILE` (default: config/control/gains.yaml of the source tree).
control::ControlGains read_gains(io::ConfigReader& cfg);

}  // namespace neuroservo::regions
