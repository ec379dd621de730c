/// `neuroservo calibrate`: regresses the image Jacobians (SPEC §3 "Image Jacobians") by moving
/// each manipulator axis by known steps through the gateway and watching the features of v1/state.
/// The same procedure runs on the simulated rig and on a real one: it reads nothing but v1/state
/// (never rig/truth), and stands where the planner would (publishes msg::Torque on pfc/torque, one
/// per v1/state step, like neuroservo-driver does on rig/truth).
///
/// Per axis j of the 10-D drive (SPEC §1 order; --axes, default all 10) it plays a +step and a −step: `rate` for
/// `--drive-steps` steps (rate = step / (drive_steps · period)), then `--settle-steps` of zero
/// drive so the axis lag decays. The commanded displacement is rate · drive_steps · period (a
/// first-order velocity lag preserves the integral of the command). The feature change between
/// the rest states before and after each move is regressed on the displacement by least squares
/// (Eigen's column-pivoting QR):
///   ᶜᵘJ_w (4×3) once from a's translations and once from b's; the file gets their mean;
///   ᶜᵅJ_w (2×2) of each object from its yaw/pitch moves.
/// v0_px and the lengths cannot be observed by moving axes: they come from --base (the calibration
/// v1 already runs with). The radii are measured: v1's radius_px over |∂v/∂z| of each camera.
#include <neuroservo/dds/node.hpp>
#include <neuroservo/io/runtime.hpp>
#include <neuroservo/msgs/convert.hpp>
#include <neuroservo/regions/calibration.hpp>
#include <neuroservo/service/service.hpp>

#include <Eigen/Dense>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <ctime>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <memory>
#include <numbers>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <tuple>
#include <vector>

#include "command.hpp"
#include "neuroservo/loop/declaration.hpp"

namespace {

/// calibrate's ports in the loop declaration (it stands in pfc_plan's place, watching V1).
const neuroservo::loop::Binding& port(bool input, std::string_view name) {
  const auto& d = neuroservo::loop::Declaration::get();
  return input ? d.input("calibrate", name) : d.output("calibrate", name);
}


namespace dds = neuroservo::dds;
namespace msg = neuroservo::msg;
namespace io = neuroservo::io;
namespace regions = neuroservo::regions;

struct Args {
  std::string out;
  std::string base;
  double step_um = 200.0;
  double step_rad = 0.05;
  double period_s = 0.05;
  int drive_steps = 5;
  int settle_steps = 10;
  int domain = -1;
  std::string participant;
  double timeout_s = 30.0;
  std::vector<int> axes{0, 1, 2, 3, 4, 5, 6, 7, 8, 9};  ///< drive indices to move (SPEC §1 order)
};

constexpr const char* kAxisNames[10] = {"a x", "a y", "a z", "b x", "b y", "b z",
                                         "a yaw", "a pitch", "b yaw", "b pitch"};

/// Wraps an angle difference into (−π, π] (image angles are reported in that range).
double wrap(double a) {
  while (a > std::numbers::pi) a -= 2 * std::numbers::pi;
  while (a <= -std::numbers::pi) a += 2 * std::numbers::pi;
  return a;
}

/// Features of one object at rest: mean of the valid samples of a settle window.
struct Rest {
  Eigen::Vector4d u = Eigen::Vector4d::Zero();     ///< u1, v1, u2, v2 [px]
  Eigen::Vector2d alpha = Eigen::Vector2d::Zero();  ///< α1, α2 [rad]
  Eigen::Vector2d radius_px = Eigen::Vector2d::Zero();
};

bool valid_for(const msg::ObjectState& s, int object) {
  return s.valid()[2 * object] && s.valid()[2 * object + 1];
}

/// The planner's seat in the lockstep loop: answers every v1/state step with one Torque.
class Seat {
 public:
  Seat(dds::Node& node, double timeout_s)
      : writer_(node, port(false, "torque").topic, port(false, "torque").qos),
        reader_(node, port(true, "state").topic, port(true, "state").qos),
        timeout_(std::chrono::duration_cast<std::chrono::milliseconds>(
            std::chrono::duration<double>(timeout_s))) {}

  /// The latest unanswered state (waits for the first one).
  const msg::ObjectState& current() {
    if (!cur_) cur_ = next_new_state();
    return *cur_;
  }
  /// Publishes `tau` for the current step and waits for the next step's state.
  const msg::ObjectState& answer(const std::array<double, 10>& tau) {
    const std::uint64_t k = current().header().step();
    const msg::Torque t = msg::to_torque(msg::to_drive(tau), true, msg::make_header(k, "calibrate"));
    writer_.write(t);
    last_sent_ = t;
    answered_ = k;
    cur_ = next_new_state();
    return *cur_;
  }
  std::uint64_t steps() const { return steps_; }

 private:
  msg::ObjectState next_new_state() {
    const auto deadline = std::chrono::steady_clock::now() + timeout_;
    while (!io::shutdown_requested()) {
      if (std::chrono::steady_clock::now() > deadline) {
        throw std::runtime_error(
            "no new v1/state within --timeout-s " +
            std::to_string(std::chrono::duration<double>(timeout_).count()) +
            " s (are rig, gateway and v1 running on this DDS domain?)");
      }
      auto s = reader_.wait_take(std::chrono::milliseconds(50));
      if (!s) continue;
      const std::uint64_t k = s->header().step();
      if (answered_ && k == *answered_) {  // the step we answered was re-published: resend
        writer_.write(last_sent_);
        continue;
      }
      if (answered_ && k < *answered_) continue;  // stale
      ++steps_;
      return *s;
    }
    throw std::runtime_error("interrupted");
  }
  dds::Writer<msg::Torque> writer_;
  dds::Reader<msg::ObjectState> reader_;
  std::chrono::milliseconds timeout_;
  std::optional<msg::ObjectState> cur_;
  std::optional<std::uint64_t> answered_;
  msg::Torque last_sent_;
  std::uint64_t steps_ = 0;
};

/// Plays zero drive for `steps` steps (0: uses the current state) and averages the object's valid samples of the last
/// min(3, steps) of them; keeps waiting (zero drive, up to `extra` steps) until it has one.
Rest settle(Seat& seat, int object, int steps, int extra) {
  const std::array<double, 10> zero{};
  std::vector<msg::ObjectState> window;
  const int keep = std::min(3, steps);
  if (steps == 0 && valid_for(seat.current(), object)) window.push_back(seat.current());
  for (int i = 0; i < steps; ++i) {
    const auto& s = seat.answer(zero);
    if (i >= steps - keep && valid_for(s, object)) window.push_back(s);
  }
  for (int i = 0; window.empty() && i < extra; ++i) {
    const auto& s = seat.answer(zero);
    if (valid_for(s, object)) window.push_back(s);
  }
  if (window.empty()) {
    throw std::runtime_error("v1 never reported valid features for object " +
                             std::string(object == 0 ? "a" : "b") + " (valid flags false for " +
                             std::to_string(steps + extra) +
                             " steps at rest): check the cameras, the lighting and v1's log");
  }
  Rest r;
  const Eigen::Vector2d alpha0 = msg::to_state(window.front().x()).angles(object);
  for (const auto& s : window) {
    const neuroservo::task::StateX x = msg::to_state(s.x());
    r.u += x.positions(object);
    for (int c = 0; c < neuroservo::task::kCameras; ++c) {
      r.alpha[c] += wrap(x.alpha(object, c) - alpha0[c]);
      r.radius_px[c] += s.radius_px()[neuroservo::task::view(object, c)];
    }
  }
  const double n = static_cast<double>(window.size());
  r.u /= n;
  r.alpha = r.alpha / n + alpha0;
  r.radius_px /= n;
  return r;
}

/// Least squares Y ≈ J X over the rows of Q (inputs) and Y (outputs); throws naming `what` when
/// the inputs do not span every axis. Returns J and the RMS residual.
template <int In, int Out>
std::pair<Eigen::Matrix<double, Out, In>, double> fit(const std::vector<Eigen::Matrix<double, In, 1>>& q,
                                                      const std::vector<Eigen::Matrix<double, Out, 1>>& y,
                                                      const std::string& what) {
  const int m = static_cast<int>(q.size());
  Eigen::MatrixXd Q(m, In), Y(m, Out);
  for (int i = 0; i < m; ++i) {
    Q.row(i) = q[i].transpose();
    Y.row(i) = y[i].transpose();
  }
  Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(Q);
  qr.setThreshold(1e-9);
  if (m < In || qr.rank() < In) {
    throw std::runtime_error("fit of " + what + " is rank deficient: " + std::to_string(m) +
                             " usable moves span " + std::to_string(m ? qr.rank() : 0) + " of " +
                             std::to_string(In) + " axes (moves lacking valid features are dropped)");
  }
  const Eigen::MatrixXd Jt = qr.solve(Y);
  const double rms = std::sqrt((Y - Q * Jt).squaredNorm() / (m * Out));
  return {Jt.transpose(), rms};
}

std::string utc_now() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  std::ostringstream os;
  os << std::put_time(&tm, "%Y-%m-%dT%H:%M:%SZ");
  return os.str();
}

int run_calibration(const Args& a) {
  io::install_signal_handlers();
  const regions::Calibration base = regions::load_calibration(a.base);
  // Fail before moving anything if the result could not be written.
  const auto out_dir = std::filesystem::absolute(a.out).parent_path();
  if (!std::filesystem::is_directory(out_dir)) {
    throw std::runtime_error("--out: folder " + out_dir.string() + " does not exist");
  }
  dds::Node node("calibrate", neuroservo::service::resolve_domain(a.domain),
                 dds::NodeOptions{"", neuroservo::service::resolve_participant(a.participant)});
  // A move the gateway saturated (norm or axis limit) did not travel the commanded distance:
  // watch gateway/command and refuse to fit such a run.
  std::atomic<int> saturated{0};
  dds::Reader<msg::Command> commands(node, port(true, "command").topic, port(true, "command").qos,
                                     [&](const msg::Command& c, const dds::SampleMeta&) {
                                       if (c.saturated()) ++saturated;
                                     });
  Seat seat(node, a.timeout_s);
  std::cout << "calibrate: waiting for v1/state on DDS domain " << node.domain_id() << std::endl;
  seat.current();
  std::cout << "calibrate: v1/state seen at step " << seat.current().header().step() << "; "
            << a.axes.size() << " axes x (+step, -step), " << a.drive_steps << " drive + " << a.settle_steps
            << " settle steps each" << std::endl;

  const int extra = std::max(20, 2 * a.settle_steps);
  std::array<Rest, 2> rest{settle(seat, 0, a.settle_steps, extra),
                           settle(seat, 1, 0, extra)};
  std::array<std::vector<Eigen::Vector3d>, 2> dq_t;
  std::array<std::vector<Eigen::Vector4d>, 2> du_t;
  std::array<std::vector<Eigen::Vector2d>, 2> dq_r, da_r;
  std::array<std::vector<double>, 2> radius_samples[2];  // [object][camera]
  for (int o = 0; o < 2; ++o)
    for (int c = 0; c < 2; ++c) radius_samples[o][c].push_back(rest[o].radius_px[c]);

  for (const int axis : a.axes) {
    const bool rotation = axis >= 6;
    const int object = rotation ? (axis - 6) / 2 : axis / 3;
    const double step = rotation ? a.step_rad : a.step_um;
    const double rate = step / (a.drive_steps * a.period_s);
    for (const double sign : {+1.0, -1.0}) {
      std::array<double, 10> tau{};
      tau[axis] = sign * rate;
      const Rest before = rest[object];
      for (int i = 0; i < a.drive_steps; ++i) seat.answer(tau);
      std::optional<Rest> after;
      try {
        after = settle(seat, object, a.settle_steps, extra);
      } catch (const std::runtime_error& e) {
        std::cout << "calibrate: " << kAxisNames[axis] << (sign > 0 ? " +" : " -")
                  << ": dropped (" << e.what() << ")" << std::endl;
        continue;
      }
      rest[object] = *after;
      const double moved = sign * rate * a.drive_steps * a.period_s;
      for (int c = 0; c < 2; ++c) radius_samples[object][c].push_back(after->radius_px[c]);
      std::cout << "calibrate: " << kAxisNames[axis] << std::showpos << " " << moved
                << std::noshowpos << (rotation ? " rad" : " um") << ": ";
      if (rotation) {
        Eigen::Vector2d dq = Eigen::Vector2d::Zero();
        dq[(axis - 6) % 2] = moved;
        const Eigen::Vector2d da{wrap(after->alpha[0] - before.alpha[0]),
                                 wrap(after->alpha[1] - before.alpha[1])};
        dq_r[object].push_back(dq);
        da_r[object].push_back(da);
        std::cout << "d alpha = (" << da[0] << ", " << da[1] << ") rad";
      } else {
        Eigen::Vector3d dq = Eigen::Vector3d::Zero();
        dq[axis % 3] = moved;
        const Eigen::Vector4d du = after->u - before.u;
        dq_t[object].push_back(dq);
        du_t[object].push_back(du);
        std::cout << "d u = (" << du[0] << ", " << du[1] << ", " << du[2] << ", " << du[3]
                  << ") px";
      }
      std::cout << " [step " << seat.current().header().step() << "]" << std::endl;
    }
  }

  if (saturated > 0) {
    throw std::runtime_error(
        "the gateway saturated " + std::to_string(saturated.load()) +
        " commands: a move's rate (step / (drive steps x period)) exceeds its tau_max or axis_max; "
        "use a smaller --step-um/--step-rad or more --drive-steps");
  }
  const auto [Ja, res_a] = fit<3, 4>(dq_t[0], du_t[0], "J_u from a's translations");
  const auto [Jb, res_b] = fit<3, 4>(dq_t[1], du_t[1], "J_u from b's translations");
  // J_alpha of an object whose rotation axes were both left out of --axes keeps --base's value.
  auto rotations_moved = [&](int o) {
    return std::count(a.axes.begin(), a.axes.end(), 6 + 2 * o) > 0 ||
           std::count(a.axes.begin(), a.axes.end(), 7 + 2 * o) > 0;
  };
  std::array<Eigen::Matrix2d, 2> Jalpha = base.J_alpha;
  std::array<double, 2> res_alpha{NAN, NAN};
  for (int o = 0; o < 2; ++o) {
    if (!rotations_moved(o)) continue;
    std::tie(Jalpha[o], res_alpha[o]) =
        fit<2, 2>(dq_r[o], da_r[o], std::string("J_alpha of ") + (o == 0 ? "a" : "b"));
  }
  const Eigen::Matrix2d& Jalpha_a = Jalpha[0];
  const Eigen::Matrix2d& Jalpha_b = Jalpha[1];
  auto res_text = [&](int o) {
    return rotations_moved(o) ? std::to_string(res_alpha[o]) + " rad"
                              : std::string("not measured (from --base)");
  };
  const Eigen::Matrix<double, 4, 3> Ju = 0.5 * (Ja + Jb);
  const double disagreement = (Ja - Jb).norm() / Ju.norm();
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(Ju);
  const auto sv = svd.singularValues();
  if (!(sv[2] > 1e-9 * sv[0])) {
    std::ostringstream os;
    os << "fit is rank deficient: J_u has singular values " << sv.transpose()
       << " (needs rank 3: some translation axis does not move the image)";
    throw std::runtime_error(os.str());
  }

  const Eigen::IOFormat fmt(6, 0, ", ", "; ", "", "", "[", "]");
  std::cout << "calibrate: J_u from a = " << Ja.format(fmt) << " px/um, residual " << res_a
            << " px\n"
            << "calibrate: J_u from b = " << Jb.format(fmt) << " px/um, residual " << res_b
            << " px\n"
            << "calibrate: a/b disagreement |J_a - J_b| / |J_u| = " << disagreement << "\n"
            << "calibrate: J_alpha_a = " << Jalpha_a.format(fmt) << ", residual " << res_text(0)
            << "\n"
            << "calibrate: J_alpha_b = " << Jalpha_b.format(fmt) << ", residual " << res_text(1)
            << std::endl;

  regions::Calibration cal = base;
  cal.J_u = Ju;
  cal.J_alpha = Jalpha;
  for (int o = 0; o < 2; ++o) {
    double sum = 0;
    int n = 0;
    for (int c = 0; c < 2; ++c) {
      for (double r : radius_samples[o][c]) {
        sum += r / cal.px_per_um(c);
        ++n;
      }
    }
    if (n > 0) cal.radius_um[o] = sum / n;
  }
  const std::string date = utc_now();
  cal.source = "neuroservo calibrate " + date;
  cal.validate();
  std::ostringstream h;
  h << "source: neuroservo calibrate\n"
    << "date: " << date << "\n"
    << "steps: " << a.step_um << " um, " << a.step_rad << " rad; " << a.drive_steps
    << " drive + " << a.settle_steps << " settle steps of " << a.period_s << " s each\n"
    << "residuals (RMS): J_u from a " << res_a << " px, from b " << res_b
    << " px (a/b relative disagreement " << disagreement << "; J_u is their mean); J_alpha_a "
    << res_text(0) << ", J_alpha_b " << res_text(1) << "\n"
    << "radius_um measured from v1's radius_px; v0_px and length_um from " << a.base;
  regions::save_calibration(a.out, cal, h.str());
  std::cout << "calibrate: wrote " << a.out << " (" << seat.steps() << " steps, radii "
            << cal.radius_um[0] << ", " << cal.radius_um[1] << " um)" << std::endl;
  return 0;
}

neuroservo::cli::Registration reg{
    "calibrate",
    "Regress the image Jacobians by moving each axis through the gateway; write a calibration file",
    [](CLI::App& app) -> neuroservo::cli::Run {
      auto a = std::make_shared<Args>();
      app.add_option("--out", a->out, "calibration file to write (YAML, regions' format)")
          ->required()
          ->option_text("FILE");
      app.add_option("--base", a->base,
                     "calibration file v1 runs with: v0_px and length_um are copied from it (moving "
                     "axes cannot observe them)")
          ->required()
          ->option_text("FILE")
          ->check(CLI::ExistingFile);
      app.add_option("--step-um", a->step_um, "translation step per move [um], > 0")
          ->capture_default_str()
          ->check(CLI::PositiveNumber);
      app.add_option("--step-rad", a->step_rad, "rotation step per move [rad], in [1e-6, 0.5]")
          ->capture_default_str()
          ->check(CLI::Range(1e-6, 0.5));
      app.add_option("--drive-steps", a->drive_steps,
                     "rig steps a move is driven for (rate = step / (drive steps x period)), >= 1")
          ->capture_default_str()
          ->check(CLI::Range(1, 1000));
      app.add_option("--settle-steps", a->settle_steps,
                     "zero-drive rig steps after each move so the axis lag decays, >= 1")
          ->capture_default_str()
          ->check(CLI::Range(1, 1000));
      app.add_option("--period-s", a->period_s, "the rig's control period [s] (rig period_s), > 0")
          ->capture_default_str()
          ->check(CLI::PositiveNumber);
      app.add_option("--domain", a->domain,
                     "DDS domain id [0, 232] (default: $NEUROSERVO_DOMAIN_ID, else 0)")
          ->check(CLI::Range(0, 232));
      app.add_option("--dds-participant", a->participant,
                     "participant profile: neuroservo (all interfaces) or loopback (127.0.0.1 "
                     "only); default $NEUROSERVO_DDS_PARTICIPANT, else neuroservo")
          ->check(CLI::IsMember({"neuroservo", "loopback"}));
      app.add_option("--axes", a->axes,
                     "drive axes to move, 0-9 in SPEC §1 order (a x y z, b x y z, a yaw pitch, b yaw "
                     "pitch); every translation is needed; an object whose two rotation axes are "
                     "both left out keeps --base's J_alpha")
          ->capture_default_str()
          ->check(CLI::Range(0, 9))
          ->delimiter(',');
      app.add_option("--timeout-s", a->timeout_s,
                     "fail when no new v1/state arrives for this long [s], > 0")
          ->capture_default_str()
          ->check(CLI::PositiveNumber);
      app.footer(
          "Stands where the planner would: publishes pfc/torque once per v1/state step (start rig,\n"
          "gateway and v1 first). For each axis of --axes (default all 10) it drives a +step and a\n"
          "-step, then "
          "regresses J_u (4x3 px/um; from a and from b, written as their\n"
          "mean) and J_alpha per object (2x2 rad/rad) by least squares, printing each fit's RMS\n"
          "residual. Radii are measured; v0_px and length_um are copied from --base. Fails if v1\n"
          "never reports valid features, a fit is rank deficient, or the gateway saturated a move.\n"
          "Exit status 0 on success.");
      return [a]() -> int { return run_calibration(*a); };
    }};

}  // namespace
