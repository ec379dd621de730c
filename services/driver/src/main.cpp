/// neuroservo-driver: a scripted driver for bring-up, demos and tests. It stands where the
/// planner would (publishes pfc/torque by default) and plays a list of drive segments, one drive
/// per rig step: on rig/truth of step k it publishes the drive of step k. At the end it prints what
/// happened to the objects (from rig/truth; a driver is a test tool, not a controller) and exits.
///
/// Config:
///   topic: pfc/torque
///   segments:                 # played in order
///     - {steps: 40, tau: [100, 0, 0,  0, 0, 0,  0, 0,  0, 0]}   # a moves +x at 100 µm/s
///   summary: FILE             # optional: also write the summary as JSON
#include <neuroservo/io/runtime.hpp>
#include <neuroservo/msgs/convert.hpp>
#include <neuroservo/service/service.hpp>

#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

#include <Eigen/Core>
#include <cmath>
#include <fstream>
#include <iostream>

using namespace neuroservo;

namespace {

struct Segment {
  std::uint64_t steps = 0;
  std::array<double, 10> tau{};
};

struct Record {
  Eigen::Vector3d pa_start, pb_start, pa_end, pb_end;
  Eigen::Vector4d rot_start, rot_end;  // a yaw, a pitch, b yaw, b pitch
  double r_min = INFINITY;
  bool seen = false;
};

Eigen::Vector3d p_of(const msg::ObjectPose& o) { return {o.p()[0], o.p()[1], o.p()[2]}; }
Eigen::Vector4d rot_of(const msg::RigTruth& t) {
  return {t.a().yaw(), t.a().pitch(), t.b().yaw(), t.b().pitch()};
}

}  // namespace

int main(int argc, char** argv) {
  return service::run(
      "driver",
      "Scripted driver: plays drive segments on pfc/torque, one per rig step (synchronised on "
      "rig/truth), then prints what the objects did and exits.",
      argc, argv, nullptr, [](service::Context& ctx) {
        auto& cfg = ctx.config;
        const auto topic =
            cfg.get<std::string>("topic", loop::Declaration::get().output("driver", "torque").topic);
        const auto summary_file = cfg.get<std::string>("summary", "");
        std::vector<Segment> segments;
        if (auto list = cfg.raw("segments")) {
          if (!list->IsSequence()) cfg.fail("segments", "must be a list of {steps, tau}");
          for (std::size_t i = 0; i < list->size(); ++i) {
            io::ConfigReader s((*list)[i], cfg.origin(),
                               cfg.full_key("segments[" + std::to_string(i) + "]"));
            Segment seg;
            const auto n = s.require<long long>("steps");
            if (n <= 0) s.fail("steps", "must be > 0, got " + std::to_string(n));
            seg.steps = static_cast<std::uint64_t>(n);
            const auto tau = s.get_vector("tau", {}, 10);
            std::copy(tau.begin(), tau.end(), seg.tau.begin());
            s.finish();
            segments.push_back(seg);
          }
        } else {
          segments = {{40, {200, 0, 0, 0, 0, 0, 0, 0, 0, 0}},
                      {40, {0, 0, 0, 0, -200, 0, 0, 0, 0, 0}},
                      {40, {0, 0, 0, 0, 0, 0, 0, 0, 0, 0}}};
        }
        cfg.finish();
        std::uint64_t total = 0;
        for (const auto& s : segments) total += s.steps;

        std::vector<Record> records(segments.size());
        std::uint64_t played = 0;
        dds::Writer<msg::Torque> writer(ctx.node(), topic,
                                        loop::Declaration::get().output("driver", "torque").qos);
        std::optional<std::uint64_t> first_step;
        msg::Torque last_sent;
        auto truth = service::input<msg::RigTruth>(ctx, "truth");
        spdlog::info("playing {} segments ({} steps) on {}", segments.size(), total, topic);

        while (!io::shutdown_requested()) {
          auto t = truth.wait_take(std::chrono::milliseconds(50));
          if (!t) continue;
          const std::uint64_t k = t->header().step();
          if (!first_step) first_step = k;
          if (k + 1 < *first_step + played) continue;  // older than the last answered step
          if (played > 0 && k + 1 == *first_step + played) {
            // The rig re-published the step we answered: its command was lost. Answer again.
            writer.write(last_sent);
            continue;
          }
          const std::uint64_t idx = k - *first_step;
          // Segment of step idx; the state at a segment's first step is its start, the state
          // after its last drive (first step of the next one, or idx == total) is its end.
          std::uint64_t acc = 0;
          std::size_t seg = segments.size();
          for (std::size_t i = 0; i < segments.size(); ++i) {
            if (idx < acc + segments[i].steps) {
              seg = i;
              break;
            }
            acc += segments[i].steps;
          }
          if (idx == acc && seg > 0 && seg <= segments.size()) {
            records[seg - 1].pa_end = p_of(t->a());
            records[seg - 1].pb_end = p_of(t->b());
            records[seg - 1].rot_end = rot_of(*t);
          }
          if (seg == segments.size()) break;  // script done, final state recorded
          auto& rec = records[seg];
          if (!rec.seen) {
            rec.seen = true;
            rec.pa_start = rec.pa_end = p_of(t->a());
            rec.pb_start = rec.pb_end = p_of(t->b());
            rec.rot_start = rec.rot_end = rot_of(*t);
          }
          if (t->distance_valid()) rec.r_min = std::min(rec.r_min, t->r());
          const msg::Torque out =
              msg::to_torque(msg::to_drive(segments[seg].tau), true, msg::make_header(k, ctx.source()));
          writer.write(out);
          last_sent = out;
          ++played;
        }
        if (io::shutdown_requested() && played < total) {
          spdlog::warn("stopped after {} of {} steps", played, total);
        }

        nlohmann::json j;
        j["steps_played"] = played;
        j["steps_scripted"] = total;
        std::cout << "driver summary (" << played << "/" << total << " steps):\n";
        for (std::size_t i = 0; i < segments.size(); ++i) {
          const auto& r = records[i];
          if (!r.seen) continue;
          const Eigen::Vector3d da = r.pa_end - r.pa_start, db = r.pb_end - r.pb_start;
          const Eigen::Vector4d dr = r.rot_end - r.rot_start;
          std::cout << "  segment " << i << " (" << segments[i].steps << " steps, tau = [";
          for (int k = 0; k < 10; ++k) std::cout << (k ? ", " : "") << segments[i].tau[k];
          std::cout << "]): a moved (" << da.x() << ", " << da.y() << ", " << da.z()
                    << ") um, b moved (" << db.x() << ", " << db.y() << ", " << db.z() << ") um";
          if (dr.cwiseAbs().maxCoeff() > 1e-9) {
            std::cout << ", turned a (yaw " << dr[0] << ", pitch " << dr[1] << ") b (yaw " << dr[2]
                      << ", pitch " << dr[3] << ") rad";
          }
          if (std::isfinite(r.r_min)) std::cout << ", closest distance " << r.r_min << " um";
          std::cout << "\n";
          j["segments"].push_back({{"steps", segments[i].steps},
                                   {"tau", segments[i].tau},
                                   {"a_moved_um", {da.x(), da.y(), da.z()}},
                                   {"b_moved_um", {db.x(), db.y(), db.z()}},
                                   {"turned_rad", {dr[0], dr[1], dr[2], dr[3]}},
                                   {"r_min_um", std::isfinite(r.r_min) ? nlohmann::json(r.r_min)
                                                                       : nlohmann::json(nullptr)}});
        }
        std::cout.flush();
        if (!summary_file.empty()) {
          std::ofstream(summary_file) << j.dump(2) << "\n";
        }
        return played == total ? 0 : 1;
      });
}
