#include "launcher.hpp"

#include <neuroservo/io/config.hpp>
#include <neuroservo/io/runtime.hpp>

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <set>
#include <stdexcept>

namespace fs = std::filesystem;

namespace neuroservo::launch {

namespace {

std::string substitute(std::string s, const std::string& key, const std::string& value) {
  for (std::size_t pos; (pos = s.find(key)) != std::string::npos;) s.replace(pos, key.size(), value);
  return s;
}

std::string timestamp() {
  std::time_t t = std::time(nullptr);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y%m%d-%H%M%S", std::localtime(&t));
  return buf;
}

using Clock = std::chrono::steady_clock;

struct Running {
  const ServiceSpec* spec = nullptr;
  pid_t pid = -1;
  int out_fd = -1;
  std::string partial;
  std::ofstream log;
  int restarts = 0;
  bool done = false;          // exited and will not be restarted
  Clock::time_point restart_at{};
  bool waiting_restart = false;
  int last_status = 0;
};

std::string describe_status(int status) {
  if (WIFEXITED(status)) return "exit code " + std::to_string(WEXITSTATUS(status));
  if (WIFSIGNALED(status)) return std::string("signal ") + strsignal(WTERMSIG(status));
  return "status " + std::to_string(status);
}

bool failed(int status) { return !(WIFEXITED(status) && WEXITSTATUS(status) == 0); }

}  // namespace

LaunchSpec load_launch_file(const std::string& file, int override_domain) {
  auto cfg = io::ConfigReader::from_file(file);
  LaunchSpec spec;
  spec.file = file;
  spec.name = fs::path(file).stem().string();
  const std::string launch_dir = fs::absolute(fs::path(file)).parent_path().string();
  if (cfg.has("domain_id") || override_domain >= 0) {
    const int d = override_domain >= 0 ? override_domain
                                       : cfg.get<int>("domain_id", 0, io::in(0, 232));
    if (override_domain >= 0) cfg.raw("domain_id");
    spec.env["NEUROSERVO_DOMAIN_ID"] = std::to_string(d);
  }
  if (cfg.has("participant")) {
    spec.env["NEUROSERVO_DDS_PARTICIPANT"] =
        cfg.get_choice("participant", "neuroservo", {"neuroservo", "loopback", "lan", "lan_client"});
  }
  if (auto env = cfg.raw("env")) {
    if (!env->IsMap()) cfg.fail("env", "must be a map of NAME: value");
    for (const auto& kv : *env) {
      if (!kv.first.IsScalar() || !kv.second.IsScalar())  // a list or map: no variable's value
        cfg.fail("env", "must be a map of NAME: value (plain text both), got '" +
                            YAML::Dump(kv.first) + ": " + YAML::Dump(kv.second) + "'");
      spec.env[kv.first.Scalar()] = substitute(kv.second.Scalar(), "${LAUNCH_DIR}", launch_dir);
    }
  }
  spec.log_dir = substitute(cfg.get<std::string>("log_dir", ""), "${LAUNCH_DIR}", launch_dir);
  if (spec.log_dir.empty()) spec.log_dir = "runs/" + spec.name + "-" + timestamp() + "/logs";
  spec.stop_timeout_s = cfg.get_positive("stop_timeout_s", spec.stop_timeout_s);
  if (!cfg.has("services") || !cfg.node()["services"].IsSequence() ||
      cfg.node()["services"].size() == 0) {
    cfg.fail("services", "must be a non-empty list of services");
  }
  std::set<std::string> names;
  for (auto& s : cfg.list("services")) {
    ServiceSpec svc;
    svc.name = s.require<std::string>("name");
    if (svc.name.empty() || !names.insert(svc.name).second) {
      s.fail("name", "must be a unique, non-empty name, got '" + svc.name + "'");
    }
    svc.exec = s.require<std::string>("exec");
    for (auto& a : s.get<std::vector<std::string>>("args", {})) {
      svc.args.push_back(substitute(a, "${LAUNCH_DIR}", launch_dir));
    }
    svc.required = s.get<bool>("required", true);
    const auto r = s.get_choice("restart", "never", {"never", "on-failure", "always"});
    svc.restart = r == "never" ? Restart::Never : r == "always" ? Restart::Always : Restart::OnFailure;
    svc.max_restarts = s.get<int>("max_restarts", 3, io::in(0, 1000));
    svc.restart_delay_s = s.get_in("restart_delay_s", 0.5, 0.0, 3600.0);
    svc.main = s.get<bool>("main", false);
    svc.start_delay_s = s.get_in("start_delay_s", 0.0, 0.0, 3600.0);
    svc.host = s.get<std::string>("host", "");
    s.finish();
    spec.services.push_back(std::move(svc));
  }
  cfg.finish();
  return spec;
}

namespace {

class Launch {
 public:
  Launch(const LaunchSpec& spec, std::string self_dir, bool quiet)
      : spec_(spec), self_dir_(std::move(self_dir)), quiet_(quiet) {}

  int run() {
    fs::create_directories(spec_.log_dir);
    say("launch", "starting " + std::to_string(spec_.services.size()) + " services from " +
                      spec_.file + " (logs in " + spec_.log_dir + ")");
    running_.resize(spec_.services.size());
    const auto t0 = Clock::now();
    std::vector<bool> started(spec_.services.size(), false);
    int result = -1;
    std::string reason;
    while (result < 0) {
      const auto now = Clock::now();
      for (std::size_t i = 0; i < spec_.services.size(); ++i) {
        auto& r = running_[i];
        r.spec = &spec_.services[i];
        if (!started[i] && now - t0 >= seconds(r.spec->start_delay_s)) {
          started[i] = true;
          start(r);
        }
        if (r.waiting_restart && now >= r.restart_at) {
          r.waiting_restart = false;
          ++r.restarts;
          start(r);
        }
      }
      pump_output(50);
      if (io::shutdown_requested()) {
        reason = "stop requested";
        result = 0;
        break;
      }
      // Reap exited children and apply the policies.
      for (auto& r : running_) {
        if (r.pid <= 0) continue;
        int status = 0;
        if (waitpid(r.pid, &status, WNOHANG) != r.pid) continue;
        drain(r);
        r.pid = -1;
        r.last_status = status;
        const bool fail = failed(status);
        say("launch", r.spec->name + " exited (" + describe_status(status) + ")");
        if (r.spec->main) {
          result = fail ? 1 : 0;
          reason = "main service " + r.spec->name + " exited (" + describe_status(status) + ")";
          break;
        }
        const bool want = r.spec->restart == Restart::Always ||
                          (r.spec->restart == Restart::OnFailure && fail);
        if (want && r.restarts < r.spec->max_restarts) {
          r.waiting_restart = true;
          r.restart_at = Clock::now() + seconds(r.spec->restart_delay_s);
          say("launch", "restarting " + r.spec->name + " (" + std::to_string(r.restarts + 1) +
                            " of " + std::to_string(r.spec->max_restarts) + ")");
          continue;
        }
        r.done = true;
        if (r.spec->required) {
          result = 1;
          reason = "required service " + r.spec->name + " died (" + describe_status(status) +
                   (want ? ", restarts used up" : "") + ")";
          break;
        }
      }
      if (result < 0) {
        bool any_left = false;
        for (auto& r : running_) any_left |= (r.pid > 0 || r.waiting_restart || !r.done);
        if (!any_left) {
          result = 0;
          reason = "all services ended";
        }
      }
    }
    say("launch", reason + ": stopping all");
    const bool clean = stop_all();
    say("launch", std::string("stopped") + (clean ? "" : " (some services had to be killed)"));
    return result == 0 && !clean ? 1 : result;
  }

 private:
  static Clock::duration seconds(double s) {
    return std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(s));
  }

  std::string resolve(const std::string& exec) const {
    if (exec.find('/') != std::string::npos) return exec;
    const fs::path beside = fs::path(self_dir_) / exec;
    if (fs::exists(beside)) return beside.string();
    return exec;  // execvp searches $PATH
  }

  void start(Running& r) {
    int fds[2];
    if (pipe2(fds, O_CLOEXEC) != 0) throw std::runtime_error("pipe failed");
    const std::string path = resolve(r.spec->exec);
    std::vector<std::string> argv_s{path};
    argv_s.insert(argv_s.end(), r.spec->args.begin(), r.spec->args.end());
    const pid_t parent = getpid();
    const pid_t pid = fork();
    if (pid < 0) throw std::runtime_error("fork failed");
    if (pid == 0) {
      // Child: own process group (the launcher orders the shutdown), dies with the launcher.
      setpgid(0, 0);
      prctl(PR_SET_PDEATHSIG, SIGTERM);
      if (getppid() != parent) _exit(127);
      dup2(fds[1], STDOUT_FILENO);
      dup2(fds[1], STDERR_FILENO);
      signal(SIGINT, SIG_DFL);
      signal(SIGTERM, SIG_DFL);
      for (const auto& [k, v] : spec_.env) setenv(k.c_str(), v.c_str(), 1);
      for (const auto& [k, v] : r.spec->env) setenv(k.c_str(), v.c_str(), 1);
      std::vector<char*> argv;
      for (auto& a : argv_s) argv.push_back(a.data());
      argv.push_back(nullptr);
      execvp(argv[0], argv.data());
      std::fprintf(stderr, "cannot run '%s': %s\n", argv[0], std::strerror(errno));
      _exit(127);
    }
    close(fds[1]);
    fcntl(fds[0], F_SETFL, O_NONBLOCK);
    if (r.out_fd >= 0) close(r.out_fd);
    r.out_fd = fds[0];
    r.pid = pid;
    if (!r.log.is_open()) {
      r.log.open(fs::path(spec_.log_dir) / (r.spec->name + ".log"), std::ios::app);
    }
    std::string cmd = path;
    for (const auto& a : r.spec->args) cmd += " " + a;
    say("launch", "started " + r.spec->name + " (pid " + std::to_string(pid) + "): " + cmd);
  }

  void pump_output(int timeout_ms) {
    std::vector<pollfd> pfds;
    std::vector<Running*> owners;
    for (auto& r : running_) {
      if (r.out_fd >= 0) {
        pfds.push_back({r.out_fd, POLLIN, 0});
        owners.push_back(&r);
      }
    }
    if (pfds.empty()) {
      io::sleep_or_shutdown(std::chrono::milliseconds(timeout_ms));
      return;
    }
    if (poll(pfds.data(), pfds.size(), timeout_ms) <= 0) return;
    for (std::size_t i = 0; i < pfds.size(); ++i) {
      if (pfds[i].revents & (POLLIN | POLLHUP)) drain(*owners[i]);
    }
  }

  void drain(Running& r) {
    if (r.out_fd < 0) return;
    char buf[4096];
    for (;;) {
      const ssize_t n = read(r.out_fd, buf, sizeof buf);
      if (n > 0) {
        r.partial.append(buf, static_cast<std::size_t>(n));
        std::size_t pos;
        while ((pos = r.partial.find('\n')) != std::string::npos) {
          line(r, r.partial.substr(0, pos));
          r.partial.erase(0, pos + 1);
        }
        continue;
      }
      if (n == 0) {  // writer closed: the child is gone
        if (!r.partial.empty()) line(r, r.partial);
        r.partial.clear();
        close(r.out_fd);
        r.out_fd = -1;
      }
      break;  // EAGAIN: nothing more now
    }
  }

  void line(Running& r, const std::string& text) {
    if (r.log.is_open()) r.log << text << "\n" << std::flush;
    if (!quiet_) std::cout << "[" << r.spec->name << "] " << text << "\n" << std::flush;
  }

  void say(const std::string& who, const std::string& text) {
    std::cout << "[" << who << "] " << text << "\n" << std::flush;
  }

  bool stop_all() {
    for (auto& r : running_) {
      r.waiting_restart = false;
      if (r.pid > 0) kill(r.pid, SIGTERM);
    }
    const auto deadline = Clock::now() + seconds(spec_.stop_timeout_s);
    bool clean = true;
    for (;;) {
      bool left = false;
      for (auto& r : running_) {
        if (r.pid <= 0) continue;
        int status = 0;
        if (waitpid(r.pid, &status, WNOHANG) == r.pid) {
          drain(r);
          say("launch", r.spec->name + " stopped (" + describe_status(status) + ")");
          r.pid = -1;
        } else {
          left = true;
        }
      }
      if (!left) break;
      if (Clock::now() >= deadline) {
        for (auto& r : running_) {
          if (r.pid <= 0) continue;
          say("launch", r.spec->name + " did not stop within " +
                            std::to_string(spec_.stop_timeout_s) + " s: killing it");
          kill(-r.pid, SIGKILL);
          kill(r.pid, SIGKILL);
          waitpid(r.pid, nullptr, 0);
          r.pid = -1;
          clean = false;
        }
        break;
      }
      pump_output(20);
    }
    for (auto& r : running_) drain(r);
    return clean;
  }

  const LaunchSpec& spec_;
  std::string self_dir_;
  bool quiet_;
  std::vector<Running> running_;
};

}  // namespace

int run_launch(const LaunchSpec& spec, const std::string& self_dir, bool quiet) {
  io::install_signal_handlers();
  return Launch(spec, self_dir, quiet).run();
}

}  // namespace neuroservo::launch
