/// bench_record: the publisher side of the recording measurements (bench/recording/run.sh): renders
/// a few distinct frame pairs of the simulated rig's default scene (noise and defocus on, so they
/// compress like camera images, not like random bytes) and publishes them on rig/frames with its
/// declared QoS at a fixed rate, cycling through them with each step's header:
///   bench_record --downscale D --fps F --seconds S [--distinct N] [--domain ID]
/// Prints one JSON line: sent, late (steps that missed their slot), sent_fps, bytes per sample.
#include <neuroservo/dds/node.hpp>
#include <neuroservo/loop/declaration.hpp>
#include <neuroservo/msgs/msgs.hpp>
#include <neuroservo/sim/render.hpp>
#include <neuroservo/sim/rig.hpp>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <chrono>
#include <iostream>
#include <thread>

namespace msg = neuroservo::msg;
using Clock = std::chrono::steady_clock;

int main(int argc, char** argv) {
  double downscale = 1.0, fps = 15.0, seconds = 10.0;
  int distinct = 4, domain = 0;
  CLI::App app{"publish rendered CameraPair frames on rig/frames at a fixed rate"};
  app.add_option("--downscale", downscale, "binning (1: full resolution 2448x2050)")->capture_default_str();
  app.add_option("--fps", fps, "steps per second")->capture_default_str();
  app.add_option("--seconds", seconds, "how long")->capture_default_str();
  app.add_option("--distinct", distinct, "distinct rendered pairs (noise seeds) to cycle")->capture_default_str();
  app.add_option("--domain", domain, "DDS domain")->capture_default_str();
  CLI11_PARSE(app, argc, argv);

  neuroservo::sim::RigConfig cfg;
  for (auto& c : cfg.cameras) c.downscale = downscale;
  neuroservo::sim::Rig rig(cfg);
  neuroservo::sim::Renderer renderer(cfg.render);
  std::vector<msg::CameraPair> pairs(distinct);
  for (int i = 0; i < distinct; ++i) {
    for (int c = 0; c < 2; ++c) {
      const cv::Mat img = renderer.render(rig, c, static_cast<std::uint64_t>(i + 1));
      msg::CameraImage& out = c == 0 ? pairs[i].camera1() : pairs[i].camera2();
      out.camera(c + 1);
      out.width(img.cols);
      out.height(img.rows);
      out.data().assign(img.datastart, img.dataend);
    }
  }
  const auto& topic = neuroservo::loop::Declaration::get().topic("rig/frames");
  neuroservo::dds::Node node("bench-record", domain, neuroservo::dds::NodeOptions{"", "loopback"});
  neuroservo::dds::Writer<msg::CameraPair> w(node, topic.name, topic.qos);
  if (!w.wait_for_matched(1, std::chrono::seconds(30))) {
    std::cerr << "bench_record: no reader of rig/frames\n";
    return 1;
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(500));  // the reader's side of discovery
  const auto period = std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(1.0 / fps));
  const auto start = Clock::now();
  auto next = start;
  std::uint64_t k = 0, late = 0;
  while (Clock::now() - start < std::chrono::duration<double>(seconds)) {
    msg::CameraPair& p = pairs[k % pairs.size()];
    p.header(msg::make_header(k, "bench"));
    w.write(p);
    ++k;
    next += period;
    const auto now = Clock::now();
    if (now > next) {
      ++late;
      next = now;
    } else {
      std::this_thread::sleep_until(next);
    }
  }
  const double elapsed = std::chrono::duration<double>(Clock::now() - start).count();
  const bool acked = w.wait_for_acknowledgments(std::chrono::seconds(60));
  std::cout << nlohmann::json{{"sent", k}, {"late", late}, {"sent_fps", k / elapsed},
                              {"pair_bytes", 2 * pairs[0].camera1().data().size()},
                              {"acknowledged", acked}}
                   .dump()
            << std::endl;
  return 0;
}
