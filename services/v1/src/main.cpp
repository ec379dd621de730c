/// neuroservo-v1: the primary visual cortex as a service. rig/frames → v1/state (x_t, radii,
/// validity per object and camera), with the teacher backend (regions::VisualCortexTeacher: the
/// classical feature extraction of common/vision). One output per input step, with the input's
/// header step; a re-published step is answered again with the same state.
///
/// Config keys: regions::load_visual_cortex_config (regions/service_config.hpp), the reader
/// `neuroservo eval` uses for the same file.
#include <neuroservo/io/runtime.hpp>
#include <neuroservo/regions/service_config.hpp>
#include <neuroservo/regions/visual_cortex.hpp>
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
      "Primary visual cortex (teacher backend: classical feature extraction): rig/frames -> "
      "v1/state (x_t, radii, validity).",
      argc, argv, nullptr, [](service::Context& ctx) {
        auto& cfg = ctx.config;
        const regions::VisualCortexServiceConfig vc = regions::load_visual_cortex_config(cfg);
        regions::VisualCortexTeacher v1(vc.calibration, vc.params);

        dds::Reader<msg::CameraPair> frames(ctx.node(), msg::topic::kFrames, "frames");
        dds::Writer<msg::ObjectState> writer(ctx.node(), msg::topic::kState, "state");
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
          if (last_step && k < *last_step) v1.reset();  // a new episode
          msg::ObjectState out;
          out.header(msg::make_header(k, ctx.source()));
          try {
            const regions::VisualState st = v1.step(to_mat(f->camera1()), to_mat(f->camera2()));
            for (int i = 0; i < 12; ++i) out.x()[i] = st.x[i];
            for (int i = 0; i < 4; ++i) {
              out.radius_px()[i] = st.radius_px[i];
              out.valid()[i] = st.valid[i];
            }
            if (st.all_valid()) {
              ctx.health().report(msg::HEALTH_OK, "all features reliable", k);
            } else {
              ctx.health().report(msg::HEALTH_WARN, "unreliable features (held last)", k);
            }
          } catch (const std::exception& e) {
            for (int i = 0; i < 12; ++i) out.x()[i] = NAN;
            for (int i = 0; i < 4; ++i) {
              out.radius_px()[i] = NAN;
              out.valid()[i] = false;
            }
            ctx.health().report(msg::HEALTH_ERROR, std::string("bad frame: ") + e.what(), k);
          }
          writer.write(out);
          last = out;
          last_step = k;
          ++answered;
        }
        spdlog::info("answered {} steps ({} re-published)", answered, repeated);
        return 0;
      });
}
