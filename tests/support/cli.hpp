#pragma once
// Runs the built `neuroservo` CLI as a user runs it (stdout and stderr together), for the tests
// of its sub-commands.
#include <sys/wait.h>

#include <cstdio>
#include <string>

namespace neuroservo::testing {

struct CliResult {
  int rc = -1;
  std::string output;  ///< stdout and stderr
};

/// `neuroservo ARGS` (ARGS as a shell would split them), from `cwd` when given.
inline CliResult run_neuroservo(const std::string& args, const std::string& cwd = "") {
  const std::string cmd = (cwd.empty() ? "" : "cd '" + cwd + "' && ") +
                          "'" NEUROSERVO_BINARY_DIR "/bin/neuroservo' " + args + " 2>&1";
  CliResult r;
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return {-1, "popen failed"};
  char buf[4096];
  std::size_t n;
  while ((n = fread(buf, 1, sizeof buf, p)) > 0) r.output.append(buf, n);
  const int st = pclose(p);
  r.rc = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return r;
}

}  // namespace neuroservo::testing
