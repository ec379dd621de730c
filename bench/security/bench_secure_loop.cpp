/// bench_secure_loop: the loop's step time with DDS Security against without, in one run
/// (docs/security.md). Alternates `rounds` times a plain and a secure `neuroservo launch FILE`
/// (lockstep: a step is the whole loop's round trip), watching rig/truth with a participant of
/// its own (in the secure rounds with the episode monitor's credentials, which may read it), and
/// prints, per mode, the step time p50/p99 from the rig's source stamps, the steps and whether
/// how many episodes reached their goal (the monitor's summary) or stalled (still running after
/// --episode-timeout-s: stopped, their logs kept).
///   bench_secure_loop --creds DIR [--launch FILE] [--rounds N] [--domain D] [--keep-logs]
/// With NEUROSERVO_DDS_TRACE=1 and --keep-logs, bench/security/trace_pairs.py names, per episode,
/// the pairs of services whose handshake or endpoints never matched (docs/security.md).
#include <neuroservo/dds/node.hpp>
#include <neuroservo/loop/declaration.hpp>
#include <neuroservo/msgs/msgs.hpp>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <signal.h>
#include <sys/wait.h>
#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <thread>
#include <map>
#include <mutex>
#include <vector>

namespace dds = neuroservo::dds;
namespace msg = neuroservo::msg;
namespace fs = std::filesystem;

namespace {

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  const auto i = static_cast<std::size_t>(std::lround(p / 100.0 * (v.size() - 1)));
  return v[std::min(i, v.size() - 1)];
}

struct Round {
  std::vector<double> step_ms;
  std::size_t steps = 0;
  int exit_code = -1;
  bool goal = false;     ///< the episode monitor's summary says goal reached
  bool stalled = false;  ///< stopped by the bench after --episode-timeout-s
};

Round run_once(const std::string& neuroservo, const std::string& launch, int domain,
               const std::string& creds, const std::string& log_dir, double timeout_s) {
  const auto& truth = neuroservo::loop::Declaration::get().output("rig", "truth");
  std::mutex mutex;
  std::map<std::uint64_t, std::int64_t> stamps;  // step -> the rig's source stamp
  Round r;
  {
    dds::Node node("bench-observer", domain,
                   dds::NodeOptions{"", "loopback",
                                    creds.empty() ? "" : (fs::path(creds) / "episode_monitor").string()});
    dds::Reader<msg::RigTruth> reader(node, truth.topic, truth.qos,
                                      [&](const msg::RigTruth& t, const dds::SampleMeta& m) {
                                        std::lock_guard lock(mutex);
                                        stamps.emplace(t.header().step(), m.source_stamp_ns);
                                      });
    std::vector<std::string> args{neuroservo, "launch", launch, "--domain", std::to_string(domain),
                                  "--quiet", "--log-dir", log_dir};
    if (!creds.empty()) {
      args.push_back("--secure");
      args.push_back(creds);
    }
    const pid_t pid = fork();
    if (pid == 0) {
      std::vector<char*> argv;
      for (auto& a : args) argv.push_back(a.data());
      argv.push_back(nullptr);
      const int devnull = ::open("/dev/null", O_WRONLY);
      dup2(devnull, 1);
      execv(argv[0], argv.data());
      _exit(127);
    }
    int status = 0;
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
    while (waitpid(pid, &status, WNOHANG) != pid) {
      if (!r.stalled && std::chrono::steady_clock::now() > end) {
        r.stalled = true;  // the launch stops its services on SIGTERM
        kill(pid, SIGTERM);
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }
  {
    std::ifstream in(fs::path(log_dir) / "episode_monitor.log");
    std::stringstream ss;
    ss << in.rdbuf();
    r.goal = !r.stalled && r.exit_code == 0 &&
             ss.str().find("\"goal_reached\":true") != std::string::npos;
  }
  std::lock_guard lock(mutex);
  r.steps = stamps.size();
  for (auto it = stamps.begin(); it != stamps.end(); ++it) {
    auto next = std::next(it);
    if (next == stamps.end() || next->first != it->first + 1) continue;  // consecutive steps only
    r.step_ms.push_back(static_cast<double>(next->second - it->second) / 1e6);
  }
  return r;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"The loop's step time with DDS Security against without, alternating in one run"};
  std::string creds, launch, neuroservo;
  int rounds = 3, domain = 70;
  double timeout_s = 180;
  bool keep_logs = false;
  app.add_option("--creds", creds, "credentials of deploy/security/make-credentials for FILE")
      ->required()
      ->check(CLI::ExistingDirectory);
  app.add_option("--launch", launch, "launch file (default deploy/teacher.yaml of the source tree, the teacher loop)");
  app.add_option("--neuroservo", neuroservo, "the neuroservo CLI (default: beside this binary)");
  app.add_option("--rounds", rounds, "plain + secure episodes, alternating")
      ->check(CLI::Range(1, 100))
      ->capture_default_str();
  app.add_option("--domain", domain, "DDS domain of the runs")->check(CLI::Range(0, 232))->capture_default_str();
  app.add_option("--episode-timeout-s", timeout_s,
                 "an episode still running after this long is stopped and counted as stalled")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_flag("--keep-logs", keep_logs,
               "keep every episode's service logs (by default only when an episode stalled)");
  CLI11_PARSE(app, argc, argv);
  const fs::path self = fs::read_symlink("/proc/self/exe");
  if (neuroservo.empty()) neuroservo = (self.parent_path() / "neuroservo").string();
  if (launch.empty()) launch = std::string(NEUROSERVO_SOURCE_DIR) + "/deploy/teacher.yaml";
  const fs::path logs = fs::temp_directory_path() / ("bench-secure-" + std::to_string(getpid()));
  std::map<std::string, Round> total;
  std::map<std::string, int> goals, stalls;
  for (int i = 0; i < rounds; ++i) {
    for (const std::string mode : {"plain", "secure"}) {
      Round r = run_once(neuroservo, launch, domain, mode == "secure" ? creds : "",
                         (logs / (mode + std::to_string(i))).string(), timeout_s);
      auto& t = total[mode];
      t.step_ms.insert(t.step_ms.end(), r.step_ms.begin(), r.step_ms.end());
      t.steps += r.steps;
      goals[mode] += r.goal;
      stalls[mode] += r.stalled;
      std::cerr << mode << " round " << i << ": " << r.steps << " steps, launch exit "
                << r.exit_code << (r.goal ? ", goal reached" : ", goal NOT reached")
                << (r.stalled ? ", stalled: stopped" : "") << ", step p50 "
                << percentile(r.step_ms, 50) << " ms\n";
    }
  }
  // A participant that did not end cleanly leaves its shared-memory ports (SPEC §9).
  dds::remove_shm_ports(domain);
  if (keep_logs) std::cerr << "logs of every episode kept in " << logs << "\n";
  else if (stalls["plain"] + stalls["secure"] == 0) fs::remove_all(logs);
  else std::cerr << "logs of the stalled episodes kept in " << logs << "\n";
  nlohmann::json out;
  for (const auto& [mode, t] : total) {
    out[mode] = {{"episodes", rounds},
                 {"goal_reached", goals[mode]},
                 {"stalled", stalls[mode]},
                 {"steps", t.steps},
                 {"step_ms_p50", percentile(t.step_ms, 50)},
                 {"step_ms_p99", percentile(t.step_ms, 99)},
                 {"step_ms_mean", t.step_ms.empty() ? NAN : [&] {
                    double s = 0;
                    for (double v : t.step_ms) s += v;
                    return s / t.step_ms.size();
                  }()}};
  }
  out["secure_over_plain_p50"] = out["secure"]["step_ms_p50"].get<double>() /
                                 out["plain"]["step_ms_p50"].get<double>();
  out["secure_over_plain_p99"] = out["secure"]["step_ms_p99"].get<double>() /
                                 out["plain"]["step_ms_p99"].get<double>();
  std::cout << out.dump(2) << "\n";
  return goals["plain"] == rounds && goals["secure"] == rounds ? 0 : 1;
}
