/// neuroservo-vh: the high-level visual cortex as a service. v1/state → vh/distance (s_t,
/// [r, θ, φ], overlap), with the teacher backend (regions::HighVisualCortexTeacher: eqs. 9–11 with
/// the certified shortest distance). One output per input step, with the input's header step.
///
/// Config keys: regions::load_high_visual_cortex_config (regions/service_config.hpp), the reader
/// `neuroservo eval` uses for the same file.
#include <neuroservo/io/runtime.hpp>
#include <neuroservo/regions/high_visual_cortex.hpp>
#include <neuroservo/regions/service_config.hpp>
#include <neuroservo/service/service.hpp>

#include <spdlog/spdlog.h>

using namespace neuroservo;

int main(int argc, char** argv) {
  return service::run(
      "vh",
      "High-level visual cortex (teacher backend: eqs. 9-11): v1/state -> vh/distance.", argc,
      argv, nullptr, [](service::Context& ctx) {
        auto& cfg = ctx.config;
        const regions::HighVisualCortexServiceConfig hc =
            regions::load_high_visual_cortex_config(cfg);
        const regions::HighVisualCortexTeacher vh(hc.calibration, hc.params);

        dds::Reader<msg::ObjectState> states(ctx.node(), msg::topic::kState, "state");
        dds::Writer<msg::Distance> writer(ctx.node(), msg::topic::kDistance, "state");
        ctx.health().report(msg::HEALTH_OK, "waiting for v1/state");
        std::uint64_t answered = 0, invalid = 0;
        while (!io::shutdown_requested()) {
          auto st = states.wait_take(std::chrono::milliseconds(50));
          if (!st) continue;
          const std::uint64_t k = st->header().step();
          Eigen::Matrix<double, 12, 1> x;
          for (int i = 0; i < 12; ++i) x[i] = st->x()[i];
          const regions::DistanceEstimate d = vh.estimate(x);
          msg::Distance out;
          out.header(msg::make_header(k, ctx.source()));
          for (int i = 0; i < 3; ++i) out.s()[i] = d.s[i];
          out.r(d.sph.r);
          out.theta(d.sph.theta);
          out.phi(d.sph.phi);
          out.overlap(d.overlap);
          out.valid(d.valid);
          writer.write(out);
          ++answered;
          if (d.valid) {
            ctx.health().report(msg::HEALTH_OK, "distance ok", k);
          } else {
            ++invalid;
            ctx.health().report(msg::HEALTH_WARN, "no distance: " + d.reason, k);
          }
        }
        spdlog::info("answered {} steps ({} without a valid distance)", answered, invalid);
        return 0;
      });
}
