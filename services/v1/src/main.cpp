/// neuroservo-v1: the primary visual cortex as a service. rig/frames → v1/state (x_t, radii,
/// validity per object and camera), with the backend its config chooses (regions/backends.hpp;
/// teacher: the classical feature extraction of common/vision; snn: regions/visual_cortex_snn.hpp). One output per input step, with
/// the input's header step; a re-published step is answered again with the same state.
///
/// Config keys: regions::load_visual_cortex_config (regions/service_config.hpp), the reader
/// `neuroservo eval` uses for the same file.
#include <neuroservo/io/runtime.hpp>
#include <neuroservo/msgs/convert.hpp>
#include <neuroservo/regions/backends.hpp>
#include <neuroservo/service/service.hpp>

#include <spdlog/spdlog.h>

#include <opencv2/core.hpp>

using namespace neuroservo;

namespace {

cv::Mat to_mat(const msg::CameraImage& im) {
  if (im.data().size() != static_cast<std::size_t>(im.width()) * im.height() || im.width() < 16 ||
      im.height() < 16)
    throw std::invalid_argument("camera " + std::to_string(im.camera()) + " frame is " +
                                std::to_string(im.width()) + "x" + std::to_string(im.height()) +
                                " with " + std::to_string(im.data().size()) + " bytes");
  // A view of the message's bytes: the extractor only reads it.
  return cv::Mat(static_cast<int>(im.height()), static_cast<int>(im.width()), CV_8UC1,
                 const_cast<unsigned char*>(im.data().data()));
}

}  // namespace

int main(int argc, char** argv) {
  return service::run(
      "v1",
      "Primary visual cortex (backend teacher: classical feature extraction; snn: the spiking "
      "CNN of model:, neuroservo train v1): rig/frames -> "
      "v1/state (x_t, radii, validity).",
      argc, argv, nullptr, [](service::Context& ctx) {
        auto& cfg = ctx.config;
        const auto v1 = regions::make_primary_visual_cortex(regions::load_visual_cortex_config(cfg));

        auto frames = service::input<msg::CameraPair>(ctx, "frames");
        auto writer = service::output<msg::ObjectState>(ctx, "state");
        service::ShadowReporter shadow(ctx, *v1);  // shadow: teacher (regions/shadow.hpp)
        ctx.health().report(msg::HEALTH_OK, "waiting for rig/frames");
        std::optional<std::uint64_t> last_step;
        msg::ObjectState last;
        std::uint64_t answered = 0, repeated = 0;
        while (!io::shutdown_requested()) {
          auto f = frames.wait_take(std::chrono::milliseconds(50));
          if (!f) continue;
          const std::uint64_t k = f->header().step();
          if (last_step && k == *last_step) {  // re-published step: same answer
            last.header(msg::make_header(k, ctx.source()));
            writer.write(last);
            ++repeated;
            continue;
          }
          msg::ObjectState out;
          try {
            const regions::VisualState st =
                v1->step(k, to_mat(f->camera1()), to_mat(f->camera2()));  // k < last: new episode
            out = msg::to_message(st, msg::make_header(k, ctx.source()));
            if (st.all_valid()) {
              ctx.health().report(msg::HEALTH_OK, "all features reliable", k);
            } else {
              ctx.health().report(msg::HEALTH_WARN, "unreliable features (held last)", k);
            }
          } catch (const std::exception& e) {
            out = msg::to_message(regions::VisualState{}, msg::make_header(k, ctx.source()));
            ctx.health().report(msg::HEALTH_ERROR, std::string("bad frame: ") + e.what(), k);
          }
          writer.write(out);
          shadow.publish();
          last = out;
          last_step = k;
          ++answered;
        }
        spdlog::info("answered {} steps ({} re-published)", answered, repeated);
        return 0;
      });
}
