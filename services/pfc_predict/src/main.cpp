/// neuroservo-pfc_predict: one member of the PFC prediction ensemble as a service (run one process
/// per member, on any host). vh/distance → pfc/prediction/member (the next q distance vectors),
/// with the teacher backend (regions::PredictionMember: a least-squares polynomial predictor over
/// the last m+1 = 5 distances; the member index selects model order and history). One output per
/// input step, with the input's header step; an empty prediction means nothing to predict from.
///
/// Config keys: regions::load_prediction_member_config (regions/service_config.hpp), the reader
/// `neuroservo eval` uses for the same file.
#include <neuroservo/io/runtime.hpp>
#include <neuroservo/regions/prediction.hpp>
#include <neuroservo/regions/service_config.hpp>
#include <neuroservo/service/service.hpp>

#include <spdlog/spdlog.h>

using namespace neuroservo;

int main(int argc, char** argv) {
  int member_override = -1;
  return service::run(
      "pfc_predict",
      "PFC prediction ensemble member (teacher backend: least-squares polynomial predictor): "
      "vh/distance -> pfc/prediction/member.",
      argc, argv,
      [&](CLI::App& app) {
        app.add_option("--member", member_override, "override config: member index (>= 0)")
            ->check(CLI::NonNegativeNumber);
      },
      [&](service::Context& ctx) {
        auto& cfg = ctx.config;
        regions::PredictionMember::Params p = regions::load_prediction_member_config(cfg);
        if (member_override >= 0) p.member = member_override;
        regions::PredictionMember pm(p);
        const std::string source = ctx.source() == "pfc_predict"
                                       ? "pfc_predict/" + std::to_string(p.member)
                                       : ctx.source();
        spdlog::info("member {}: order {}, history {}, horizon {}", p.member, pm.order(),
                     pm.history(), p.horizon);

        dds::Reader<msg::Distance> distances(ctx.node(), msg::topic::kDistance, "state");
        dds::Writer<msg::MemberPrediction> writer(ctx.node(), msg::topic::kMemberPrediction,
                                                  "state");
        ctx.health().report(msg::HEALTH_OK, "waiting for vh/distance");
        std::uint64_t answered = 0;
        while (!io::shutdown_requested()) {
          auto d = distances.wait_take(std::chrono::milliseconds(50));
          if (!d) continue;
          const std::uint64_t k = d->header().step();
          const Eigen::Vector3d s(d->s()[0], d->s()[1], d->s()[2]);
          const auto pred = pm.step(k, s, d->valid());
          msg::MemberPrediction out;
          out.header(msg::make_header(k, source));
          out.member(static_cast<std::uint32_t>(p.member));
          out.horizon(static_cast<std::uint32_t>(p.horizon));
          for (const auto& v : pred)
            for (int i = 0; i < 3; ++i) out.s().push_back(v[i]);
          writer.write(out);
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
