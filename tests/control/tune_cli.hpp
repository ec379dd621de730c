#pragma once
// Test support for `neuroservo tune`: the built CLI (run_cli) run from the source root (the
// predictive stage reads the deployment files from there), temporary copies of the shipped gains
// file.
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>
#include <vector>

#include "../support/cli.hpp"

namespace neuroservo::control::test {

inline const std::string kSource = NEUROSERVO_SOURCE_DIR;
inline const std::string kShippedGains = kSource + "/config/control/gains.yaml";

using Cli = neuroservo::testing::CliResult;

inline Cli run_cli(const std::string& args) { return neuroservo::testing::run_neuroservo(args, kSource); }

inline std::string read_text(const std::string& path) {
  std::ifstream in(path);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

/// A copy of the shipped gains file, removed with the object.
class GainsCopy {
 public:
  explicit GainsCopy(const std::string& name)
      : path_(std::filesystem::temp_directory_path() /
              ("neuroservo_test_tune_" + name + "_" + std::to_string(::getpid()) + ".yaml")) {
    std::filesystem::copy_file(kShippedGains, path_,
                               std::filesystem::copy_options::overwrite_existing);
  }
  ~GainsCopy() {
    std::error_code ec;
    std::filesystem::remove(path_, ec);
  }
  std::string path() const { return path_.string(); }
  std::string text() const { return read_text(path()); }

 private:
  std::filesystem::path path_;
};

/// The lines of a gains file other than a stage's: its '# <stage>:' lines and the lines of the
/// keys it owns (a key's line and the more indented lines that continue it) are left out.
inline std::vector<std::string> lines_but(const std::string& text, const std::string& stage,
                                          const std::vector<std::string>& keys) {
  std::vector<std::string> out;
  std::istringstream in(text);
  bool in_key = false;
  for (std::string l; std::getline(in, l);) {
    if (in_key && l.rfind("    ", 0) == 0) continue;
    in_key = false;
    if (l.rfind("# " + stage + ":", 0) == 0) continue;
    for (const auto& k : keys)
      if (l.rfind("  " + k + ":", 0) == 0) in_key = true;
    if (!in_key) out.push_back(l);
  }
  return out;
}

}  // namespace neuroservo::control::test
