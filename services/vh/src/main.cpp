/// neuroservo-vh: the high-level visual cortex as a service. v1/state → vh/distance (s_t,
/// [r, θ, φ], overlap), with the backend its config chooses (regions/backends.hpp; teacher:
/// eqs. 9–11 with the certified shortest distance; snn: the trained network of `model:`,
/// regions/high_visual_cortex_snn.hpp). The message is the same for both. One output per input step, with the input's header step.
///
/// Config keys: regions::load_high_visual_cortex_config (regions/service_config.hpp), the reader
/// `neuroservo eval` uses for the same file.
#include <neuroservo/io/runtime.hpp>
#include <neuroservo/msgs/convert.hpp>
#include <neuroservo/regions/backends.hpp>
#include <neuroservo/service/service.hpp>

#include <spdlog/spdlog.h>

using namespace neuroservo;

int main(int argc, char** argv) {
  return service::run(
      "vh",
      "High-level visual cortex (backend teacher: eqs. 9-11, or snn: a trained network, config "
      "'model:'): v1/state -> vh/distance.", argc,
      argv, nullptr, [](service::Context& ctx) {
        auto& cfg = ctx.config;
        const auto vh = regions::make_high_visual_cortex(regions::load_high_visual_cortex_config(cfg));

        auto states = service::input<msg::ObjectState>(ctx, "state");
        auto writer = service::output<msg::Distance>(ctx, "distance");
        service::ShadowReporter shadow(ctx, *vh);  // shadow: teacher (regions/shadow.hpp)
        ctx.health().report(msg::HEALTH_OK, "waiting for v1/state");
        std::uint64_t answered = 0, invalid = 0;
        while (!io::shutdown_requested()) {
          auto st = states.wait_take(std::chrono::milliseconds(50));
          if (!st) continue;
          const std::uint64_t k = st->header().step();
          const regions::DistanceEstimate d = vh->step(k, msg::to_state(st->x()));
          writer.write(msg::to_message(d, msg::make_header(k, ctx.source())));
          shadow.publish();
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
