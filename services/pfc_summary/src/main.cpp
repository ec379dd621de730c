/// neuroservo-pfc_summary: the PFC prediction summary as a service. pfc/prediction/member →
/// pfc/prediction (mean and σ per horizon step over the members heard from), with the backend its
/// config chooses (regions/backends.hpp) summarising the rounds regions::PredictionSummary
/// collects. A step is answered when every member alive arrived, or when its deadline passed with
/// at least one; a re-published step gets a new answer.
///
/// A live ensemble: members may die, restart or join while the loop runs. The member topic's QoS
/// carries a liveliness lease (profile `member`, deploy/fastdds/profiles.xml); the number of
/// member writers alive is the round size (PredictionSummary::set_alive_members), so a dead
/// member costs deadlines only until its lease runs out, not on every step. Membership goes to
/// the log and to `health` whenever it changes ("members: 2 alive of 3 (heard 0, 2; lost 1)"),
/// each summary carries the members it used, and fewer members than `members:` widen σ
/// (PredictionSummary).
///
/// Config keys: regions::load_prediction_summary_config (regions/service_config.hpp), the reader
/// `neuroservo eval` uses for the same file.
#include <neuroservo/io/runtime.hpp>
#include <neuroservo/msgs/convert.hpp>
#include <neuroservo/regions/backends.hpp>
#include <neuroservo/regions/prediction.hpp>
#include <neuroservo/service/service.hpp>

#include <spdlog/spdlog.h>

#include <algorithm>
#include <map>
#include <mutex>
#include <string>
#include <thread>

using namespace neuroservo;

namespace {

/// Who the summary hears from: member index → last step heard, and the writers alive.
class Membership {
 public:
  explicit Membership(int expected) : expected_(expected) {}
  /// A member heard at step k; true when it is new (or back after it was lost).
  bool heard(int member, std::uint64_t k) {
    newest_ = std::max(newest_, k);
    auto [it, added] = last_.try_emplace(member, k);
    const bool back = !added && it->second + kLostAfter <= k;
    it->second = std::max(it->second, k);
    return added || back;
  }
  /// "members: A alive of N (heard i, j; lost l)"; a member is lost when it missed the last
  /// kLostAfter steps the others answered.
  std::string text(int alive) const {
    std::string heard, lost;
    for (const auto& [m, k] : last_) {
      std::string& to = k + kLostAfter > newest_ ? heard : lost;
      if (!to.empty()) to += ", ";
      to += std::to_string(m);
    }
    return "members: " + std::to_string(alive) + " alive of " + std::to_string(expected_) +
           " (heard " + (heard.empty() ? std::string("none") : heard) +
           (lost.empty() ? std::string() : "; lost " + lost) + ")";
  }
  std::uint64_t newest() const { return newest_; }

 private:
  static constexpr std::uint64_t kLostAfter = 3;
  int expected_;
  std::map<int, std::uint64_t> last_;
  std::uint64_t newest_ = 0;
};

}  // namespace

int main(int argc, char** argv) {
  return service::run(
      "pfc_summary",
      "PFC prediction summary (ensemble mean and sigma over the members alive, with a deadline): "
      "pfc/prediction/member -> pfc/prediction.",
      argc, argv, nullptr, [](service::Context& ctx) {
        auto& cfg = ctx.config;
        const regions::PredictionSummaryConfig pc = regions::load_prediction_summary_config(cfg);
        const regions::PredictionSummary::Params& p = pc.params;
        auto summariser = regions::make_prediction_summariser(pc);
        const regions::PredictionSummariser& region = *summariser;  // owned by `summary`
        regions::PredictionSummary summary(p, std::move(summariser));
        Membership membership(p.expected_members);
        std::mutex mutex;
        auto writer = service::output<msg::PredictionSummary>(ctx, "summary");
        service::ShadowReporter shadow(ctx, region);  // shadow: teacher (regions/shadow.hpp)
        std::uint64_t complete = 0, partial = 0, rejected = 0;
        std::string said;  // the last membership line, so it is logged once per change
        auto tell_membership = [&](std::uint64_t k) {
          const std::string text = membership.text(summary.alive_members());
          if (text == said) return;
          said = text;
          spdlog::info("{}", text);
          const bool whole = summary.alive_members() >= p.expected_members &&
                             text.find("; lost") == std::string::npos;
          ctx.health().report(whole ? msg::HEALTH_OK : msg::HEALTH_WARN, text, k);
        };
        auto publish = [&](const regions::SummaryOut& s) {
          writer.write(msg::to_message(s, msg::make_header(s.step, ctx.source())));
          shadow.publish();
          if (s.complete) {
            ++complete;
          } else {
            ++partial;
            ctx.health().report(msg::HEALTH_WARN,
                                "deadline: " + std::to_string(s.members) + " of " +
                                    std::to_string(summary.round_size()) + " members",
                                s.step);
          }
          tell_membership(s.step);
        };
        dds::StatusHooks hooks;
        hooks.liveliness_changed = [&](int alive, int /*not_alive*/) {
          std::lock_guard lock(mutex);
          summary.set_alive_members(alive);
          tell_membership(membership.newest());
        };
        auto members = service::input<msg::MemberPrediction>(
            ctx, "members",
            [&](const msg::MemberPrediction& m, const dds::SampleMeta&) {
              const std::vector<Eigen::Vector3d> pred = msg::prediction_of(m);
              std::lock_guard lock(mutex);
              membership.heard(static_cast<int>(m.member()), m.header().step());
              try {
                if (auto s = summary.add(m.header().step(), static_cast<int>(m.member()), pred,
                                         regions::PredictionSummary::Clock::now()))
                  publish(*s);
              } catch (const std::invalid_argument& e) {
                ++rejected;
                ctx.health().report(msg::HEALTH_WARN, e.what(), m.header().step());
              }
            },
            std::move(hooks));
        ctx.health().report(msg::HEALTH_OK, "waiting for members");
        while (!io::shutdown_requested()) {
          {
            std::lock_guard lock(mutex);
            for (const auto& s : summary.poll(regions::PredictionSummary::Clock::now())) publish(s);
          }
          std::this_thread::sleep_for(std::chrono::milliseconds(2));
        }
        spdlog::info("summaries: {} complete, {} at the deadline; {} member messages rejected",
                     complete, partial, rejected);
        return 0;
      });
}
