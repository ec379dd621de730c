#pragma once
/// @file eval_faults.hpp
/// `neuroservo eval faults` (cmd_eval_faults.cpp), added to `eval` by cmd_eval.cpp: the teacher
/// loop as separate processes (as deploy/teacher.yaml runs it, on loopback and a domain of its
/// own), one episode per (service, fault), the fault injected mid-episode; measured from the
/// topics (rig/truth, gateway/command, the gateway's inputs).
#include <CLI/CLI.hpp>

#include <memory>
#include <string>
#include <vector>

namespace neuroservo::cli {

struct EvalFaultsOptions {
  /// Services to fault (rig: stop only; its process is the simulated world, see docs/faults.md).
  std::vector<std::string> services{"gateway",    "v1",       "vh",         "pfc_summary",
                                    "pfc_plan",   "cerebellum", "pfc_predict_1", "rig"};
  std::vector<std::string> faults{"kill", "stop", "drop", "delay"};
  std::string out;       ///< DIR: faults.json and logs/<service>-<fault>/
  std::string config;    ///< the services' config folder (default: the home's deploy/config/teacher)
  int domain = -1;       ///< DDS domain (default $NEUROSERVO_DOMAIN_ID, else 0)
  int at_step = 30;      ///< the fault starts at this rig step
  int fault_outputs = 3;   ///< drop/delay: outputs faulted (the first of a step >= at_step)
  double stop_s = 3.0;   ///< stop: SIGSTOP this long (> the gateway's deadline), then SIGCONT
  double delay_s = 3.0;  ///< delay: each faulted output this late (> the deadline)
  double restart_delay_s = 0.5;  ///< kill: restart after this (the launcher's restart_delay_s)
  int max_steps = 600;           ///< the episode monitor ends an episode after this many steps
  double case_timeout_s = 240;   ///< a case that has not ended by then is a failure
  bool force = false;
};

void add_eval_faults(CLI::App& eval, std::shared_ptr<EvalFaultsOptions> o, CLI::App** sub);
int run_eval_faults(const EvalFaultsOptions& o);

}  // namespace neuroservo::cli
