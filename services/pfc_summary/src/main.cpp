/// neuroservo-pfc_summary: the PFC prediction summary as a service. pfc/prediction/member →
/// pfc/prediction (mean and σ per horizon step over the members heard from), with the backend its
/// config chooses (regions/backends.hpp) summarising the rounds regions::PredictionSummary
/// collects. A step is answered when all expected members arrived,
/// or when its deadline passed with at least one; a re-published step gets a new answer.
///
/// Config keys: regions::load_prediction_summary_config (regions/service_config.hpp), the reader
/// `neuroservo eval` uses for the same file.
#include <neuroservo/io/runtime.hpp>
#include <neuroservo/msgs/convert.hpp>
#include <neuroservo/regions/backends.hpp>
#include <neuroservo/regions/prediction.hpp>
#include <neuroservo/service/service.hpp>

#include <spdlog/spdlog.h>

#include <mutex>
#include <thread>

using namespace neuroservo;

int main(int argc, char** argv) {
  return service::run(
      "pfc_summary",
      "PFC prediction summary (teacher backend: ensemble mean and sigma with a deadline): "
      "pfc/prediction/member -> pfc/prediction.",
      argc, argv, nullptr, [](service::Context& ctx) {
        auto& cfg = ctx.config;
        const regions::PredictionSummaryConfig pc = regions::load_prediction_summary_config(cfg);
        const regions::PredictionSummary::Params& p = pc.params;
        regions::PredictionSummary summary(p, regions::make_prediction_summariser(pc));
        std::mutex mutex;
        auto writer = service::output<msg::PredictionSummary>(ctx, "summary");
        std::uint64_t complete = 0, partial = 0, rejected = 0;
        auto publish = [&](const regions::SummaryOut& s) {
          writer.write(msg::to_message(s, msg::make_header(s.step, ctx.source())));
          if (s.complete) {
            ++complete;
            ctx.health().report(msg::HEALTH_OK, "all members", s.step);
          } else {
            ++partial;
            ctx.health().report(msg::HEALTH_WARN,
                                "deadline: " + std::to_string(s.members) + " of " +
                                    std::to_string(p.expected_members) + " members",
                                s.step);
          }
        };
        auto members = service::input<msg::MemberPrediction>(
            ctx, "members", [&](const msg::MemberPrediction& m, const dds::SampleMeta&) {
              const std::vector<Eigen::Vector3d> pred = msg::prediction_of(m);
              std::lock_guard lock(mutex);
              try {
                if (auto s = summary.add(m.header().step(), static_cast<int>(m.member()), pred,
                                         regions::PredictionSummary::Clock::now()))
                  publish(*s);
              } catch (const std::invalid_argument& e) {
                ++rejected;
                ctx.health().report(msg::HEALTH_WARN, e.what(), m.header().step());
              }
            });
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
