/// `neuroservo bench loop`: the latency of the multi-process loop in real time (issue 11,
/// deliverable 5). It writes a launch file of the declared loop (loop::Declaration: every
/// non-optional node, as many pfc_predict members as pfc_summary's `members`), the rig in
/// real-time mode, runs it with `neuroservo launch`, and reads every per-step topic of the loop
/// on its own participant. From the headers' stamps it gives per hop (a node's per-step input to
/// its output, as declared) and end to end (the rig's frames to the gateway's command) p50, p99
/// and max, splits the end-to-end time into the publishing side, DDS and the nodes, and counts
/// the commands that missed their period. Writes DIR/summary.json and prints a table.
#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>
#include <mutex>
#include <optional>
#include <sstream>
#include <thread>

#include <nlohmann/json.hpp>

#include "command.hpp"
#include "neuroservo/dds/node.hpp"
#include "neuroservo/dds/raw.hpp"
#include "neuroservo/evaluation/config.hpp"
#include "neuroservo/io/config.hpp"
#include "neuroservo/io/home.hpp"
#include "neuroservo/loop/declaration.hpp"
#include "neuroservo/msgs/schemas.hpp"
#include "neuroservo/service/service.hpp"
#include "neuroservo/regions/service_config.hpp"
#include "neuroservo/sim/rig_service.hpp"

namespace neuroservo::cli {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;
using Clock = std::chrono::steady_clock;

struct BenchLoopOptions {
  std::string backends = "teacher";
  std::string config;  ///< the regions' config folder (default deploy/config/<backends>)
  std::string rig;     ///< default deploy/config/teacher/rig.yaml
  long long steps = 1200;
  long long warmup = 20;
  /// > 0: run until this many measured steps have their command, the rig unbounded (an event to
  /// wait for, not a time: what the test uses on a loaded machine); `steps` is then unused.
  long long commands = 0;
  int domain = -1;
  std::string participant = "loopback";
  std::string out;
  double startup_timeout_s = 120;
  int reader_nice = -10;  ///< niceness of the bench's own DDS threads (the loop's stay as they are)
};

volatile sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }

std::string self_exe() {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (ec) throw std::runtime_error("cannot read /proc/self/exe: " + ec.message());
  return exe.string();
}

std::string timestamp() {
  std::time_t t = std::time(nullptr);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y%m%d-%H%M%S", std::localtime(&t));
  return buf;
}

double load_1min() {
  double l[1] = {NAN};
  return getloadavg(l, 1) == 1 ? l[0] : NAN;
}

/// CPU time (user + system) of every process of the launch, by executable: the processes whose
/// environment has NEUROSERVO_DOMAIN_ID=domain (the launcher exports it to each service).
std::map<std::string, std::pair<double, int>> cpu_by_executable(int domain) {
  std::map<std::string, std::pair<double, int>> out;  // seconds, processes
  const std::string want = "NEUROSERVO_DOMAIN_ID=" + std::to_string(domain);
  const double tick = double(sysconf(_SC_CLK_TCK));
  std::error_code ec;
  for (const auto& e : fs::directory_iterator("/proc", ec)) {
    const std::string pid = e.path().filename().string();
    if (pid.find_first_not_of("0123456789") != std::string::npos) continue;
    std::ifstream env(e.path() / "environ", std::ios::binary);
    std::string var;
    bool ours = false;
    while (std::getline(env, var, '\0'))
      if (var == want) ours = true;
    if (!ours) continue;
    std::ifstream statf(e.path() / "stat");
    std::string stat((std::istreambuf_iterator<char>(statf)), {});
    const auto close = stat.rfind(')');
    const auto open_ = stat.find('(');
    if (close == std::string::npos || open_ == std::string::npos) continue;
    std::istringstream rest(stat.substr(close + 2));
    std::string f;
    double utime = 0, stime = 0;
    for (int i = 3; i <= 15 && rest >> f; ++i) {  // fields 14, 15: utime, stime
      if (i == 14) utime = std::stod(f);
      if (i == 15) stime = std::stod(f);
    }
    std::error_code ec2;
    const std::string exe = fs::read_symlink(e.path() / "exe", ec2).filename().string();
    if (ec2 || exe == "neuroservo") continue;  // the launcher (and a bench of another domain)
    auto& [sec, n] = out[exe];
    sec += (utime + stime) / tick;
    ++n;
  }
  return out;
}

/// One sample seen by the bench's reader of a loop topic.
struct Seen {
  std::int64_t stamp_ns = 0;    ///< header: when the publisher made the message
  std::int64_t written_ns = 0;  ///< DDS source timestamp: when it was handed to DDS
  std::int64_t arrived_ns = 0;  ///< when the bench's reader took it (CLOCK_REALTIME)
  std::string source;
  bool safe_stop = false;  ///< gateway/command only
};

/// The header of a message of idl/ from its CDR payload (little or big endian): step, stamp,
/// source; nullopt when too short.
std::optional<std::tuple<std::uint64_t, std::int64_t, std::string, std::size_t>> header_of(
    const std::vector<std::uint8_t>& d) {
  if (d.size() < 24) return std::nullopt;
  const bool little = (d[1] & 1) != 0;
  auto u = [&](std::size_t at, int n) {
    std::uint64_t v = 0;
    for (int i = 0; i < n; ++i) v |= std::uint64_t(d[at + (little ? i : n - 1 - i)]) << (8 * i);
    return v;
  };
  const std::uint64_t step = u(4, 8);
  const auto stamp = static_cast<std::int64_t>(u(12, 8));
  const std::size_t len = u(20, 4);  // the string's length, its NUL included
  if (24 + len > d.size() || len == 0) return std::nullopt;
  std::string source(reinterpret_cast<const char*>(d.data()) + 24, len - 1);
  std::size_t end = 24 + len;  // offset after the header, in the payload (encapsulation first)
  return std::make_tuple(step, stamp, std::move(source), end);
}

/// What the readers collected: per topic, per step, every sample (one per source).
struct Collected {
  std::mutex mutex;
  std::map<std::string, std::map<std::uint64_t, std::vector<Seen>>> by_topic;
  std::uint64_t last_frame_step = 0;
  long long frames = 0;
  std::uint64_t warmup = 0;     ///< commands of steps before this one are not counted below
  long long commanded = 0;      ///< measured steps with a command
  std::uint64_t last_commanded = 0;
};

struct Stats {
  std::size_t count = 0;
  double p50 = NAN, p99 = NAN, max = NAN;
};
Stats stats_of(std::vector<double> v) {
  Stats s;
  s.count = v.size();
  if (v.empty()) return s;
  std::sort(v.begin(), v.end());
  // Nearest rank: the smallest value with at least q of the samples at or below it.
  auto rank = [&](double q) {
    const auto i = static_cast<std::size_t>(std::ceil(q * double(v.size())));
    return v[std::min(v.size() - 1, i == 0 ? 0 : i - 1)];
  };
  s.p50 = rank(0.50);
  s.p99 = rank(0.99);
  s.max = v.back();
  return s;
}
json to_json(const Stats& s) {
  auto num = [](double x) { return std::isfinite(x) ? json(x) : json(nullptr); };
  return {{"count", s.count}, {"p50_ms", num(s.p50)}, {"p99_ms", num(s.p99)}, {"max_ms", num(s.max)}};
}

/// A hop: a node's per-step input topic to its output topic, as the declaration binds them.
struct Hop {
  std::string node, from, to;
};

/// The hops of the loop: for every non-optional node but the rig (whose input, the command, is the
/// previous step's), each per-step (not latched) input to each output, in the loop's step order.
std::vector<Hop> declared_hops(const loop::Declaration& decl) {
  std::vector<Hop> hops;
  for (const auto& name : decl.step_order()) {
    if (name == "rig") continue;
    const auto& n = decl.node(name);
    for (const auto& in : n.inputs) {
      if (decl.topic(in.topic).qos == "latched") continue;
      for (const auto& out : n.outputs) hops.push_back({n.name, in.topic, out.topic});
    }
  }
  return hops;
}

const loop::Node& writer_of(const loop::Declaration& decl, const std::string& topic) {
  for (const auto& n : decl.nodes())
    if (!n.optional)
      for (const auto& o : n.outputs)
        if (o.topic == topic) return n;
  throw std::logic_error("bench loop: no node of the loop writes " + topic);
}

std::string num_str(double v, int prec = 1) {
  if (!std::isfinite(v)) return "-";
  std::ostringstream s;
  s << std::fixed << std::setprecision(prec) << v;
  return s.str();
}

int run_bench_loop(const BenchLoopOptions& o) {
  if (std::find(evaluation::kBackends.begin(), evaluation::kBackends.end(), o.backends) ==
      evaluation::kBackends.end())
    throw std::invalid_argument("--backends: '" + o.backends + "' (teacher or snn)");
  if (o.steps < 1) throw std::invalid_argument("--steps: must be >= 1");
  if (o.warmup < 0) throw std::invalid_argument("--warmup: must be >= 0");
  const auto& decl = loop::Declaration::get();
  const std::string teacher_dir = io::resolve_data("deploy/config/teacher");
  // Absolute paths: the launch file names them, and the launcher and services may resolve a
  // relative one against another folder.
  const std::string region_dir = fs::absolute(
      o.config.empty() ? io::resolve_data("deploy/config/" + o.backends) : o.config).string();
  if (!fs::is_directory(region_dir))
    throw std::runtime_error("--config: '" + region_dir + "' is not a folder (the regions' configs)");
  const std::string rig_file = o.rig.empty() ? teacher_dir + "/rig.yaml" : fs::absolute(o.rig).string();
  const std::string gateway_file = teacher_dir + "/gateway.yaml";
  const std::string rules_file = teacher_dir + "/episode_monitor.yaml";
  for (const auto& f : {rig_file, gateway_file, rules_file})
    if (!fs::is_regular_file(f)) throw std::runtime_error("no such file: " + f);
  double period_s = 0;
  {
    auto rc = io::ConfigReader::from_file(rig_file);
    period_s = sim::load_rig_service_config(rc).period_s;
  }
  int members = 0;
  for (const auto& n : decl.nodes()) {
    if (!n.region) continue;
    const fs::path f = fs::path(region_dir) / (n.name + ".yaml");
    if (!fs::is_regular_file(f))
      throw std::runtime_error("--config: no " + f.string() + " (every region's file is needed)");
    if (n.name == "pfc_summary") {
      auto rc = io::ConfigReader::from_file(f.string());
      members = regions::load_prediction_summary_config(rc).params.expected_members;
    }
  }
  const int domain = service::resolve_domain(o.domain);
  const fs::path out = fs::absolute(
      o.out.empty() ? fs::path("runs") / ("bench-loop-" + o.backends + "-" + timestamp()) : fs::path(o.out));
  fs::create_directories(out / "logs");

  // The launch file: every non-optional node of the declaration, the rig last (it waits for the
  // goal's readers and for this bench's rig/truth reader, then runs warmup + steps + 2 steps: the
  // last two let the commands of the measured steps arrive before the launch stops).
  const long long rig_steps = o.commands > 0 ? 0 : o.warmup + o.steps + 2;
  int goal_readers = 0;
  for (const auto& n : decl.nodes())
    if (!n.optional && n.name != "rig")
      for (const auto& in : n.inputs) goal_readers += in.topic == decl.output("rig", "goal").topic;
  const fs::path launch_file = out / "launch.yaml";
  {
    std::ofstream f(launch_file);
    auto q = [](const std::string& s) { return json(s).dump(); };  // a YAML double-quoted string
    f << "# Written by neuroservo bench loop (--backends " << o.backends << ")\n"
      << "domain_id: " << domain << "\nparticipant: " << q(o.participant)
      << "\nlog_dir: " << q((out / "logs").string()) << "\nstop_timeout_s: 5\nservices:\n";
    for (const auto& n : decl.nodes()) {
      if (n.optional || n.name == "rig") continue;
      const std::string cfg = n.region ? (fs::path(region_dir) / (n.name + ".yaml")).string()
                                       : teacher_dir + "/" + n.name + ".yaml";
      for (int m = 0; m < (n.member ? members : 1); ++m) {
        f << "  - name: " << n.name << (n.member ? "_" + std::to_string(m) : "") << "\n"
          << "    exec: " << q(n.executable) << "\n    args: [--config, " << q(cfg);
        if (n.member) f << ", --member, \"" << m << "\"";
        f << "]\n";
      }
    }
    f << "  - name: rig\n    exec: " << q(decl.node("rig").executable) << "\n    args: [--config, "
      << q(rig_file) << ", --mode, realtime, --steps, \"" << rig_steps
      << "\", --episodes, \"0\", --episode-rules, " << q(rules_file) << ", --wait-goal-readers, \""
      << goal_readers << "\", --wait-readers, \"1\"]\n    main: true\n    start_delay_s: 1.0\n";
  }

  // The bench's readers: every per-step topic a hop reads or writes, and rig/truth (so the rig's
  // --wait-readers holds step 0 until this participant is matched).
  const auto hops = declared_hops(decl);
  std::vector<std::string> topics;
  for (const auto& h : hops)
    for (const auto& t : {h.from, h.to})
      if (std::find(topics.begin(), topics.end(), t) == topics.end()) topics.push_back(t);
  const std::string frames_topic = decl.output("rig", "frames").topic;
  const std::string command_topic = decl.output("gateway", "command").topic;
  // The bench's readers stand in for the nodes' readers: on a loaded machine a reader at the
  // default priority takes its samples late (seen: after the downstream node had published, in
  // most hops at load 20), which inflates the DDS part. Linux's niceness is per thread and
  // inherited by the threads a thread creates, so set it before the participant exists; the
  // launch gets the original back.
  errno = 0;
  const int original_nice = getpriority(PRIO_PROCESS, 0);
  bool reniced = false;
  if (o.reader_nice != original_nice) {
    reniced = setpriority(PRIO_PROCESS, 0, o.reader_nice) == 0;
    if (!reniced)
      std::cerr << "bench loop: warning: cannot set the bench's niceness to " << o.reader_nice << " ("
                << std::strerror(errno) << "): its readers run at " << original_nice << "\n";
  }
  Collected seen;
  seen.warmup = static_cast<std::uint64_t>(o.warmup);
  auto node = std::make_unique<dds::Node>("bench-loop", domain, dds::NodeOptions{"", o.participant});
  std::vector<dds::RawReader> readers;
  for (const auto& name : topics) {
    const auto& t = decl.topic(name);
    const bool is_frames = name == frames_topic, is_command = name == command_topic;
    readers.emplace_back(
        *node, t.name, std::string(msgs::omgidl_schema(t.message).type_name), t.qos,
        [&seen, name, is_frames, is_command](dds::RawSample& s, const dds::SampleMeta& meta) {
          auto h = header_of(s.bytes);
          if (!h) return;
          auto& [step, stamp, source, end] = *h;
          Seen v{stamp, meta.source_stamp_ns, meta.receive_stamp_ns, source, false};
          if (is_command) {
            // Command: header, then the mode (an enum, 4-byte aligned after the encapsulation).
            std::size_t at = 4 + ((end - 4 + 3) / 4) * 4;
            if (at + 4 <= s.bytes.size()) {
              const bool little = (s.bytes[1] & 1) != 0;
              std::uint32_t mode = 0;
              for (int i = 0; i < 4; ++i)
                mode |= std::uint32_t(s.bytes[at + (little ? i : 3 - i)]) << (8 * i);
              v.safe_stop = mode != 0;  // COMMAND_DRIVE is the enum's first value
            }
          }
          std::lock_guard lock(seen.mutex);
          auto& samples = seen.by_topic[name][step];
          for (const auto& w : samples)
            if (w.source == v.source) return;  // a re-published step: its first sample counts
          samples.push_back(std::move(v));
          if (is_command && samples.size() == 1 && step >= seen.warmup) {
            ++seen.commanded;
            seen.last_commanded = std::max(seen.last_commanded, step);
          }
          if (is_frames) {
            ++seen.frames;
            seen.last_frame_step = std::max(seen.last_frame_step, step);
          }
        },
        dds::StatusHooks{}, false);
  }
  const auto& truth_topic = decl.topic(decl.output("rig", "truth").topic);
  dds::RawReader truth_reader(*node, truth_topic.name,
                              std::string(msgs::omgidl_schema(truth_topic.message).type_name),
                              truth_topic.qos, [](dds::RawSample&, const dds::SampleMeta&) {},
                              dds::StatusHooks{}, false);

  // The launch, in its own process (forking after DDS started its threads is safe only when the
  // child execs at once, as here).
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  const std::string exe = self_exe();
  const std::string launch_log = (out / "launch.log").string();
  std::vector<std::string> argv{exe, "launch", launch_file.string(), "--quiet"};
  const pid_t pid = fork();
  if (pid < 0) throw std::runtime_error("fork failed: " + std::string(std::strerror(errno)));
  if (pid == 0) {
    prctl(PR_SET_PDEATHSIG, SIGTERM);  // the launcher stops its services when the bench dies
    if (reniced) setpriority(PRIO_PROCESS, 0, original_nice);
    const int fd = open(launch_log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd >= 0) {
      dup2(fd, 1);
      dup2(fd, 2);
    }
    std::vector<char*> args;
    for (auto& a : argv) args.push_back(a.data());
    args.push_back(nullptr);
    execv(args[0], args.data());
    _exit(127);
  }
  std::cout << "bench loop: " << o.backends << " backends (" << region_dir << "), period "
            << period_s * 1e3 << " ms, " << o.warmup << " warm-up + "
            << (o.commands > 0 ? "steps until " + std::to_string(o.commands) + " commands"
                               : std::to_string(o.steps) + " measured steps")
            << ", domain " << domain << ", output " << out.string() << std::endl;

  const auto t0 = Clock::now();
  auto last_progress = t0, last_load = t0, last_advance = t0, last_command = t0;
  std::vector<double> loads{load_1min()};
  long long last_frames = 0, last_commanded = 0;
  // CPU time of the launch's processes: a sample once the warm-up is over, then every 5 s; the
  // difference over the frames in between is each service's CPU time per step, the compute
  // without the waiting for a core that the stamps also hold.
  std::optional<std::pair<long long, std::map<std::string, std::pair<double, int>>>> cpu_first,
      cpu_last;
  std::uint64_t end_step = static_cast<std::uint64_t>(o.warmup + o.steps);  // measured: [warmup, end)
  int status = 0;
  bool exited = false;
  std::string failure;
  while (true) {
    if (waitpid(pid, &status, WNOHANG) == pid) {
      exited = true;
      break;
    }
    if (g_stop) {
      failure = "stopped by a signal";
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    const auto now = Clock::now();
    long long frames, commanded;
    std::uint64_t last_step, commanded_step;
    {
      std::lock_guard lock(seen.mutex);
      frames = seen.frames;
      last_step = seen.last_frame_step;
      commanded = seen.commanded;
      commanded_step = seen.last_commanded;
    }
    if (commanded != last_commanded) {
      last_commanded = commanded;
      last_command = now;
    }
    if (o.commands > 0 && commanded >= o.commands) {
      end_step = commanded_step + 1;  // the steps after it may still have their commands coming
      break;
    }
    if (o.commands > 0 && frames > 0 && now - last_command > std::chrono::seconds(60)) {
      failure = "no new command for 60 s (" + std::to_string(commanded) + " of " +
                std::to_string(o.commands) + ")";
      break;
    }
    if (frames != last_frames) {
      last_frames = frames;
      last_advance = now;
    }
    if (!cpu_first && last_step >= static_cast<std::uint64_t>(o.warmup)) {
      cpu_first.emplace(frames, cpu_by_executable(domain));
    }
    if (now - last_load >= std::chrono::seconds(5)) {
      loads.push_back(load_1min());
      last_load = now;
      if (cpu_first) {
        // Kept only while every process of the first sample runs (the rig ends the launch first).
        auto now_cpu = cpu_by_executable(domain);
        bool all = true;
        for (const auto& [exe, v] : cpu_first->second)
          all = all && now_cpu.count(exe) && now_cpu[exe].second == v.second;
        if (all) cpu_last.emplace(frames, std::move(now_cpu));
      }
    }
    if (frames == 0 && now - t0 > std::chrono::duration<double>(o.startup_timeout_s)) {
      failure = "no frame within " + num_str(o.startup_timeout_s, 0) + " s of the start";
      break;
    }
    if (frames > 0 && now - last_advance > std::chrono::seconds(30)) {
      failure = "no new frame for 30 s (after step " + std::to_string(last_step) + ")";
      break;
    }
    if (now - last_progress >= std::chrono::seconds(10)) {
      last_progress = now;
      std::cout << "bench loop: step " << last_step << " of "
                << (o.commands > 0 ? std::to_string(o.commands) + " commands" : std::to_string(rig_steps))
                << ", " << commanded << " commanded, "
                << num_str(std::chrono::duration<double>(now - t0).count(), 0) << " s, load "
                << num_str(load_1min(), 2) << std::endl;
    }
  }
  if (!exited) {
    kill(pid, SIGINT);
    for (int i = 0; i < 300 && !exited; ++i) {  // the launcher's stop_timeout_s is 5 s
      if (waitpid(pid, &status, WNOHANG) == pid) exited = true;
      else std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    if (!exited) {
      kill(pid, SIGKILL);
      waitpid(pid, &status, 0);
    }
  }
  readers.clear();
  truth_reader = {};
  node.reset();
  // Every participant of the domain is gone: their shared-memory port files can go too.
  dds::remove_shm_ports(domain);
  loads.push_back(load_1min());
  const int launch_rc = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  // Stopped by the bench (--commands): the launcher's status of a requested stop is 0 too.
  if (failure.empty() && launch_rc != 0)
    failure = "the launch exited with status " + std::to_string(launch_rc);

  // --- analysis -------------------------------------------------------------------------------
  std::lock_guard lock(seen.mutex);
  auto& by = seen.by_topic;
  const auto& frames = by[frames_topic];
  const std::uint64_t first = static_cast<std::uint64_t>(o.warmup),
                      last = end_step;  // [first, last)
  auto measured = [&](std::uint64_t k) { return k >= first && k < last && frames.count(k); };
  // The upstream sample a downstream one waited for: of step k on `topic`, the last to arrive.
  auto last_arrival = [&](const std::string& topic, std::uint64_t k) -> const Seen* {
    auto t = by.find(topic);
    if (t == by.end()) return nullptr;
    auto s = t->second.find(k);
    if (s == t->second.end() || s->second.empty()) return nullptr;
    return &*std::max_element(s->second.begin(), s->second.end(),
                              [](const Seen& a, const Seen& b) { return a.arrived_ns < b.arrived_ns; });
  };
  auto ms = [](std::int64_t ns) { return double(ns) * 1e-6; };
  json hops_json = json::array();
  struct HopRow {
    Hop hop;
    Stats total, dds;
  };
  std::vector<HopRow> rows;
  for (const auto& h : hops) {
    std::vector<double> total, dds_ms;
    for (const auto& [k, downs] : by[h.to]) {
      if (!measured(k)) continue;
      const Seen* up = last_arrival(h.from, k);
      if (!up) continue;
      for (const auto& d : downs) {
        total.push_back(ms(d.stamp_ns - up->stamp_ns));
        dds_ms.push_back(ms(up->arrived_ns - up->written_ns));
      }
    }
    rows.push_back({h, stats_of(total), stats_of(dds_ms)});
    json j = to_json(rows.back().total);
    j["node"] = h.node;
    j["from"] = h.from;
    j["to"] = h.to;
    j["dds_of_upstream"] = to_json(rows.back().dds);
    hops_json.push_back(j);
  }
  // End to end, and its split along the critical path: from the command back to the frame, each
  // node's per-step input that arrived last (at the bench's reader) is the one it waited for.
  std::vector<double> e2e, e2e_less_publishing;
  double sum_e2e = 0, sum_pub = 0, sum_dds = 0, sum_node = 0;
  std::map<std::string, int> path_counts;
  long long expected = 0, none = 0, late = 0, safe_stops = 0;
  // Critical-path hops where the node's output is stamped before the bench's reader took its
  // input: the bench's reader lagged the node's, so that hop's DDS part is overstated.
  long long bench_lagged = 0, path_hops = 0;
  std::ofstream steps_csv(out / "steps.csv");
  steps_csv << "step,end_to_end_ms,publish_ms,dds_ms,node_ms,missed,safe_stop,critical_path\n";
  for (const auto& [k, fs_] : frames) {
    if (!measured(k)) continue;
    ++expected;
    const Seen& frame = fs_.front();
    const Seen* cmd = last_arrival(command_topic, k);
    if (!cmd) {
      ++none;
      continue;
    }
    if (cmd->safe_stop) ++safe_stops;
    // Missed its period: the rig's next frame was made before the command (the rig applies the
    // commands it holds when it makes a frame), or a period after this frame when none followed.
    auto nf = frames.find(k + 1);
    const std::int64_t due =
        nf != frames.end() ? nf->second.front().stamp_ns : frame.stamp_ns + std::int64_t(period_s * 1e9);
    const bool is_late = cmd->stamp_ns > due;
    if (is_late) ++late;
    e2e.push_back(ms(cmd->stamp_ns - frame.stamp_ns));
    double pub = 0, dds_t = 0, node_t = 0;
    std::string path = command_topic;
    const Seen* down = cmd;
    std::string topic = command_topic;
    bool complete = true;
    while (topic != frames_topic) {
      const auto& n = writer_of(decl, topic);
      const Seen* up = nullptr;
      std::string up_topic;
      for (const auto& in : n.inputs) {
        if (decl.topic(in.topic).qos == "latched") continue;
        const Seen* s = last_arrival(in.topic, k);
        if (s && (!up || s->arrived_ns > up->arrived_ns)) up = s, up_topic = in.topic;
      }
      if (!up) {
        complete = false;
        break;
      }
      node_t += ms(down->stamp_ns - up->arrived_ns);
      ++path_hops;
      if (down->stamp_ns < up->arrived_ns) ++bench_lagged;
      dds_t += ms(up->arrived_ns - up->written_ns);
      pub += ms(up->written_ns - up->stamp_ns);
      path = up_topic + " > " + path;
      down = up;
      topic = up_topic;
    }
    if (!complete) continue;
    ++path_counts[path];
    e2e_less_publishing.push_back(ms(cmd->stamp_ns - frame.stamp_ns) - pub);
    steps_csv << k << ',' << ms(cmd->stamp_ns - frame.stamp_ns) << ',' << pub << ',' << dds_t << ','
              << node_t << ',' << int(is_late) << ',' << int(cmd->safe_stop) << ",\"" << path
              << "\"\n";
    sum_e2e += ms(cmd->stamp_ns - frame.stamp_ns);
    sum_pub += pub;
    sum_dds += dds_t;
    sum_node += node_t;
  }
  const Stats e2e_stats = stats_of(e2e);
  double load_mean = 0;
  int load_n = 0;
  for (double l : loads)
    if (std::isfinite(l)) load_mean += l, ++load_n;
  load_mean = load_n ? load_mean / load_n : NAN;

  json summary;
  summary["backends"] = o.backends;
  summary["config"] = region_dir;
  summary["rig"] = rig_file;
  summary["period_ms"] = period_s * 1e3;
  summary["warmup_steps"] = o.warmup;
  summary["steps"] = o.commands > 0 ? json(nullptr) : json(o.steps);
  summary["until_commands"] = o.commands > 0 ? json(o.commands) : json(nullptr);
  summary["measured_steps"] = {first, last};
  summary["members"] = members;
  summary["bench_reader_nice"] = reniced ? o.reader_nice : original_nice;
  summary["domain"] = domain;
  summary["launch"] = launch_file.string();
  summary["launch_exit_status"] = launch_rc;
  summary["error"] = failure.empty() ? json(nullptr) : json(failure);
  summary["load_average_1min"] = {{"start", loads.front()}, {"end", loads.back()}, {"mean", load_mean},
                                  {"samples", load_n}};
  summary["hops"] = hops_json;
  json cpu = json::object();
  if (cpu_first && cpu_last && cpu_last->first > cpu_first->first) {
    const double steps = double(cpu_last->first - cpu_first->first);
    for (const auto& [exe, v] : cpu_last->second) {
      auto before = cpu_first->second.find(exe);
      const double sec = v.first - (before == cpu_first->second.end() ? 0.0 : before->second.first);
      cpu[exe] = {{"processes", v.second}, {"cpu_ms_per_step", 1e3 * sec / steps}};
    }
    summary["cpu_steps"] = steps;
  }
  summary["cpu_per_step"] = cpu;
  json e2ej = to_json(e2e_stats);
  e2ej["from"] = frames_topic;
  e2ej["to"] = command_topic;
  // Without the publishing parts (mostly the rig's rendering: a frame's header is stamped before
  // its images are rendered), over the steps whose critical path was complete.
  e2ej["less_publishing"] = to_json(stats_of(e2e_less_publishing));
  auto share = [&](double part) { return sum_e2e > 0 ? json(part / sum_e2e) : json(nullptr); };
  e2ej["split"] = {
      {"what",
       "sums over the measured steps along each step's critical path: publish = header stamp to "
       "DDS source timestamp (the rig: rendering the frames), dds = source timestamp to the take "
       "by this bench's reader (another participant on the same host and transport, standing in "
       "for the downstream node's reader), node = that arrival to the downstream header stamp "
       "(the node's queueing and compute; it also absorbs any lag of the bench's own reader)"},
      {"publish_share", share(sum_pub)},
      {"dds_share", share(sum_dds)},
      {"node_share", share(sum_node)},
      {"critical_paths", path_counts},
      {"hops_on_paths", path_hops},
      {"hops_where_the_bench_took_the_input_after_the_node_published", bench_lagged}};
  summary["end_to_end"] = e2ej;
  summary["commands"] = {{"expected", expected}, {"received", expected - none},
                         {"none", none}, {"missed_period", late + none},
                         {"late", late}, {"safe_stop", safe_stops}};
  {
    std::ofstream f(out / "summary.json");
    f << summary.dump(2) << "\n";
  }

  // --- table ----------------------------------------------------------------------------------
  std::cout << "\nhop (node: from -> to)                                     n     p50     p99     max   dds p50 [ms]\n";
  for (const auto& r : rows) {
    std::ostringstream name;
    name << r.hop.node << ": " << r.hop.from << " -> " << r.hop.to;
    std::cout << std::left << std::setw(56) << name.str() << std::right << std::setw(6)
              << r.total.count << std::setw(8) << num_str(r.total.p50) << std::setw(8)
              << num_str(r.total.p99) << std::setw(8) << num_str(r.total.max) << std::setw(10)
              << num_str(r.dds.p50, 2) << "\n";
  }
  if (!cpu.empty()) {
    std::cout << "CPU time per rig frame [ms] (all processes of each executable):";
    for (const auto& [exe, v] : cpu.items())
      std::cout << " " << exe << " " << num_str(v["cpu_ms_per_step"].get<double>());
    std::cout << "\n";
  }
  std::ostringstream name;
  name << "end to end: " << frames_topic << " -> " << command_topic;
  std::cout << std::left << std::setw(56) << name.str() << std::right << std::setw(6)
            << e2e_stats.count << std::setw(8) << num_str(e2e_stats.p50) << std::setw(8)
            << num_str(e2e_stats.p99) << std::setw(8) << num_str(e2e_stats.max) << "\n";
  const Stats less = stats_of(e2e_less_publishing);
  std::cout << std::left << std::setw(56) << "end to end less publishing (rig: rendering)"
            << std::right << std::setw(6) << less.count << std::setw(8) << num_str(less.p50)
            << std::setw(8) << num_str(less.p99) << std::setw(8) << num_str(less.max) << "\n";
  if (sum_e2e > 0)
    std::cout << "end to end split (critical path): publish " << num_str(100 * sum_pub / sum_e2e)
              << " %, DDS " << num_str(100 * sum_dds / sum_e2e) << " %, nodes "
              << num_str(100 * sum_node / sum_e2e) << " % (" << bench_lagged << " of " << path_hops
              << " hops: the bench's reader took the input after the node published)\n";
  std::cout << "commands: " << expected - none << " of " << expected << " steps, "
            << late + none << " missed their period (" << late << " late, " << none
            << " none), " << safe_stops << " safe stops\n"
            << "load average (1 min): start " << num_str(loads.front(), 2) << ", mean "
            << num_str(load_mean, 2) << ", end " << num_str(loads.back(), 2) << "\n"
            << "summary: " << (out / "summary.json").string() << ", per step: "
            << (out / "steps.csv").string() << ", logs: " << (out / "logs").string()
            << "\n";
  if (!failure.empty()) {
    std::cerr << "neuroservo bench loop: error: " << failure << " (see " << launch_log << " and "
              << (out / "logs").string() << ")\n";
    return 1;
  }
  if (expected == 0) {
    std::cerr << "neuroservo bench loop: error: no measured step was seen\n";
    return 1;
  }
  return 0;
}

Registration reg{
    "bench", "Benchmarks of the running system (bench loop: the loop's latency)",
    [](CLI::App& app) {
      app.require_subcommand(1);
      auto o = std::make_shared<BenchLoopOptions>();
      CLI::App* lp = app.add_subcommand(
          "loop", "The real-time multi-process loop's latency: per hop, frame -> command, DDS share");
      lp->footer(
          "Writes DIR/launch.yaml (every "
          "non-optional node of the loop's declaration, as many pfc_predict members as "
          "pfc_summary's `members`, the rig in real-time mode at its config's period_s, 50 ms by "
          "default, starting the next seeded episode whenever one ends), runs it with `neuroservo "
          "launch` and reads every per-step topic on its own participant. Per hop (a node's "
          "per-step input to its output) the time between the two headers' stamps; end to end the "
          "rig's frame of step k to the gateway's command of step k; p50, p99, max over the "
          "measured steps. The end-to-end time is split along each step's critical path (the input "
          "each node got last) into publishing (header stamp to DDS source timestamp: for the rig, "
          "rendering), DDS (source timestamp to the take by this bench's reader, a stand-in for the "
          "downstream node's reader on the same host) and the nodes (that arrival to their output's "
          "stamp); beside them each executable's CPU time per frame (/proc, after the warm-up), "
          "the compute without the wait for a core. Per step: DIR/steps.csv. A command misses its period when it was stamped after the rig's next frame, or "
          "never came. Writes DIR/summary.json, prints a table, stops every process and removes "
          "the domain's /dev/shm port files. Exit 0, 1 when the loop did not run as asked.");
      lp->add_option("--backends", o->backends,
                     "teacher: the regions' classical teachers (deploy/config/teacher); snn: their "
                     "spiking networks (deploy/config/snn, the shipped models)")
          ->check(CLI::IsMember(evaluation::kBackends))
          ->capture_default_str();
      lp->add_option("--config", o->config,
                     "folder of the regions' config files (v1.yaml ... cerebellum.yaml), instead "
                     "of --backends' folder; the rig, gateway and episode rules stay "
                     "deploy/config/teacher's")
          ->check(CLI::ExistingDirectory);
      lp->add_option("--rig", o->rig, "the rig's config (default deploy/config/teacher/rig.yaml); "
                                      "its period_s is the loop's period")
          ->check(CLI::ExistingFile);
      lp->add_option("--steps", o->steps, "measured steps (1200: a minute at 50 ms)")
          ->check(CLI::PositiveNumber)
          ->capture_default_str();
      lp->add_option("--commands", o->commands,
                     "instead of --steps: run until at least this many measured steps have their command "
                     "(the rig runs on; a quick check on a loaded machine)")
          ->check(CLI::PositiveNumber);
      lp->add_option("--warmup", o->warmup,
                     "steps run before the measured ones and left out (discovery, first frames)")
          ->check(CLI::NonNegativeNumber)
          ->capture_default_str();
      lp->add_option("--domain", o->domain,
                     "DDS domain id of the launch and the bench (default NEUROSERVO_DOMAIN_ID, else 0)")
          ->check(CLI::Range(0, 232));
      lp->add_option("--dds-participant", o->participant,
                     "participant profile of deploy/fastdds/profiles.xml for every process")
          ->capture_default_str();
      lp->add_option("--out", o->out, "output folder (default runs/bench-loop-<backends>-<time>)");
      lp->add_option("--startup-timeout-s", o->startup_timeout_s,
                     "give up when no frame arrives this long after the start")
          ->check(CLI::PositiveNumber)
          ->capture_default_str();
      lp->add_option("--reader-nice", o->reader_nice,
                     "niceness of the bench's own readers (root may go below 0), so that on a "
                     "loaded machine they take each sample close to when the nodes' readers do; "
                     "the loop's processes keep the caller's")
          ->check(CLI::Range(-20, 19))
          ->capture_default_str();
      return [o, lp] {
        if (!lp->parsed()) return 2;
        return run_bench_loop(*o);
      };
    }};

}  // namespace
}  // namespace neuroservo::cli
