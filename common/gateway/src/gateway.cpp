#include "neuroservo/gateway/gateway.hpp"

#include <neuroservo/control/saturation.hpp>

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace neuroservo::gateway {

const io::Table<InputSpec>& InputSpec::table() {
  static const io::Table<InputSpec> t{
      "InputSpec",
      {{&InputSpec::name, {"name", "input name, e.g. pfc (required)"}},
       {&InputSpec::topic, {"topic", "drive topic, e.g. pfc/torque (required)"}},
       {&InputSpec::required, {"required", "a command waits for it; its silence triggers the safe stop"}}}};
  return t;
}

const io::Table<GatewayParams>& GatewayParams::table() {
  using P = GatewayParams;
  static const io::Table<P> t{
      "GatewayParams",
      {{io::check_only, &P::tau_max, task::TaskParams::table().spec<double>("tau_max")},
       {[](P& p) -> Drive::Base& { return p.axis_max; },
        {"axis_max", io::positive(), "µm/s x6, rad/s x4", "per-axis bound"}},
       {&P::deadline_s, {"deadline_s", io::positive(), "s",
                         "a required input silent this long triggers a safe stop"}}}};
  return t;
}

void GatewayParams::validate(const std::string& owner) const {
  table().check(*this, owner);
  const std::string key = io::join_key(owner, "inputs");
  if (inputs.empty()) throw io::ParamError(key, "must list at least one input");
  bool any_required = false;
  for (std::size_t i = 0; i < inputs.size(); ++i) {
    const auto& in = inputs[i];
    if (in.name.empty() || in.topic.empty())
      throw io::ParamError(key + "[" + std::to_string(i) + "]", "needs a name and a topic");
    any_required |= in.required;
  }
  if (!any_required)
    throw io::ParamError(key, "must have at least one required input (it paces the commands)");
}

Gateway::Gateway(GatewayParams params) : params_(std::move(params)) {
  params_.validate();
  last_seen_.resize(params_.inputs.size());
  has_task_ = !params_.task_from_goal;
}

void Gateway::set_task(const task::TaskParams& task) {
  task.validate("task/goal");
  params_.tau_max = task.tau_max;
  has_task_ = true;
}

std::optional<CommandOut> Gateway::on_input(std::size_t input, std::uint64_t step,
                                            const Drive& tau, Clock::time_point now) {
  if (input >= params_.inputs.size()) throw std::out_of_range("gateway: unknown input index");
  if (last_emitted_ && step < *last_emitted_) return std::nullopt;  // late: step already commanded
  if (last_emitted_ && step == *last_emitted_) {
    // A required input re-delivering the step just commanded (the rig re-published it because
    // its command was lost, e.g. before discovery completed): send the same command again.
    if (params_.inputs[input].required && last_command_) return last_command_;
    return std::nullopt;
  }
  auto& p = pending_[step];
  if (p.got.empty()) p.got.assign(params_.inputs.size(), false);
  if (p.got[input]) return std::nullopt;  // duplicate delivery
  p.got[input] = true;
  last_seen_[input] = now;
  if (!control::all_finite(tau)) {
    ++rejected_;
    p.invalid = true;
    p.invalid_reason = "input '" + params_.inputs[input].name + "' sent a non-finite drive";
  } else {
    p.sum += tau;
  }
  for (std::size_t i = 0; i < params_.inputs.size(); ++i) {
    if (params_.inputs[i].required && !p.got[i]) return std::nullopt;
  }
  CommandOut out = p.invalid     ? make_stop(step, p.invalid_reason)
                   : !has_task_  ? make_stop(step, "no task/goal yet: tau_max unknown")
                                 : make_drive(step);
  pending_.erase(pending_.begin(), pending_.upper_bound(step));
  last_emitted_ = step;
  last_command_ = out;
  if (out.mode == Mode::Drive) {
    armed_ = true;
    stopped_ = false;
  }
  return out;
}

std::optional<CommandOut> Gateway::poll(Clock::time_point now) {
  if (!armed_) return std::nullopt;
  const auto deadline = std::chrono::duration_cast<Clock::duration>(
      std::chrono::duration<double>(params_.deadline_s));
  if (stopped_ && now - last_stop_ < deadline) return std::nullopt;
  for (std::size_t i = 0; i < params_.inputs.size(); ++i) {
    if (!params_.inputs[i].required) continue;
    if (!last_seen_[i] || now - *last_seen_[i] > deadline) {
      std::ostringstream why;
      const double silent = last_seen_[i] ? std::chrono::duration<double>(now - *last_seen_[i]).count() : 0.0;
      why << "input '" << params_.inputs[i].name << "' (" << params_.inputs[i].topic
          << ") missed its deadline of " << params_.deadline_s * 1e3 << " ms (silent for "
          << static_cast<int>(silent * 1e3) << " ms): safe stop";
      stopped_ = true;
      last_stop_ = now;
      const std::uint64_t step = last_emitted_ ? *last_emitted_ + 1 : 0;
      return make_stop(step, why.str());
    }
  }
  return std::nullopt;
}

Bounded bound(const Drive& sum, const Drive& axis_max, double tau_max) {
  const Eigen::VectorXd clamped = control::clamp_axes(sum, axis_max);
  const Eigen::VectorXd sat = control::saturate_norm(clamped, tau_max);
  Bounded out;
  out.tau = sat;
  out.saturated = (sat - sum).cwiseAbs().maxCoeff() > 0.0;
  return out;
}

CommandOut Gateway::make_drive(std::uint64_t step) {
  CommandOut out;
  out.step = step;
  out.mode = Mode::Drive;
  const Bounded b = bound(pending_[step].sum, params_.axis_max, params_.tau_max);
  out.tau = b.tau;
  out.saturated = b.saturated;
  return out;
}

CommandOut Gateway::make_stop(std::uint64_t step, std::string reason) {
  ++safe_stops_;
  CommandOut out;
  out.step = step;
  out.mode = Mode::SafeStop;
  out.reason = std::move(reason);
  return out;
}

}  // namespace neuroservo::gateway
