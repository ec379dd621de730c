/// neuroservo-pfc_predict: one member of the PFC prediction ensemble as a service (run one process
/// per member, on any host). vh/distance → pfc/prediction/member (the next q distance vectors),
/// with the backend its config chooses (regions/backends.hpp; teacher: a least-squares
/// polynomial predictor over the last m+1 = 5 distances, the member index selecting model order
/// and history; snn: the member's LSM + readout, regions/prediction_snn.hpp, from `model:`,
/// "{member}" replaced by the index). One output per
/// input step, with the input's header step; an empty prediction means nothing to predict from.
///
/// Config keys: regions::load_prediction_member_config (regions/service_config.hpp), the reader
/// `neuroservo eval` uses for the same file.
#include <neuroservo/io/runtime.hpp>
#include <neuroservo/msgs/convert.hpp>
#include <neuroservo/regions/backends.hpp>
#include <neuroservo/regions/prediction.hpp>
#include <neuroservo/regions/prediction_snn.hpp>
#include <neuroservo/service/service.hpp>

#include <spdlog/spdlog.h>

using namespace neuroservo;

int main(int argc, char** argv) {
  int member_override = -1;
  return service::run(
      "pfc_predict",
      "PFC prediction ensemble member (teacher: least-squares polynomial predictor; snn: LSM + "
      "trained readout): vh/distance -> pfc/prediction/member.",
      argc, argv,
      [&](CLI::App& app) {
        app.add_option("--member", member_override, "override config: member index (>= 0)")
            ->check(CLI::NonNegativeNumber);
      },
      [&](service::Context& ctx) {
        auto& cfg = ctx.config;
        regions::PredictionMemberConfig mc = regions::load_prediction_member_config(cfg);
        if (member_override >= 0) mc.params.member = member_override;
        const auto& p = mc.params;
        const auto pm = regions::make_predictor(mc);
        const std::string source = ctx.source() == "pfc_predict"
                                       ? "pfc_predict/" + std::to_string(p.member)
                                       : ctx.source();
        if (const auto* t = dynamic_cast<const regions::PredictionMemberTeacher*>(pm.get()))
          spdlog::info("member {}: order {}, history {}, horizon {}", p.member, t->order(),
                       t->history(), p.horizon);
        if (const auto* n = dynamic_cast<const regions::PredictionMemberSnn*>(pm.get()))
          spdlog::info("member {}: snn, preset {}, trained {} epochs, horizon {}", p.member,
                       n->provenance().preset, n->provenance().epochs, p.horizon);

        auto distances = service::input<msg::Distance>(ctx, "distance");
        auto writer = service::output<msg::MemberPrediction>(ctx, "prediction");
        service::ShadowReporter shadow(ctx, *pm);  // shadow: teacher (regions/shadow.hpp)
        ctx.health().report(msg::HEALTH_OK, "waiting for vh/distance");
        std::uint64_t answered = 0;
        // Liveliness (profile `member`: manual by topic, 2 s lease): every write asserts it; with
        // nothing to write (the rig waits) assert it every 0.5 s, but only while a vh/distance
        // writer is matched, so pfc_summary counts this member alive once it can answer. A member
        // started while the loop runs may be discovered by pfc_summary seconds before it matches
        // vh; asserting then made every round wait pfc_summary's deadline for it meanwhile
        // (2 of 14 joins, 5-6 steps at the deadline each: bench/hosts/ensemble.sh, docs/hosts.md).
        auto asserted = std::chrono::steady_clock::now();
        while (!io::shutdown_requested()) {
          auto d = distances.wait_take(std::chrono::milliseconds(50));
          if (!d) {
            if (distances.matched() > 0 &&
                std::chrono::steady_clock::now() - asserted > std::chrono::milliseconds(500)) {
              writer.assert_liveliness();
              asserted = std::chrono::steady_clock::now();
            }
            continue;
          }
          asserted = std::chrono::steady_clock::now();
          const std::uint64_t k = d->header().step();
          const regions::DistanceEstimate in = msg::from_message(*d);
          const auto pred = pm->step(k, in.s, in.valid);
          writer.write(msg::to_message(pred, p.member, p.horizon, msg::make_header(k, source)));
          shadow.publish();
          ++answered;
          if (pred.empty()) {
            ctx.health().report(msg::HEALTH_WARN, "no valid distance to predict from", k);
          } else {
            ctx.health().report(msg::HEALTH_OK, "predicting", k);
          }
        }
        spdlog::info("answered {} steps", answered);
        return 0;
      });
}
