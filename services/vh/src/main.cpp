/// neuroservo-vh: the high-level visual cortex as a service. v1/state → vh/distance (s_t,
/// [r, θ, φ], overlap), with the teacher backend (regions::HighVisualCortexTeacher: eqs. 9–11 with
/// the certified shortest distance). One output per input step, with the input's header step.
///
/// Config keys (all optional):
///   backend: teacher
///   calibration: FILE       relative to this file (default deploy/config/calibration.yaml)
///   direction: exact        axis from the image angles: exact | eq10 (see high_visual_cortex.hpp)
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
        regions::read_backend(cfg);
        const regions::Calibration cal = regions::read_calibration(cfg);
        regions::HighVisualCortexTeacher::Params p;
        p.direction = cfg.get_choice("direction", p.direction, {"exact", "eq10"});
        cfg.finish();
        const regions::HighVisualCortexTeacher vh(cal, p);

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
