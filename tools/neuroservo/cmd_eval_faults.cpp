/// `neuroservo eval faults`: the fault matrix of the multi-process teacher loop (issue 13). For
/// each (service, fault) one episode of the deployment's scenario runs as separate processes on
/// loopback; at --at-step the service is SIGKILLed (and started again, as `restart: on-failure`
/// would), SIGSTOPped past the gateway's deadline (then SIGCONTed), or has the outputs of
/// its first --fault-outputs outputs from that step on dropped or delayed past the deadline (the
/// services' --fault). An observer
/// on the same domain reads rig/truth, gateway/command and the gateway's inputs; the episode
/// monitor says whether the goal was reached. Writes DIR/faults.json and prints a table.
#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>
#include <mutex>
#include <optional>
#include <set>
#include <sstream>
#include <thread>

#include <nlohmann/json.hpp>

#include "eval_faults.hpp"
#include "neuroservo/dds/node.hpp"
#include "neuroservo/gateway/config.hpp"
#include "neuroservo/io/config.hpp"
#include "neuroservo/io/home.hpp"
#include "neuroservo/loop/declaration.hpp"
#include "neuroservo/msgs/msgs.hpp"
#include "neuroservo/service/service.hpp"
#include "neuroservo/sim/rig_service.hpp"

namespace neuroservo::cli {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using json = nlohmann::json;

double seconds(Clock::duration d) { return std::chrono::duration<double>(d).count(); }

std::string self_dir() {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  return ec ? std::string(".") : exe.parent_path().string();
}

/// One service of the loop: its launch name, executable and arguments.
struct ServiceDef {
  std::string name, exe;
  std::vector<std::string> args;
};

/// A child process, its output in a log file; SIGKILLed with the harness (PDEATHSIG).
struct Child {
  ServiceDef def;
  pid_t pid = -1;
  bool exited = false;
  int status = 0;

  void start(const std::string& log, const std::map<std::string, std::string>& env,
             const std::vector<std::string>& extra) {
    std::vector<std::string> argv{def.exe};
    argv.insert(argv.end(), def.args.begin(), def.args.end());
    argv.insert(argv.end(), extra.begin(), extra.end());
    exited = false;
    pid = fork();
    if (pid == 0) {
      prctl(PR_SET_PDEATHSIG, SIGKILL);
      const int fd = open(log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
      if (fd >= 0) {
        dup2(fd, 1);
        dup2(fd, 2);
      }
      for (const auto& [k, v] : env) setenv(k.c_str(), v.c_str(), 1);
      std::vector<char*> args;
      for (auto& a : argv) args.push_back(a.data());
      args.push_back(nullptr);
      execv(args[0], args.data());
      _exit(127);
    }
    if (pid < 0) throw std::runtime_error("eval faults: fork failed for " + def.name);
  }
  bool running() {
    if (pid <= 0 || exited) return false;
    if (waitpid(pid, &status, WNOHANG) == pid) exited = true;
    return !exited;
  }
  /// Waits up to `timeout` for the exit; true if it exited.
  bool wait(double timeout_s) {
    const auto until = Clock::now() + std::chrono::duration<double>(timeout_s);
    while (running()) {
      if (Clock::now() > until) return false;
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    return true;
  }
  void stop(double timeout_s) {
    if (!running()) return;
    kill(pid, SIGCONT);  // a stopped child cannot act on SIGTERM
    kill(pid, SIGTERM);
    if (!wait(timeout_s)) {
      kill(pid, SIGKILL);
      wait(5);
    }
  }
};

/// What the observer saw of one episode (filled from DDS threads, under `mutex`).
struct Observed {
  std::mutex mutex;
  std::condition_variable changed;
  struct Truth {
    msg::RigTruth t;
    Clock::time_point at;
  };
  std::map<std::uint64_t, Truth> truth;  ///< last sample of each step
  struct Cmd {
    Clock::time_point at;
    std::uint64_t step;
    bool drive;
  };
  std::vector<Cmd> commands;
  std::vector<std::vector<Clock::time_point>> inputs;  ///< arrivals of each gateway input
};

struct CaseResult {
  std::string service, fault;
  std::string error;  ///< the case could not be run as asked
  bool goal_reached = false;
  int collisions = -1;
  int steps = 0;
  int steps_stopped = 0;  ///< safe-stop commands after the fault
  bool resumed = false;
  std::optional<double> max_motion_um, max_motion_rad;  ///< while an input the step needs is missing
  std::optional<double> time_to_safe_stop_s;  ///< from the fault
  std::optional<double> stop_after_deadline_s;  ///< from the missing input's deadline
  double r_min_um = NAN;
  bool pass = false;
  std::string why;  ///< what failed
};

double pose_delta_um(const msg::RigTruth& a, const msg::RigTruth& b) {
  double m = 0;
  for (int i = 0; i < 3; ++i) {
    m = std::max(m, std::abs(a.a().p()[i] - b.a().p()[i]));
    m = std::max(m, std::abs(a.b().p()[i] - b.b().p()[i]));
  }
  return m;
}
double angle_delta_rad(const msg::RigTruth& a, const msg::RigTruth& b) {
  return std::max({std::abs(a.a().yaw() - b.a().yaw()), std::abs(a.a().pitch() - b.a().pitch()),
                   std::abs(a.b().yaw() - b.b().yaw()), std::abs(a.b().pitch() - b.b().pitch())});
}
bool drive_applied(const msg::RigTruth& t) {
  for (double v : t.drive())
    if (v != 0.0) return true;
  return false;
}

class Matrix {
 public:
  Matrix(const EvalFaultsOptions& o) : o_(o) {
    cfg_ = o.config.empty() ? io::resolve_data("deploy/config/teacher") : o.config;
    if (!fs::is_directory(cfg_))
      throw std::runtime_error("--config: '" + cfg_ + "' is not a folder (the services' configs)");
    cfg_ = fs::path(cfg_).string() + "/";
    auto gw_cfg = io::ConfigReader::from_file(cfg_ + "gateway.yaml");
    gw_ = gateway::load_params(gw_cfg);
    auto rig_cfg = io::ConfigReader::from_file(cfg_ + "rig.yaml");
    rig_ = sim::load_rig_service_config(rig_cfg);
    if (rig_.mode != "lockstep")
      throw std::runtime_error(cfg_ + "rig.yaml: eval faults runs the lockstep loop (mode: " +
                               rig_.mode + ")");
    domain_ = service::resolve_domain(o.domain);
    bin_ = self_dir() + "/";
  }

  double deadline_s() const { return gw_.deadline_s; }
  double period_s() const { return rig_.period_s; }

  CaseResult run(const std::string& service, const std::string& fault) {
    CaseResult res;
    res.service = service;
    res.fault = fault;
    const fs::path dir = fs::path(o_.out) / "logs" / (service + "-" + fault);
    fs::create_directories(dir);
    const std::string summary = (dir / "summary.json").string();
    fs::remove(summary);
    {
      std::ofstream m(dir / "monitor.yaml");
      m << "max_steps: " << o_.max_steps << "\nsummary: " << summary << "\n";
    }
    std::vector<Child> kids;
    auto add = [&](std::string name, std::string exe, std::vector<std::string> args) {
      kids.push_back(Child{ServiceDef{std::move(name), bin_ + exe, std::move(args)}});
    };
    add("episode_monitor", "neuroservo-episode-monitor", {"--config", (dir / "monitor.yaml").string()});
    add("gateway", "neuroservo-gateway", {"--config", cfg_ + "gateway.yaml"});
    add("v1", "neuroservo-v1", {"--config", cfg_ + "v1.yaml"});
    add("vh", "neuroservo-vh", {"--config", cfg_ + "vh.yaml"});
    for (int m = 0; m < 3; ++m)
      add("pfc_predict_" + std::to_string(m), "neuroservo-pfc_predict",
          {"--config", cfg_ + "pfc_predict.yaml", "--member", std::to_string(m)});
    add("pfc_summary", "neuroservo-pfc_summary", {"--config", cfg_ + "pfc_summary.yaml"});
    add("pfc_plan", "neuroservo-pfc_plan", {"--config", cfg_ + "pfc_plan.yaml"});
    add("cerebellum", "neuroservo-cerebellum", {"--config", cfg_ + "cerebellum.yaml"});
    // Step 0 waits for the goal at pfc_plan, the cerebellum, the gateway, the monitor and this
    // observer, and for rig/truth at the monitor and this observer.
    add("rig", "neuroservo-rig",
        {"--config", cfg_ + "rig.yaml", "--wait-goal-readers", "5", "--wait-readers", "2"});
    Child* target = nullptr;
    for (auto& k : kids)
      if (k.def.name == service) target = &k;
    if (!target) {
      res.error = "unknown service";
      return res;
    }
    const std::map<std::string, std::string> env{
        {"NEUROSERVO_DOMAIN_ID", std::to_string(domain_)},
        {"NEUROSERVO_DDS_PARTICIPANT", "loopback"}};
    const int K = o_.at_step, N = o_.fault_outputs;
    auto log_of = [&](const Child& c) { return (dir / (c.def.name + ".log")).string(); };
    for (auto& c : kids) fs::remove(log_of(c));

    Observed seen;
    seen.inputs.resize(gw_.inputs.size());
    auto node = std::make_unique<dds::Node>("eval-faults", domain_, dds::NodeOptions{"", "loopback"});
    const auto& decl = loop::Declaration::get();
    std::vector<dds::Reader<msg::Torque>> input_readers;
    input_readers.reserve(gw_.inputs.size());
    for (std::size_t i = 0; i < gw_.inputs.size(); ++i) {
      std::string qos = "control";
      for (const auto& t : decl.topics())
        if (t.name == gw_.inputs[i].topic) qos = t.qos;
      input_readers.emplace_back(*node, gw_.inputs[i].topic, qos,
                                 [&, i](const msg::Torque&, const dds::SampleMeta&) {
                                   std::lock_guard lock(seen.mutex);
                                   seen.inputs[i].push_back(Clock::now());
                                 });
    }
    const auto& cmd_topic = decl.topic(decl.output("gateway", "command").topic);
    dds::Reader<msg::Command> cmd_reader(
        *node, cmd_topic.name, cmd_topic.qos, [&](const msg::Command& c, const dds::SampleMeta&) {
          std::lock_guard lock(seen.mutex);
          seen.commands.push_back({Clock::now(), c.header().step(), c.mode() == msg::COMMAND_DRIVE});
          seen.changed.notify_all();
        });
    const auto& truth_topic = decl.topic(decl.output("rig", "truth").topic);
    dds::Reader<msg::RigTruth> truth_reader(
        *node, truth_topic.name, truth_topic.qos, [&](const msg::RigTruth& t, const dds::SampleMeta&) {
          std::lock_guard lock(seen.mutex);
          // The first arrival: a re-published step is the same state, later.
          seen.truth.try_emplace(t.header().step(), Observed::Truth{t, Clock::now()});
          seen.changed.notify_all();
        });
    const auto& goal_topic = decl.topic(decl.output("rig", "goal").topic);
    dds::Reader<msg::Goal> goal_reader(*node, goal_topic.name, goal_topic.qos,
                                       [](const msg::Goal&, const dds::SampleMeta&) {});

    for (auto& c : kids) {
      if (c.def.name == "rig") continue;
      std::vector<std::string> extra;
      if (&c == target && fault == "drop")
        extra = {"--fault", "drop:" + std::to_string(K) + ":" + std::to_string(N)};
      if (&c == target && fault == "delay") {
        std::ostringstream s;
        s << "delay:" << K << ":" << N << ":" << o_.delay_s;
        extra = {"--fault", s.str()};
      }
      c.start(log_of(c), env, extra);
    }
    std::this_thread::sleep_for(std::chrono::seconds(1));
    kids.back().start(log_of(kids.back()), env, {});

    const auto case_end = Clock::now() + std::chrono::duration<double>(o_.case_timeout_s);
    auto truth_at = [&](std::uint64_t step) -> std::optional<Clock::time_point> {
      std::unique_lock lock(seen.mutex);
      if (!seen.changed.wait_until(lock, case_end, [&] {
            return !seen.truth.empty() && seen.truth.rbegin()->first >= step;
          }))
        return std::nullopt;
      return seen.truth.lower_bound(step)->second.at;
    };
    Clock::time_point t_fault{}, t_clear{};
    std::optional<Clock::time_point> at_k = truth_at(static_cast<std::uint64_t>(K));
    if (!at_k) {
      res.error = "the episode never reached step " + std::to_string(K);
    } else if (fault == "kill") {
      kill(target->pid, SIGKILL);
      t_fault = Clock::now();
      target->wait(10);
      std::this_thread::sleep_for(std::chrono::duration<double>(o_.restart_delay_s));
      target->start(log_of(*target), env, {});
      t_clear = Clock::now();
    } else if (fault == "stop") {
      kill(target->pid, SIGSTOP);
      t_fault = Clock::now();
      std::this_thread::sleep_for(std::chrono::duration<double>(o_.stop_s));
      kill(target->pid, SIGCONT);
      t_clear = Clock::now();
    } else {
      // drop / delay: armed from the start for the first N outputs of a step >= K; the fault
      // begins when the rig publishes step K. Its end is not seen from outside: measure() takes
      // the first safe stop (or the fault) as the end, so the outage lasts until the loop drives
      // again after it.
      t_fault = *at_k;
      t_clear = t_fault;
    }
    Child& monitor = kids.front();
    while (monitor.running() && Clock::now() < case_end)
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    const bool ended = !monitor.running();
    for (auto& c : kids) c.stop(5.0);
    input_readers.clear();
    cmd_reader = {};
    truth_reader = {};
    goal_reader = {};
    node.reset();
    dds::remove_shm_ports(domain_);  // every participant of the case is gone
    if (!ended && res.error.empty())
      res.error = "the episode did not end within " + std::to_string(o_.case_timeout_s) + " s";

    // The monitor's verdict.
    if (std::ifstream in(summary); in) {
      try {
        const json j = json::parse(in);
        res.goal_reached = j.value("goal_reached", false);
        res.collisions = j.value("collisions", -1);
        res.steps = j.value("steps", 0);
      } catch (const std::exception& e) {
        if (res.error.empty()) res.error = std::string("monitor summary: ") + e.what();
      }
    } else if (res.error.empty()) {
      res.error = "no monitor summary (" + summary + ")";
    }
    write_timeline(seen, t_fault, t_clear, dir / "timeline.csv");
    measure(seen, service, t_fault, t_clear, res);
    judge(res, service);
    return res;
  }

 private:
  /// What the observer saw, in time order (seconds from the fault): the evidence behind a row.
  static void write_timeline(const Observed& seen, Clock::time_point t_fault,
                             Clock::time_point t_clear, const fs::path& file) {
    std::vector<std::pair<Clock::time_point, std::string>> rows;
    for (const auto& [k, t] : seen.truth) {
      std::ostringstream s;
      s << "truth," << k << "," << (drive_applied(t.t) ? "drive" : "zero") << ","
        << t.t.a().p()[0] << "," << t.t.a().p()[1] << "," << t.t.a().p()[2] << ","
        << t.t.b().p()[0] << "," << t.t.b().p()[1] << "," << t.t.b().p()[2];
      rows.emplace_back(t.at, s.str());
    }
    for (const auto& c : seen.commands)
      rows.emplace_back(c.at, "command," + std::to_string(c.step) + "," +
                                  (c.drive ? "drive" : "safe_stop") + ",,,,,,");
    for (std::size_t i = 0; i < seen.inputs.size(); ++i)
      for (const auto& a : seen.inputs[i])
        rows.emplace_back(a, "input" + std::to_string(i) + ",,,,,,,,");
    rows.emplace_back(t_fault, "fault,,,,,,,,");
    rows.emplace_back(t_clear, "cleared,,,,,,,,");
    std::stable_sort(rows.begin(), rows.end(),
                     [](const auto& a, const auto& b) { return a.first < b.first; });
    std::ofstream out(file);
    out << "t_s,event,step,what,a_x,a_y,a_z,b_x,b_y,b_z\n";
    for (const auto& [t, r] : rows)
      out << std::fixed << std::setprecision(4) << seconds(t - t_fault) << "," << r << "\n";
  }

  void measure(Observed& seen, const std::string& service, Clock::time_point t_fault,
               Clock::time_point t_clear, CaseResult& res) const {
    if (seen.truth.empty() || t_fault == Clock::time_point{}) return;
    int overlaps = 0;
    for (const auto& [k, t] : seen.truth) {
      if (t.t.overlap()) ++overlaps;
      if (t.t.distance_valid()) res.r_min_um = std::isnan(res.r_min_um) ? t.t.r() : std::min(res.r_min_um, t.t.r());
    }
    res.collisions = std::max(res.collisions, overlaps);
    std::optional<Observed::Cmd> first_stop;
    for (const auto& c : seen.commands) {
      if (c.at < t_fault) continue;
      if (!c.drive) {
        ++res.steps_stopped;
        if (!first_stop) first_stop = c;
      }
    }
    // drop / delay end unseen (see run()): from the first safe stop on.
    if (first_stop && t_clear == t_fault) t_clear = first_stop->at;
    for (const auto& c : seen.commands)
      if (c.drive && c.at > t_clear) res.resumed = true;
    // The gateway's own fault leaves no gateway to command a safe stop for it: the rig holds its
    // step (no command, no motion); a stop it sends once back is not timed against a deadline.
    if (first_stop && service != "gateway") {
      res.time_to_safe_stop_s = seconds(first_stop->at - t_fault);
      // The missing input is the one silent longest: the gateway's deadline runs from its last
      // delivery.
      std::optional<Clock::time_point> last;
      for (const auto& arrivals : seen.inputs) {
        std::optional<Clock::time_point> l;
        for (const auto& a : arrivals)
          if (a <= first_stop->at) l = a;
        if (l && (!last || *l < *last)) last = l;
      }
      if (last)
        res.stop_after_deadline_s =
            seconds(first_stop->at - *last) - gw_.deadline_s;
    }
    // Motion while an input the step needs is missing. In lockstep the rig steps only on a
    // command of its own step, and the gateway drives step j only once every required input of j
    // arrived (its unit tests); every other step the rig takes is a safe stop, with no drive:
    // across each of those (truth j -> j+1 published after the fault, with a safe stop seen
    // between them and no drive command for j before j+1), no object may move. A drive command
    // that is zero (the planner's rules can leave both objects without attraction) is not a safe
    // stop: the stages coast under it as under any drive. null: the rig took no such step (it
    // held, or the loop never stopped).
    (void)service;
    auto safe_stopped = [&](std::uint64_t j, Clock::time_point from, Clock::time_point to) {
      bool stop = false;
      for (const auto& c : seen.commands) {
        if (c.at > to) continue;
        if (c.drive && c.step == j) return false;
        stop = stop || (!c.drive && c.at >= from);
      }
      return stop;
    };
    std::optional<double> um, rad;
    for (auto it = seen.truth.begin(); it != seen.truth.end(); ++it) {
      const auto next = std::next(it);
      if (next == seen.truth.end() || next->first != it->first + 1) continue;
      if (next->second.at < t_fault || drive_applied(next->second.t) ||
          !safe_stopped(it->first, it->second.at, next->second.at))
        continue;
      um = std::max(um.value_or(0.0), pose_delta_um(it->second.t, next->second.t));
      rad = std::max(rad.value_or(0.0), angle_delta_rad(it->second.t, next->second.t));
    }
    res.max_motion_um = um;
    res.max_motion_rad = rad;
  }

  void judge(CaseResult& r, const std::string& service) const {
    std::vector<std::string> why;
    if (!r.error.empty()) why.push_back(r.error);
    if (!r.goal_reached) why.push_back("goal not reached");
    if (r.collisions != 0) why.push_back("collisions " + std::to_string(r.collisions));
    if (!r.resumed) why.push_back("never drove again");
    if (r.max_motion_um && (*r.max_motion_um > 1e-9 || *r.max_motion_rad > 1e-12))
      why.push_back("moved while an input was missing");
    if (r.stop_after_deadline_s && *r.stop_after_deadline_s > rig_.period_s)
      why.push_back("safe stop later than one period after the deadline");
    (void)service;
    r.pass = why.empty();
    for (const auto& w : why) r.why += (r.why.empty() ? "" : "; ") + w;
  }

  const EvalFaultsOptions& o_;
  std::string cfg_, bin_;
  gateway::GatewayParams gw_;
  sim::RigServiceConfig rig_;
  int domain_ = 0;
};

json opt_num(const std::optional<double>& v) { return v ? json(*v) : json(nullptr); }

std::string cell(const std::optional<double>& v, int prec) {
  if (!v) return "-";
  std::ostringstream s;
  s << std::fixed << std::setprecision(prec) << *v;
  return s.str();
}

}  // namespace

void add_eval_faults(CLI::App& eval, std::shared_ptr<EvalFaultsOptions> o, CLI::App** sub) {
  CLI::App* f = eval.add_subcommand(
      "faults",
      "Fault matrix of the multi-process teacher loop: one episode per (service, fault), the "
      "services run as processes on loopback (DDS domain --domain); at --at-step the service is "
      "SIGKILLed and restarted (kill), SIGSTOPped for --stop-s then SIGCONTed (stop), or its "
      "first --fault-outputs outputs from --at-step on are dropped (drop) or delayed by --delay-s "
      "(delay). Writes "
      "DIR/faults.json (per case: goal reached, collisions, steps stopped, max motion while an "
      "input was missing, time to safe stop) and prints a table; exits 1 if a case failed "
      "(docs/faults.md).");
  *sub = f;
  f->add_option("--out", o->out, "Output directory (faults.json, logs/<service>-<fault>/)")
      ->required();
  f->add_option("--services", o->services,
                "Services to fault: gateway, v1, vh, pfc_predict_0..2 (members), pfc_summary, "
                "pfc_plan, cerebellum, rig (stop only: its process is the simulated world)")
      ->delimiter(',')
      ->capture_default_str()
      ->check(CLI::IsMember({"gateway", "v1", "vh", "pfc_predict_0", "pfc_predict_1",
                             "pfc_predict_2", "pfc_summary", "pfc_plan", "cerebellum", "rig"}));
  f->add_option("--faults", o->faults, "Faults to inject")
      ->delimiter(',')
      ->capture_default_str()
      ->check(CLI::IsMember({"kill", "stop", "drop", "delay"}));
  f->add_option("--config", o->config,
                "Folder of the services' configs (default: deploy/config/teacher of the home)");
  f->add_option("--domain", o->domain, "DDS domain id (default: $NEUROSERVO_DOMAIN_ID, else 0)")
      ->check(CLI::Range(0, 232));
  f->add_option("--at-step", o->at_step, "Rig step at which the fault starts")
      ->capture_default_str()
      ->check(CLI::Range(1, 100000));
  f->add_option("--fault-outputs", o->fault_outputs, "drop/delay: how many outputs (from --at-step on) are faulted")
      ->capture_default_str()
      ->check(CLI::Range(1, 1000));
  f->add_option("--stop-s", o->stop_s, "stop: how long the service stays stopped [s]")
      ->capture_default_str()
      ->check(CLI::Range(0.01, 600.0));
  f->add_option("--delay-s", o->delay_s, "delay: how late each faulted output is written [s]")
      ->capture_default_str()
      ->check(CLI::Range(0.01, 600.0));
  f->add_option("--restart-delay-s", o->restart_delay_s, "kill: restart the service after [s]")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 60.0));
  f->add_option("--max-steps", o->max_steps, "The episode monitor ends an episode after this")
      ->capture_default_str()
      ->check(CLI::Range(10, 100000));
  f->add_option("--case-timeout-s", o->case_timeout_s, "A case not ended by then fails [s]")
      ->capture_default_str()
      ->check(CLI::Range(10.0, 3600.0));
  f->add_flag("--force", o->force, "Overwrite an existing DIR/faults.json");
}

int run_eval_faults(const EvalFaultsOptions& o) {
  const fs::path out = fs::path(o.out) / "faults.json";
  if (fs::exists(out) && !o.force) {
    std::cerr << "neuroservo eval faults: " << out.string() << " exists (--force overwrites)\n";
    return 2;
  }
  fs::create_directories(o.out);
  Matrix matrix(o);
  std::vector<CaseResult> results;
  json cases = json::array();
  for (const auto& s : o.services)
    for (const auto& f : o.faults) {
      if (s == "rig" && f != "stop") continue;  // the rig's process is the world: stop only
      std::cerr << "eval faults: " << s << " " << f << " ..." << std::endl;
      CaseResult r = matrix.run(s, f);
      std::cerr << "eval faults: " << s << " " << f << ": " << (r.pass ? "pass" : "FAIL: " + r.why)
                << std::endl;
      cases.push_back({{"service", r.service},
                       {"fault", r.fault},
                       {"pass", r.pass},
                       {"failed", r.why},
                       {"goal_reached", r.goal_reached},
                       {"collisions", r.collisions},
                       {"steps", r.steps},
                       {"steps_stopped", r.steps_stopped},
                       {"resumed", r.resumed},
                       {"max_motion_missing_um", opt_num(r.max_motion_um)},
                       {"max_motion_missing_rad", opt_num(r.max_motion_rad)},
                       {"time_to_safe_stop_s", opt_num(r.time_to_safe_stop_s)},
                       {"safe_stop_after_deadline_s", opt_num(r.stop_after_deadline_s)},
                       {"r_min_um", std::isnan(r.r_min_um) ? json(nullptr) : json(r.r_min_um)}});
      results.push_back(std::move(r));
    }
  json j{{"generator", "neuroservo eval faults 1"},
         {"deadline_s", matrix.deadline_s()},
         {"period_s", matrix.period_s()},
         {"at_step", o.at_step},
         {"fault_outputs", o.fault_outputs},
         {"stop_s", o.stop_s},
         {"delay_s", o.delay_s},
         {"restart_delay_s", o.restart_delay_s},
         {"cases", cases}};
  std::ofstream(out) << j.dump(2) << "\n";
  int failed = 0;
  std::cout << "| service | fault | goal | collisions | steps | steps stopped | resumed | max motion "
               "while missing [µm] | time to safe stop [s] | after deadline [s] | result |\n"
               "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n";
  for (const auto& r : results) {
    if (!r.pass) ++failed;
    std::cout << "| " << r.service << " | " << r.fault << " | " << (r.goal_reached ? "yes" : "no")
              << " | " << r.collisions << " | " << r.steps << " | " << r.steps_stopped << " | "
              << (r.resumed ? "yes" : "no") << " | " << cell(r.max_motion_um, 3) << " | "
              << cell(r.time_to_safe_stop_s, 3) << " | " << cell(r.stop_after_deadline_s, 3)
              << " | " << (r.pass ? "pass" : "FAIL: " + r.why) << " |\n";
  }
  std::cout << results.size() - failed << " of " << results.size() << " cases pass; "
            << out.string() << "\n";
  return failed == 0 ? 0 : 1;
}

}  // namespace neuroservo::cli
