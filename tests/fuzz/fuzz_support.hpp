#pragma once
/// @file fuzz_support.hpp
/// What every fuzz target shares: the input as a temporary file (for readers that take a path),
/// and the rule that a reader's only allowed failure is its documented, clear error. Any other
/// exception escaping the normal API is reported as a finding (abort), like a crash.
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <fstream>
#include <string>

namespace neuroservo::fuzz {

/// Writes the input to this process's temporary file `<tmp>/neuroservo_fuzz_<pid>.<ext>` (one
/// file, rewritten for every input) and returns its path.
inline std::string temp_file(const std::uint8_t* data, std::size_t size, const std::string& ext) {
  const char* dir = std::getenv("TMPDIR");
  const std::string path = std::string(dir && *dir ? dir : "/tmp") + "/neuroservo_fuzz_" +
                           std::to_string(::getpid()) + "." + ext;
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  f.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  return path;
}

/// An exception that is not the reader's documented error: a finding.
[[noreturn]] inline void finding(const std::exception& e) {
  std::fprintf(stderr, "fuzz finding: undocumented exception escaped: %s\n", e.what());
  std::abort();
}

}  // namespace neuroservo::fuzz
