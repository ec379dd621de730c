/// bench_dds: inter-process transport measurements of NeuroServo's DDS layer, beside raw Fast DDS.
/// Run the roles in separate processes (bench/dds/run.sh does it and prints the table):
///   bench_dds frames-sub --seconds S [--impl neuroservo]     counts CameraPair, gaps, latency
///   bench_dds frames-pub --seconds S --fps F [--width W --height H]
///   bench_dds pong --impl neuroservo|raw                      echoes Command on bench/pong
///   bench_dds ping --impl neuroservo|raw --count N --rate R   one-way latency = RTT/2
/// The raw implementation uses the Fast DDS API directly, with the same generated types, the same
/// XML profiles (participant "loopback", writer/reader profile "control") and the same listener
/// style, so the ratio shows what common/dds costs.
#include <neuroservo/dds/node.hpp>
#include <neuroservo/io/home.hpp>
#include <neuroservo/msgs/msgs.hpp>

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <csignal>
#include <iostream>
#include <mutex>
#include <random>
#include <thread>

namespace fdds = eprosima::fastdds::dds;
namespace nsdds = neuroservo::dds;
namespace msg = neuroservo::msg;
using Clock = std::chrono::steady_clock;

namespace {

std::atomic<bool> g_stop{false};

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  const auto i = static_cast<std::size_t>(std::clamp(p / 100.0 * (v.size() - 1), 0.0, double(v.size() - 1)));
  return v[i];
}

// ----------------------------------------------------------------------------------- raw Fast DDS
/// The same pattern written directly against Fast DDS 2.9.
class RawEndpoint {
 public:
  RawEndpoint(int domain, const std::string& profiles) {
    auto* f = fdds::DomainParticipantFactory::get_instance();
    f->load_XML_profiles_file(profiles);
    participant_ = f->create_participant_with_profile(domain, "loopback");
    if (!participant_) throw std::runtime_error("raw: no participant");
    type_ = fdds::TypeSupport(new msg::CommandPubSubType());
    type_.register_type(participant_);
    pub_ = participant_->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
    sub_ = participant_->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
  }
  ~RawEndpoint() {
    participant_->delete_contained_entities();
    fdds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
  }
  fdds::DataWriter* writer(const std::string& topic) {
    auto* t = participant_->create_topic(topic, type_.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
    return pub_->create_datawriter_with_profile(t, "control");
  }
  fdds::DataReader* reader(const std::string& topic, fdds::DataReaderListener* l) {
    auto* t = participant_->create_topic(topic, type_.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
    return sub_->create_datareader_with_profile(t, "control", l);
  }

 private:
  fdds::DomainParticipant* participant_ = nullptr;
  fdds::TypeSupport type_;
  fdds::Publisher* pub_ = nullptr;
  fdds::Subscriber* sub_ = nullptr;
};

struct RawListener : fdds::DataReaderListener {
  std::function<void(const msg::Command&)> cb;
  void on_data_available(fdds::DataReader* r) override {
    msg::Command c;
    fdds::SampleInfo info;
    while (r->take_next_sample(&c, &info) == ReturnCode_t::RETCODE_OK) {
      if (info.valid_data) cb(c);
    }
  }
};

/// Ping/pong transport: send a Command, get a callback per Command received on the other topic.
class Link {
 public:
  virtual ~Link() = default;
  virtual void send(const msg::Command&) = 0;
  virtual bool matched() = 0;
};

class NeuroservoLink : public Link {
 public:
  NeuroservoLink(int domain, const std::string& out, const std::string& in,
                 std::function<void(const msg::Command&)> cb)
      : node_("bench", domain, nsdds::NodeOptions{"", "loopback"}),
        writer_(node_, out, "control"),
        reader_(node_, in, "control", [cb](const msg::Command& c, const nsdds::SampleMeta&) { cb(c); }) {}
  void send(const msg::Command& c) override { writer_.write(c); }
  bool matched() override { return writer_.matched() > 0 && reader_.matched() > 0; }

 private:
  nsdds::Node node_;
  nsdds::Writer<msg::Command> writer_;
  nsdds::Reader<msg::Command> reader_;
};

class RawLink : public Link {
 public:
  RawLink(int domain, const std::string& profiles, const std::string& out, const std::string& in,
          std::function<void(const msg::Command&)> cb)
      : ep_(domain, profiles) {
    listener_.cb = std::move(cb);
    writer_ = ep_.writer(nsdds::wire_topic_name(out));
    reader_ = ep_.reader(nsdds::wire_topic_name(in), &listener_);
  }
  ~RawLink() override { reader_->set_listener(nullptr); }
  void send(const msg::Command& c) override { writer_->write(const_cast<msg::Command*>(&c)); }
  bool matched() override {
    fdds::PublicationMatchedStatus p;
    writer_->get_publication_matched_status(p);
    fdds::SubscriptionMatchedStatus s;
    reader_->get_subscription_matched_status(s);
    return p.current_count > 0 && s.current_count > 0;
  }

 private:
  RawEndpoint ep_;
  RawListener listener_;
  fdds::DataWriter* writer_ = nullptr;
  fdds::DataReader* reader_ = nullptr;
};

std::unique_ptr<Link> make_link(const std::string& impl, int domain, const std::string& profiles,
                                const std::string& out, const std::string& in,
                                std::function<void(const msg::Command&)> cb) {
  if (impl == "raw") return std::make_unique<RawLink>(domain, profiles, out, in, std::move(cb));
  return std::make_unique<NeuroservoLink>(domain, out, in, std::move(cb));
}

bool wait_matched(Link& l, double seconds) {
  const auto end = Clock::now() + std::chrono::duration<double>(seconds);
  while (!l.matched()) {
    if (Clock::now() > end || g_stop) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return true;
}

int pong(const std::string& impl, int domain, const std::string& profiles, double seconds) {
  Link* self = nullptr;
  auto link = make_link(impl, domain, profiles, "bench/pong", "bench/ping",
                        [&](const msg::Command& c) { if (self) self->send(c); });
  self = link.get();
  const auto end = Clock::now() + std::chrono::duration<double>(seconds);
  while (!g_stop && Clock::now() < end) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  return 0;
}

int ping(const std::string& impl, int domain, const std::string& profiles, int count, double rate) {
  std::mutex m;
  std::condition_variable cv;
  std::uint64_t got_step = UINT64_MAX;
  Clock::time_point got_at;
  auto link = make_link(impl, domain, profiles, "bench/ping", "bench/pong", [&](const msg::Command& c) {
    const auto now = Clock::now();
    std::lock_guard l(m);
    got_step = c.header().step();
    got_at = now;
    cv.notify_all();
  });
  if (!wait_matched(*link, 20)) {
    std::cerr << "ping: pong not found\n";
    return 1;
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  std::vector<double> one_way_us;
  int lost = 0;
  const auto period = std::chrono::duration<double>(1.0 / rate);
  for (int i = 0; i < count + 50 && !g_stop; ++i) {
    msg::Command c;
    c.header().step(static_cast<std::uint64_t>(i));
    for (int k = 0; k < 10; ++k) c.tau()[k] = 0.1 * k;
    const auto t0 = Clock::now();
    link->send(c);
    std::unique_lock l(m);
    if (!cv.wait_for(l, std::chrono::seconds(1), [&] { return got_step == std::uint64_t(i); })) {
      ++lost;
      continue;
    }
    if (i >= 50) one_way_us.push_back(std::chrono::duration<double, std::micro>(got_at - t0).count() / 2);
    l.unlock();
    std::this_thread::sleep_until(t0 + period);
  }
  nlohmann::json j{{"impl", impl}, {"samples", one_way_us.size()}, {"lost", lost},
                   {"p50_us", percentile(one_way_us, 50)}, {"p90_us", percentile(one_way_us, 90)},
                   {"p99_us", percentile(one_way_us, 99)}, {"max_us", percentile(one_way_us, 100)}};
  std::cout << j.dump() << std::endl;
  return 0;
}

// ----------------------------------------------------------------------------------------- frames
int frames_pub(int domain, double seconds, double fps, int width, int height,
               const std::string& participant) {
  nsdds::Node node("bench-frames-pub", domain, nsdds::NodeOptions{"", participant});
  nsdds::Writer<msg::CameraPair> w(node, "bench/frames", "frames");
  if (!w.wait_for_matched(1, std::chrono::seconds(20))) {
    std::cerr << "frames-pub: no subscriber\n";
    return 1;
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  msg::CameraPair pair;
  std::mt19937 rng(1);
  for (auto* img : {&pair.camera1(), &pair.camera2()}) {
    img->width(width);
    img->height(height);
    img->data().resize(std::size_t(width) * height);
    for (auto& b : img->data()) b = static_cast<std::uint8_t>(rng());
  }
  pair.camera1().camera(1);
  pair.camera2().camera(2);
  const auto period = std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(1.0 / fps));
  const auto start = Clock::now();
  auto next = start;
  std::uint64_t k = 0, late = 0;
  while (!g_stop && Clock::now() - start < std::chrono::duration<double>(seconds)) {
    pair.header(msg::make_header(k, "bench"));
    pair.camera1().data()[0] = static_cast<std::uint8_t>(k);  // the frame changes every step
    w.write(pair);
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
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  const double elapsed = std::chrono::duration<double>(Clock::now() - start).count();
  std::cout << nlohmann::json{{"role", "pub"}, {"sent", k}, {"late", late}, {"target_fps", fps},
                              {"sent_fps", k / elapsed}}.dump() << std::endl;
  return 0;
}

int frames_sub(int domain, double seconds, const std::string& topic,
               const std::string& participant) {
  nsdds::Node node("bench-frames-sub", domain, nsdds::NodeOptions{"", participant});
  std::mutex m;
  std::vector<double> latency_ms;
  std::optional<std::uint64_t> first, last;
  std::uint64_t received = 0, gaps = 0, missing = 0, bytes = 0;
  Clock::time_point t_first, t_last;
  nsdds::Reader<msg::CameraPair> r(node, topic, "frames", [&](const msg::CameraPair& p, const nsdds::SampleMeta& meta) {
    std::lock_guard l(m);
    const auto now = Clock::now();
    const auto k = p.header().step();
    if (!first) {
      first = k;
      t_first = now;
    } else if (k > *last + 1) {
      ++gaps;
      missing += k - *last - 1;
    }
    last = k;
    t_last = now;
    ++received;
    bytes += p.camera1().data().size() + p.camera2().data().size();
    latency_ms.push_back((meta.receive_stamp_ns - p.header().stamp_ns()) * 1e-6);
  });
  const auto end = Clock::now() + std::chrono::duration<double>(seconds);
  while (!g_stop && Clock::now() < end) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  std::lock_guard l(m);
  const double span = received > 1 ? std::chrono::duration<double>(t_last - t_first).count() : NAN;
  std::cout << nlohmann::json{{"role", "sub"}, {"received", received}, {"gaps", gaps},
                              {"missing", missing},
                              {"first_step", first ? nlohmann::json(*first) : nlohmann::json(nullptr)},
                              {"last_step", last ? nlohmann::json(*last) : nlohmann::json(nullptr)},
                              {"fps", received > 1 ? (received - 1) / span : 0.0},
                              {"MB_per_s", received > 1 ? bytes / span / 1e6 : 0.0},
                              {"latency_p50_ms", percentile(latency_ms, 50)},
                              {"latency_p99_ms", percentile(latency_ms, 99)}}.dump()
            << std::endl;
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  std::signal(SIGINT, [](int) { g_stop = true; });
  std::signal(SIGTERM, [](int) { g_stop = true; });
  CLI::App app{"bench_dds: inter-process transport of NeuroServo's DDS layer beside raw Fast DDS"};
  int domain = 199;
  std::string impl = "neuroservo", profiles = neuroservo::io::resolve_data("deploy/fastdds/profiles.xml");
  double seconds = 10, fps = 15, rate = 200;
  int count = 2000, width = 2448, height = 2050;
  std::string topic = "bench/frames";
  std::string participant = "loopback";
  app.add_option("--domain", domain, "DDS domain id")->capture_default_str();
  app.add_option("--impl", impl, "neuroservo or raw")->check(CLI::IsMember({"neuroservo", "raw"}))->capture_default_str();
  app.add_option("--participant", participant,
                 "participant profile of frames-pub/frames-sub (lan: between hosts, docs/hosts.md)")
      ->capture_default_str();
  app.add_option("--profiles", profiles, "Fast DDS XML profiles")->capture_default_str();
  auto* s_ping = app.add_subcommand("ping", "one-way latency of Command (RTT/2), prints JSON");
  s_ping->add_option("--count", count)->capture_default_str();
  s_ping->add_option("--rate", rate, "pings per second")->capture_default_str();
  auto* s_pong = app.add_subcommand("pong", "echo Command back");
  s_pong->add_option("--seconds", seconds)->capture_default_str();
  auto* s_fpub = app.add_subcommand("frames-pub", "publish CameraPair at a fixed rate");
  s_fpub->add_option("--seconds", seconds)->capture_default_str();
  s_fpub->add_option("--fps", fps)->capture_default_str();
  s_fpub->add_option("--width", width)->capture_default_str();
  s_fpub->add_option("--height", height)->capture_default_str();
  auto* s_fsub = app.add_subcommand("frames-sub", "count CameraPair, gaps, latency");
  s_fsub->add_option("--seconds", seconds)->capture_default_str();
  s_fsub->add_option("--topic", topic, "bench/frames, or rig/frames to watch the rig service")->capture_default_str();
  app.require_subcommand(1);
  CLI11_PARSE(app, argc, argv);
  try {
    if (s_ping->parsed()) return ping(impl, domain, profiles, count, rate);
    if (s_pong->parsed()) return pong(impl, domain, profiles, seconds);
    if (s_fpub->parsed()) return frames_pub(domain, seconds, fps, width, height, participant);
    if (s_fsub->parsed()) return frames_sub(domain, seconds, topic, participant);
  } catch (const std::exception& e) {
    std::cerr << "bench_dds: " << e.what() << "\n";
    return 1;
  }
  return 2;
}
