/// `neuroservo record`: records the loop's topics into an MCAP file (common/mcap). Type-agnostic:
/// each sample is kept as DDS delivered it (dds::RawReader: the serialized payload with its 4-byte
/// encapsulation header), one channel per declared topic (message encoding cdr, the topic's QoS
/// profile in the channel metadata, log time = receive time, publish time = the writer's source
/// timestamp), one omgidl schema per message type. The readers use each topic's declared reader
/// profile with the history widened to keep-all; samples DDS reports lost are counted and printed.
///
/// Samples are queued by the DDS threads and written by one writer thread, so a slow disk never
/// stalls delivery. Chunks are flushed at least every --flush-s, so a SIGKILL loses at most that
/// much; SIGINT/SIGTERM (or --duration) close the file cleanly. A write error (full disk) stops the
/// recording with exit code 1 and leaves a file without footer, which readers report as not closed.
#include <neuroservo/dds/raw.hpp>
#include <neuroservo/io/runtime.hpp>
#include <neuroservo/mcap/writer.hpp>
#include <neuroservo/msgs/schemas.hpp>
#include <neuroservo/service/service.hpp>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <exception>
#include <iomanip>
#include <iostream>
#include <map>
#include <memory>
#include <mutex>
#include <thread>

#include "command.hpp"
#include "recording.hpp"

namespace {

namespace dds = neuroservo::dds;
namespace io = neuroservo::io;
namespace mcap = neuroservo::mcap;
namespace rec = neuroservo::cli::recording;

struct Args {
  std::string out;
  std::vector<std::string> topics;
  bool all = false;
  std::string compression = "zstd";
  std::uint64_t chunk_size = 1u << 20;
  double flush_s = 1.0;
  double duration_s = 0.0;
  int domain = -1;
  std::string profiles;
  std::string participant;
};

struct Pending {
  std::uint16_t channel;
  std::uint64_t log_time, publish_time;
  std::vector<std::uint8_t> bytes;
};

/// The queue between the DDS threads and the writer thread.
class Queue {
 public:
  void push(Pending p) {
    {
      std::lock_guard lock(m_);
      q_.push_back(std::move(p));
      peak_ = std::max(peak_, q_.size());
    }
    cv_.notify_one();
  }
  /// Waits up to `timeout` for samples; moves them all into `out`.
  void drain(std::deque<Pending>& out, std::chrono::milliseconds timeout) {
    std::unique_lock lock(m_);
    cv_.wait_for(lock, timeout, [&] { return !q_.empty(); });
    out.swap(q_);
  }
  std::size_t peak() const {
    std::lock_guard lock(m_);
    return peak_;
  }

 private:
  mutable std::mutex m_;
  std::condition_variable cv_;
  std::deque<Pending> q_;
  std::size_t peak_ = 0;
};

int run_record(const Args& a) {
  io::install_signal_handlers();
  const std::vector<neuroservo::loop::Topic> topics = rec::declared_topics(a.topics);
  mcap::WriterOptions options;
  options.compression = mcap::parse_compression(a.compression);
  options.chunk_size = a.chunk_size;
  options.library = "neuroservo record 0.1.0";
  // The file first: an unwritable path fails before joining DDS.
  mcap::Writer writer(a.out, options);
  std::vector<std::uint16_t> channels;
  for (const auto& t : topics) {
    const auto& schema = neuroservo::msgs::omgidl_schema(t.message);
    const auto sid = writer.add_schema(std::string(schema.type_name), rec::kSchemaEncoding,
                                       std::string(schema.text));
    channels.push_back(writer.add_channel(sid, t.name, rec::kMessageEncoding,
                                          {{rec::kQosKey, t.qos}, {rec::kMessageKey, t.message}}));
  }
  writer.flush();

  dds::Node node("record", neuroservo::service::resolve_domain(a.domain),
                 dds::NodeOptions{a.profiles, rec::participant(a.participant)});
  Queue queue;
  std::vector<std::unique_ptr<std::atomic<std::uint64_t>>> received, lost;
  std::vector<dds::RawReader> readers;
  for (std::size_t i = 0; i < topics.size(); ++i) {
    received.push_back(std::make_unique<std::atomic<std::uint64_t>>(0));
    lost.push_back(std::make_unique<std::atomic<std::uint64_t>>(0));
  }
  for (std::size_t i = 0; i < topics.size(); ++i) {
    const std::uint16_t channel = channels[i];
    auto* count = received[i].get();
    auto* lost_count = lost[i].get();
    dds::StatusHooks hooks;
    hooks.sample_lost = [lost_count](int total) { lost_count->store(static_cast<std::uint64_t>(total)); };
    const auto& schema = neuroservo::msgs::omgidl_schema(topics[i].message);
    readers.emplace_back(node, topics[i].name, std::string(schema.type_name), topics[i].qos,
                         [&queue, channel, count](dds::RawSample& s, const dds::SampleMeta& m) {
                           ++*count;
                           queue.push({channel, static_cast<std::uint64_t>(m.receive_stamp_ns),
                                       static_cast<std::uint64_t>(m.source_stamp_ns),
                                       std::move(s.bytes)});
                         },
                         hooks, /*keep_all=*/true);
  }
  std::cout << "record: recording " << topics.size() << " topics to " << a.out << " (" << a.compression
            << ") on DDS domain " << node.domain_id() << std::endl;

  // The writer thread: drains the queue, flushes a chunk at least every flush_s.
  std::atomic<bool> stop{false};
  std::exception_ptr failure;
  std::vector<std::uint32_t> sequence(channels.size(), 0);
  std::map<std::uint16_t, std::uint64_t> written;
  std::thread writer_thread([&] {
    try {
      std::deque<Pending> batch;
      auto last_flush = std::chrono::steady_clock::now();
      const auto flush_every = std::chrono::duration<double>(a.flush_s);
      while (true) {
        const bool last = stop.load();
        queue.drain(batch, std::chrono::milliseconds(20));
        for (auto& p : batch) {
          writer.write(p.channel, sequence[p.channel]++, p.log_time, p.publish_time, p.bytes.data(),
                       p.bytes.size());
          ++written[p.channel];
        }
        batch.clear();
        if (std::chrono::steady_clock::now() - last_flush >= flush_every) {
          writer.flush();
          last_flush = std::chrono::steady_clock::now();
        }
        if (last) break;  // drained once more after the readers stopped
      }
    } catch (...) {
      failure = std::current_exception();
      io::request_shutdown();
    }
  });

  const auto start = std::chrono::steady_clock::now();
  while (!io::shutdown_requested()) {
    if (a.duration_s > 0 &&
        std::chrono::steady_clock::now() - start >= std::chrono::duration<double>(a.duration_s)) {
      break;
    }
    io::sleep_or_shutdown(std::chrono::milliseconds(50));
  }
  readers.clear();  // no callback runs after this
  stop = true;
  writer_thread.join();
  if (failure) std::rethrow_exception(failure);
  writer.close();

  bool any_lost = false;
  for (std::size_t i = 0; i < topics.size(); ++i) {
    std::cout << "record: " << std::left << std::setw(24) << topics[i].name << std::right
              << std::setw(9) << written[channels[i]] << " recorded";
    if (*lost[i] > 0) {
      std::cout << ", " << *lost[i] << " lost";
      any_lost = true;
    }
    std::cout << "\n";
  }
  std::cout << "record: closed " << a.out << " (" << writer.bytes_written() << " bytes, "
            << writer.message_count() << " messages, queue peak " << queue.peak() << ")"
            << (any_lost ? "; samples were lost (see above)" : "") << std::endl;
  return 0;
}

neuroservo::cli::Registration reg{
    "record",
    "Record the loop's topics into an MCAP file (type-agnostic, readable by standard MCAP tools)",
    [](CLI::App& app) -> neuroservo::cli::Run {
      auto a = std::make_shared<Args>();
      app.add_option("-o,--out", a->out, "MCAP file to write (replaced if it exists)")
          ->required()
          ->option_text("FILE.mcap");
      auto* topics = app.add_option("--topics", a->topics,
                                    "declared topics to record (default: all of them)")
                         ->option_text("TOPIC ...");
      app.add_flag("--all", a->all, "record every declared topic (the default)")->excludes(topics);
      app.add_option("--compression", a->compression, "chunk compression")
          ->capture_default_str()
          ->check(CLI::IsMember({"zstd", "lz4", "none"}));
      app.add_option("--chunk-size", a->chunk_size,
                     "uncompressed bytes per chunk before it is written, >= 1024")
          ->capture_default_str()
          ->check(CLI::Range(std::uint64_t{1024}, std::uint64_t{1} << 32));
      app.add_option("--flush-s", a->flush_s,
                     "write the open chunk at least this often [s] (what a SIGKILL can lose), > 0")
          ->capture_default_str()
          ->check(CLI::PositiveNumber);
      app.add_option("--duration", a->duration_s, "stop after this many seconds (0: until SIGINT/SIGTERM)")
          ->capture_default_str()
          ->check(CLI::NonNegativeNumber);
      app.add_option("--domain", a->domain,
                     "DDS domain id [0, 232] (default: $NEUROSERVO_DOMAIN_ID, else 0)")
          ->check(CLI::Range(0, 232));
      app.add_option("--dds-profiles", a->profiles,
                     "Fast DDS profiles file (default: $NEUROSERVO_DDS_PROFILES, else the home's "
                     "deploy/fastdds/profiles.xml)")
          ->option_text("FILE");
      app.add_option("--dds-participant", a->participant,
                     "participant profile (default $NEUROSERVO_DDS_PARTICIPANT, else neuroservo)");
      app.footer(
          "One MCAP channel per topic (message encoding cdr, metadata qos_profile and message),\n"
          "one omgidl schema per message type; chunked, indexed, with a summary and CRCs.\n"
          "SIGINT/SIGTERM close the file; after a SIGKILL every flushed chunk still reads and\n"
          "`neuroservo info` says the file was not closed. Exit status 0 when closed, 1 on a\n"
          "write error (the file is then left without a footer).");
      return [a]() -> int { return run_record(*a); };
    }};

}  // namespace
