#pragma once
// Test support: child processes with captured output, and cleanup of Fast DDS shared memory.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace neuroservo::testing {

inline std::string bin(const std::string& name) {
  return std::string(NEUROSERVO_BINARY_DIR) + "/bin/" + name;
}
inline std::string source(const std::string& rel) {
  return std::string(NEUROSERVO_SOURCE_DIR) + "/" + rel;
}

/// A DDS domain id of the running test case's own: `base` + the case's index in its suite. ctest
/// runs every case as its own process, up to -j at once; ids taken from the pid modulo a range can
/// collide (seen: two cases of one suite met on one domain), fixed per-case ids cannot. Each test
/// suite that uses DDS gets its own base (tests/README.md lists them).
inline int test_domain(int base) {
  const auto* ut = ::testing::UnitTest::GetInstance();
  const auto* suite = ut->current_test_suite();
  const auto* info = ut->current_test_info();
  int index = 0;
  if (suite && info) {
    for (int i = 0; i < suite->total_test_count(); ++i) {
      if (std::string(suite->GetTestInfo(i)->name()) == info->name()) index = i;
    }
  }
  return base + index;
}

/// A child process whose stdout+stderr go to a file; killed (SIGKILL) on destruction if running.
class Process {
 public:
  Process(std::vector<std::string> argv, std::map<std::string, std::string> env = {},
          std::string log = "")
      : log_(log.empty() ? std::filesystem::temp_directory_path() /
                               ("neuroservo-test-" + std::to_string(getpid()) + "-" +
                                std::to_string(counter()++) + ".log")
                         : std::filesystem::path(log)) {
    pid_ = fork();
    if (pid_ == 0) {
      prctl(PR_SET_PDEATHSIG, SIGKILL);
      const int fd = open(log_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      dup2(fd, 1);
      dup2(fd, 2);
      for (auto& [k, v] : env) setenv(k.c_str(), v.c_str(), 1);
      std::vector<char*> args;
      for (auto& a : argv) args.push_back(a.data());
      args.push_back(nullptr);
      execv(args[0], args.data());
      _exit(127);
    }
  }
  ~Process() {
    if (running()) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
    std::error_code ec;
    std::filesystem::remove(log_, ec);
  }
  Process(const Process&) = delete;
  Process& operator=(const Process&) = delete;

  pid_t pid() const { return pid_; }
  bool running() {
    if (status_) return false;
    int st = 0;
    if (waitpid(pid_, &st, WNOHANG) == pid_) {
      status_ = st;
      return false;
    }
    return true;
  }
  void signal(int sig) { kill(pid_, sig); }
  /// Waits for exit up to `timeout`; the raw wait status, or nullopt on time-out.
  std::optional<int> wait(std::chrono::milliseconds timeout) {
    const auto end = std::chrono::steady_clock::now() + timeout;
    while (running()) {
      if (std::chrono::steady_clock::now() > end) return std::nullopt;
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    return status_;
  }
  /// Exit code if it exited normally, -signal if killed, nullopt while running.
  std::optional<int> exit_code() {
    if (running()) return std::nullopt;
    if (WIFEXITED(*status_)) return WEXITSTATUS(*status_);
    return -WTERMSIG(*status_);
  }
  std::string output() const {
    std::ifstream in(log_);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  }

 private:
  static int& counter() {
    static int c = 0;
    return c;
  }
  std::filesystem::path log_;
  pid_t pid_ = -1;
  std::optional<int> status_;
};

/// The /dev/shm entries of the shared-memory ports of DDS domain `domain` that still exist. Fast
/// DDS names a port after its locator port (fastrtps_port<P>, with a sem.fastrtps_port<P>_mutex),
/// and every port of a domain lies in [7400 + 250·domain, 7400 + 250·(domain + 1)) (the RTPS
/// default port base and domain gain).
inline std::vector<std::filesystem::path> dds_shm_ports(int domain) {
  std::vector<std::filesystem::path> out;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator("/dev/shm", ec)) {
    std::string name = e.path().filename().string();
    if (name.rfind("sem.", 0) == 0) name = name.substr(4);
    if (name.rfind("fastrtps_port", 0) != 0) continue;
    const std::string digits = name.substr(13, name.find_first_not_of("0123456789", 13) - 13);
    if (digits.empty()) continue;
    const int port = std::stoi(digits);
    if (port >= 7400 + 250 * domain && port < 7400 + 250 * (domain + 1)) out.push_back(e.path());
  }
  return out;
}

/// Removes Fast DDS shared memory left by processes that no longer exist (a SIGKILLed service
/// cannot remove its own). `fastdds shm clean` (fastdds-tools) removes zombie segments but not,
/// in 2.9, the port files of a killed participant; those of this test's own domain are removed
/// here. Call it once every process and node of the domain is gone (a test's domain is its own:
/// test_domain). Our profiles turn data sharing off, so nothing else is left.
inline void clean_dds_shm(int domain) {
  if (std::system("fastdds shm clean > /dev/null 2>&1") != 0) {
    // Not fatal: the tool may be missing; the ports below are removed anyway.
  }
  std::error_code ec;
  for (const auto& p : dds_shm_ports(domain)) std::filesystem::remove(p, ec);
}

}  // namespace neuroservo::testing
