#pragma once
/// @file realtime_commands.hpp
/// The real-time rig's command intake with a staleness bound: which drive the rig applies on the
/// step from k to k+1, given the commands that arrived (each computed for the frame of a step j).
///
/// A drive computed for step j and applied at step k has an age of k - j periods. In real time the
/// rig does not wait for the command of its step, so under load the loop's commands came ~6
/// periods late and the rig applied them anyway: the teacher loop ran open-loop on stale commands
/// and collided (docs/faults.md, "Soak"). With the bound, a drive older than `max_age` periods is
/// never applied:
///  - a command that arrives older than `max_age` is refused: counted, and the stages halt
///    (sim::Rig::halt, as a safe stop does) rather than coasting or applying its drive;
///  - a drive held (no newer command came) until it is older than `max_age` is dropped the same
///    way: the stages halt and stay at a zero drive until a fresh command.
/// A safe-stop command of any age halts the stages, as before (halting is never stale).
///
/// Why in the rig and not the gateway: the age is only known where the command is applied. The
/// gateway knows the step its inputs were computed for, not the step the rig is at when the
/// command lands (the gateway→rig hop, the rig's own overruns and the held drive add to it); its
/// deadline (a missing input) is a different question, sized for loaded lockstep hosts, and stays
/// as it is. Lockstep needs no bound: it applies only the command of its own step (age 0).
///
/// DDS-free, so the rig service (services/rig) and tests share it.
#include <array>
#include <cstdint>

#include <neuroservo/sim/rig.hpp>

namespace neuroservo::sim {

/// One command as the rig takes it: the step its inputs were computed for, safe stop or drive.
struct TimedCommand {
  std::uint64_t step = 0;
  bool safe_stop = false;
  Drive tau = Drive::Zero();
};

class RealtimeCommands {
 public:
  /// `max_age`: the oldest drive applied, in periods (0: only the command of the current step).
  explicit RealtimeCommands(std::uint64_t max_age);

  enum class Taken { Drive, SafeStop, Refused };
  /// A command taken while the rig is at step k (frame k published, step k→k+1 next). A non-finite
  /// drive is taken as zero (the gateway never sends one).
  Taken take(std::uint64_t k, const TimedCommand& c);

  /// What to apply on the step k→k+1: the drive, and whether to halt the stages first.
  struct Apply {
    Drive tau = Drive::Zero();
    bool halt = false;
  };
  /// Call once per step, after take(). A held drive older than max_age is dropped here (counted
  /// in aged_out()). The halt of a refusal or a safe stop is given once; the zero drive stays.
  Apply apply(std::uint64_t k);

  /// Zero drive and halt on the next apply(), e.g. the rig's watchdog (no command for a while).
  /// Returns whether a non-zero drive was being applied.
  bool stop();
  /// A new episode starting at step k: zero drive, nothing pending, counters kept.
  void restart(std::uint64_t k);

  std::uint64_t max_age() const { return max_age_; }
  /// Commands refused on arrival (older than max_age).
  std::uint64_t refused() const { return refused_; }
  /// Held drives dropped because they grew older than max_age before a newer command came.
  std::uint64_t aged_out() const { return aged_out_; }
  /// Safe-stop commands taken.
  std::uint64_t safe_stops() const { return safe_stops_; }
  /// Drive commands taken by age k - j on arrival: [a] for a < kAges - 1, the last entry for
  /// every older one (refused or not), so a run shows how late its loop answers.
  static constexpr std::size_t kAges = 12;
  const std::array<std::uint64_t, kAges>& ages() const { return ages_; }
  /// The step the current drive was computed for (meaningful while it is non-zero).
  std::uint64_t drive_step() const { return drive_step_; }
  const Drive& drive() const { return drive_; }

 private:
  std::uint64_t max_age_;
  Drive drive_ = Drive::Zero();
  std::uint64_t drive_step_ = 0;
  bool halt_ = false;
  std::uint64_t refused_ = 0, aged_out_ = 0, safe_stops_ = 0;
  std::array<std::uint64_t, kAges> ages_{};
};

}  // namespace neuroservo::sim
