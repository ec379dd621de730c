#pragma once
/// @file home.hpp
/// The neuroservo home: the folder the CLI and the services take their default files from
/// (deploy/, config/, presets/, plot/), found from the executable itself so that they run from
/// any working directory, built or installed. In this order:
///   1. $NEUROSERVO_HOME, when set and not empty (a folder laid out like share/neuroservo);
///   2. the source tree of the build, when the executable runs from that build's bin/;
///   3. <exe dir>/../share/neuroservo, the layout `cmake --install` writes.
/// Only defaults go through it: a path the user gives (an option, a config key) is taken as given.
#include <filesystem>
#include <string>

namespace neuroservo::io {

struct Home {
  enum class Kind { environment, source_tree, install };
  std::filesystem::path dir;  ///< absolute (given a readable /proc/self/exe)
  Kind kind = Kind::install;
  /// `dir` and how it was found, for messages: "/opt/ns/share/neuroservo (share/neuroservo
  /// beside /opt/ns/bin, the executable's folder)".
  std::string describe() const;
};

/// The running executable (/proc/self/exe, symlinks resolved); empty when it cannot be read.
std::filesystem::path executable_path();

/// The home for `env` (the value of NEUROSERVO_HOME, nullptr or "" when unset) and `executable`,
/// by the rules above; relative values of `env` are taken from the working directory.
Home find_home(const char* env, const std::filesystem::path& executable);
/// find_home($NEUROSERVO_HOME, executable_path()), looked up on every call (tests change it).
Home home();

/// `rel`, a path of the home's layout (e.g. "deploy/fastdds/profiles.xml"), inside `h`; in a
/// source tree presets/ and plot/ are common/snn/presets and tools/plot. Absolute paths as given.
std::string resolve_data(const std::string& rel, const Home& h);
/// resolve_data(rel, home()).
std::string resolve_data(const std::string& rel);

/// The end of an error about a default file that cannot be used: where it was looked for and how
/// to choose another, e.g. "the default, from the neuroservo home /w (the source tree of ...);
/// pass --rig FILE, or set NEUROSERVO_HOME to a folder laid out like share/neuroservo".
/// `override`: how the caller's user names another file ("pass --rig FILE", "set the key").
std::string default_hint(const std::string& override);

}  // namespace neuroservo::io
