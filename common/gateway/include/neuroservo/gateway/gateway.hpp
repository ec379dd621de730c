#pragma once
/// @file gateway.hpp
/// The manipulator gateway: the only thing allowed to move the manipulators. Plain C++ (no DDS)
/// so its rules are unit-tested; services/gateway binds it to topics.
///
/// Rules:
///  - A required input re-delivering the last commanded step gets the same command again (the
///    rig re-publishes a step whose command was lost; this keeps lockstep alive).
///  - Drives of the same step from all inputs are summed; a command for step k is emitted as soon
///    as every *required* input has delivered step k (optional inputs are added if present).
///  - The sum is clamped per axis, then saturated on the norm (SPEC eq. 19): sat(τ_p + τ_r).
///  - A drive with NaN/Inf is never forwarded: the step gets a safe stop (zero drive).
///  - Watchdog: once armed (first drive command), if any required input has not delivered for
///    longer than `deadline`, a safe stop is emitted at once and repeated every deadline while the
///    input stays away; when every required input has delivered a step again, drive resumes.
#include <Eigen/Core>
#include <neuroservo/task/task.hpp>
#include <neuroservo/task/vectors.hpp>

#include <chrono>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <neuroservo/io/param.hpp>

namespace neuroservo::gateway {

using Clock = std::chrono::steady_clock;
using Drive = task::Drive;

struct InputSpec {
  std::string name;      ///< e.g. "pfc", "cerebellum"
  std::string topic;     ///< e.g. "pfc/torque"
  bool required = true;  ///< a command waits for it; its silence triggers the safe stop

  static const io::Table<InputSpec>& table();  ///< name, topic, required declared once
};

struct GatewayParams {
  /// Norm bound of the drive (eq. 19), > 0: the task's τ_max. With task_from_goal (a gateway
  /// service) it is unknown until task/goal arrives (set_task), and every step before that gets
  /// a safe stop: the gateway never bounds a drive with a τ_max of its own.
  double tau_max = 2000.0;
  bool task_from_goal = false;
  Drive axis_max = Drive::Constant(1000.0);  ///< per-axis bound, each > 0 (µm/s, rad/s)
  double deadline_s = 0.5;                   ///< input deadline [s], > 0
  std::vector<InputSpec> inputs{{"pfc", "pfc/torque", true},
                                {"cerebellum", "cerebellum/torque", false}};
  /// Throws std::invalid_argument (io::ParamError) naming the parameter and the allowed values.
  void validate(const std::string& owner = "GatewayParams") const;
  /// tau_max, axis_max, deadline_s declared once: validate and the config reader use them.
  static const io::Table<GatewayParams>& table();
};

enum class Mode { Drive, SafeStop };

/// The gateway's bound of a drive: clamped per axis to ±axis_max, then saturated to norm tau_max
/// (eq. 19). `saturated`: either changed it. Every loop's command passes through this.
struct Bounded {
  Drive tau = Drive::Zero();
  bool saturated = false;
};
Bounded bound(const Drive& sum, const Drive& axis_max, double tau_max);

struct CommandOut {
  std::uint64_t step = 0;
  Mode mode = Mode::SafeStop;
  Drive tau = Drive::Zero();
  bool saturated = false;
  std::string reason;  ///< why a safe stop, empty for a drive
};

class Gateway {
 public:
  explicit Gateway(GatewayParams params);

  /// Feeds a drive of input `input` (index into params.inputs) for `step`, received at `now`.
  /// Returns the command this completes, if any.
  std::optional<CommandOut> on_input(std::size_t input, std::uint64_t step, const Drive& tau,
                                     Clock::time_point now);
  /// Watchdog; call often (at least every deadline/4). Returns a safe stop when one is due.
  std::optional<CommandOut> poll(Clock::time_point now);
  /// The task of task/goal: its τ_max bounds every later command. Throws std::invalid_argument
  /// for a bad task.
  void set_task(const task::TaskParams& task);
  bool has_task() const { return has_task_; }

  bool stopped() const { return stopped_; }
  const GatewayParams& params() const { return params_; }
  std::uint64_t safe_stops() const { return safe_stops_; }
  std::uint64_t rejected_inputs() const { return rejected_; }

 private:
  CommandOut make_drive(std::uint64_t step);
  CommandOut make_stop(std::uint64_t step, std::string reason);

  struct Pending {
    Drive sum = Drive::Zero();
    std::vector<bool> got;
    bool invalid = false;
    std::string invalid_reason;
  };
  GatewayParams params_;
  std::map<std::uint64_t, Pending> pending_;
  std::vector<std::optional<Clock::time_point>> last_seen_;
  std::optional<std::uint64_t> last_emitted_;
  std::optional<CommandOut> last_command_;
  bool armed_ = false;
  bool has_task_ = false;
  bool stopped_ = false;
  Clock::time_point last_stop_{};
  std::uint64_t safe_stops_ = 0;
  std::uint64_t rejected_ = 0;
};

}  // namespace neuroservo::gateway
