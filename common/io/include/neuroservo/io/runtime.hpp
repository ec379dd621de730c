#pragma once
/// @file runtime.hpp
/// Process plumbing shared by every service and the CLI: logging set-up and a shutdown flag set
/// by SIGINT/SIGTERM.
#include <atomic>
#include <chrono>
#include <string>

namespace neuroservo::io {

/// Configures the default spdlog logger: "<time> [<name>] <level> <message>" on stderr.
/// `level`: trace, debug, info, warn, error, off. Throws std::invalid_argument otherwise.
void setup_logging(const std::string& name, const std::string& level = "info");

/// Installs SIGINT/SIGTERM handlers that set the flag returned by `shutdown_requested()`.
void install_signal_handlers();
bool shutdown_requested();
void request_shutdown();
/// Sleeps up to `d`, returning early (true) when shutdown was requested.
bool sleep_or_shutdown(std::chrono::nanoseconds d);

}  // namespace neuroservo::io
