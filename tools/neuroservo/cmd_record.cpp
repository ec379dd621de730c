/// `neuroservo record`: records the loop's topics into an MCAP file (common/mcap). Type-agnostic:
/// each sample is kept as DDS delivered it (dds::RawReader: the serialized payload with its 4-byte
/// encapsulation header), one channel per declared topic (message encoding cdr, the topic's QoS
/// profile in the channel metadata, log time = receive time, publish time = the writer's source
/// timestamp), one omgidl schema per message type. The readers use each topic's declared reader
/// profile with the history widened to keep-all; samples DDS reports lost are counted and printed.
///
/// Samples are queued by the DDS threads and written by one writer thread, so a slow write stalls
/// delivery only once --queue-mb of samples wait (bench/recording/results.txt: at full resolution
/// on a loaded host the writer thread, not the disk, is what falls behind). Chunks are flushed at least every --flush-s, so a SIGKILL loses at most that
/// much; SIGINT/SIGTERM (or --duration) close the file cleanly. A write error (full disk) stops the
/// recording with exit code 1 and leaves a file without footer, which readers report as not closed.
///
/// A reliable volatile writer sends a reader only what it writes after it matched that reader, so
/// a recorder that joins while the loop runs misses a topic's first steps. `--wait-writers TOPIC[=N]`
/// holds back the readers of the rig's topics until the named topics have N writers: a rig that
/// waits for its readers then starts step 0 only once the regions' answers reach the recorder. A
/// rig topic outside --topics then gets a best-effort reader that keeps nothing, so that a replay
/// recorded beside (deploy/replay.yaml) can wait for this recorder the same way.
#include <neuroservo/dds/raw.hpp>
#include <neuroservo/io/runtime.hpp>
#include <neuroservo/mcap/writer.hpp>
#include <neuroservo/msgs/schemas.hpp>
#include <neuroservo/service/service.hpp>

#include <algorithm>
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
#include <set>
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
  double queue_mb = 2000.0;
  std::vector<std::string> wait_writers;  ///< TOPIC or TOPIC=N
};

/// One --wait-writers topic: recorded topic and how many writers it must have matched.
struct WaitWriters {
  std::string topic;
  int count = 1;
  bool said = false;
};

/// The rig's outputs (the declaration's node "rig"): what --wait-writers holds back.
std::set<std::string> rig_topics() {
  std::set<std::string> out;
  for (const auto& b : neuroservo::loop::Declaration::get().node("rig").outputs) out.insert(b.topic);
  return out;
}

/// --wait-writers' TOPIC[=N] items, checked against the recorded topics. Throws
/// std::invalid_argument naming the item.
std::vector<WaitWriters> parse_wait_writers(const std::vector<std::string>& items,
                                            const std::vector<neuroservo::loop::Topic>& recorded) {
  const std::set<std::string> rig = rig_topics();
  std::vector<WaitWriters> out;
  for (const auto& item : items) {
    WaitWriters w;
    const auto eq = item.find('=');
    w.topic = item.substr(0, eq);
    if (eq != std::string::npos) {
      const std::string n = item.substr(eq + 1);
      std::size_t used = 0;
      try {
        w.count = std::stoi(n, &used);
      } catch (const std::exception&) {
        used = 0;
      }
      if (used == 0 || used != n.size() || w.count < 1 || w.count > 1000)
        throw std::invalid_argument("--wait-writers: '" + item + "': N must be an integer in [1, 1000]");
    }
    const bool is_recorded = std::any_of(recorded.begin(), recorded.end(),
                                         [&](const auto& t) { return t.name == w.topic; });
    if (!is_recorded)
      throw std::invalid_argument("--wait-writers: '" + w.topic + "' is not a recorded topic");
    if (rig.count(w.topic))
      throw std::invalid_argument("--wait-writers: '" + w.topic +
                                  "' is written by the rig, whose topics are the ones held back");
    out.push_back(w);
  }
  return out;
}

struct Pending {
  std::uint16_t channel;
  std::uint64_t log_time, publish_time;
  std::vector<std::uint8_t> bytes;
};

/// The queue between the DDS threads and the writer thread. Bounded in bytes: when the writer
/// thread is that far behind, push() waits (the DDS reader stops taking, and reliability holds the
/// samples at the DDS writer, which counts as lost what its history no longer has), so a recorder
/// that cannot keep up loses counted samples instead of all the memory.
class Queue {
 public:
  explicit Queue(std::size_t max_bytes) : max_bytes_(max_bytes) {}
  void push(Pending p) {
    {
      std::unique_lock lock(m_);
      room_.wait(lock, [&] { return closed_ || bytes_ == 0 || bytes_ + p.bytes.size() <= max_bytes_; });
      bytes_ += p.bytes.size();
      q_.push_back(std::move(p));
      peak_ = std::max(peak_, q_.size());
      peak_bytes_ = std::max(peak_bytes_, bytes_);
    }
    cv_.notify_one();
  }
  /// Waits up to `timeout` for samples; moves them all into `out`. Their room is given back by
  /// done() once they are written.
  void drain(std::deque<Pending>& out, std::chrono::milliseconds timeout) {
    std::unique_lock lock(m_);
    cv_.wait_for(lock, timeout, [&] { return !q_.empty(); });
    out.swap(q_);
  }
  void done(std::size_t bytes) {
    {
      std::lock_guard lock(m_);
      bytes_ -= bytes;
    }
    room_.notify_all();
  }
  /// push() no longer waits (the writer thread has failed).
  void close() {
    {
      std::lock_guard lock(m_);
      closed_ = true;
    }
    room_.notify_all();
  }
  std::size_t peak() const {
    std::lock_guard lock(m_);
    return peak_;
  }
  std::size_t peak_bytes() const {
    std::lock_guard lock(m_);
    return peak_bytes_;
  }

 private:
  mutable std::mutex m_;
  std::condition_variable cv_, room_;
  std::deque<Pending> q_;
  std::size_t max_bytes_, bytes_ = 0, peak_ = 0, peak_bytes_ = 0;
  bool closed_ = false;
};

/// One recorded topic: its channel, its reader and its counts.
struct Recorded {
  std::string topic;
  std::string type_name;
  std::uint16_t channel = 0;
  std::atomic<std::uint64_t> received{0}, lost{0};
  /// When DDS first and last reported a loss [s since the recording started]: where in the run.
  std::atomic<double> first_loss_s{-1.0}, last_loss_s{-1.0};
  dds::RawReader reader;
};

/// What `--all` makes of a discovered endpoint's topic: the schema of a type of idl/, else none.
const neuroservo::msgs::OmgIdlSchema* known_schema(const std::string& type_name) {
  for (const auto& s : neuroservo::msgs::omgidl_schemas())
    if (s.type_name == type_name) return &s;
  return nullptr;
}

int run_record(const Args& a) {
  io::install_signal_handlers();
  const std::vector<neuroservo::loop::Topic> topics = rec::declared_topics(a.topics);
  std::vector<WaitWriters> waits = parse_wait_writers(a.wait_writers, topics);
  mcap::WriterOptions options;
  options.compression = mcap::parse_compression(a.compression);
  options.chunk_size = a.chunk_size;
  options.library = "neuroservo record 0.1.0";
  // The file first: an unwritable path fails before joining DDS.
  mcap::Writer writer(a.out, options);
  // The writer thread writes messages while the main thread may add a discovered topic's channel.
  std::mutex writer_mutex;

  dds::NodeOptions node_options{a.profiles, neuroservo::service::resolve_participant(a.participant)};
  node_options.discover_endpoints = a.all;
  dds::Node node("record", neuroservo::service::resolve_domain(a.domain), node_options);
  Queue queue(static_cast<std::size_t>(a.queue_mb * 1e6));
  // Stable addresses: the readers' callbacks hold their Recorded.
  std::deque<Recorded> recorded;
  std::map<std::string, Recorded*> by_topic;
  const auto started = std::chrono::steady_clock::now();

  // Adds a channel (and its schema: none for a type outside idl/) and then its reader, so the
  // channel record precedes every message on it.
  auto add = [&](const std::string& topic, const std::string& type_name,
                 const neuroservo::msgs::OmgIdlSchema* schema, const std::string& profile,
                 dds::ReaderQos qos) {
    Recorded& r = recorded.emplace_back();
    r.topic = topic;
    r.type_name = type_name;
    {
      std::lock_guard lock(writer_mutex);
      std::map<std::string, std::string> metadata{{rec::kQosKey, profile}};
      std::uint16_t sid = 0;
      if (schema) {
        metadata[rec::kMessageKey] = std::string(schema->message);
        sid = writer.add_schema(std::string(schema->type_name), rec::kSchemaEncoding,
                                std::string(schema->text));
      } else {
        metadata[rec::kTypeKey] = type_name;
      }
      r.channel = writer.add_channel(sid, topic, rec::kMessageEncoding, metadata);
    }
    by_topic[topic] = &r;
    dds::StatusHooks hooks;
    hooks.sample_lost = [&r, started](int total) {
      const double t = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
      if (r.first_loss_s < 0) r.first_loss_s = t;
      r.last_loss_s = t;
      r.lost.store(static_cast<std::uint64_t>(total));
    };
    qos.keep_all = true;
    r.reader = dds::RawReader(node, topic, type_name, profile,
                              [&queue, &r](dds::RawSample& s, const dds::SampleMeta& m) {
                                ++r.received;
                                queue.push({r.channel, static_cast<std::uint64_t>(m.receive_stamp_ns),
                                            static_cast<std::uint64_t>(m.source_stamp_ns),
                                            std::move(s.bytes)});
                              },
                              hooks, qos);
  };
  // With --wait-writers the rig's topics are read only once the named topics have their
  // writers: a rig that waits for its readers (--wait-readers, --wait-goal-readers) then starts
  // step 0 only when what the loop answers it with reaches this recorder from that step on.
  const std::set<std::string> held = waits.empty() ? std::set<std::string>{} : rig_topics();
  auto add_declared = [&](bool rig) {
    for (const auto& t : topics) {
      if (held.count(t.name) != static_cast<std::size_t>(rig)) continue;
      const auto& schema = neuroservo::msgs::omgidl_schema(t.message);
      add(t.name, std::string(schema.type_name), &schema, t.qos, {});
    }
    std::lock_guard lock(writer_mutex);
    writer.flush();
  };
  add_declared(false);
  std::cout << "record: recording " << topics.size() << " topics"
            << (a.all ? " and every topic discovered on the domain" : "") << " to " << a.out << " ("
            << a.compression << ") on DDS domain " << node.domain_id() << std::endl;
  if (!waits.empty()) {
    std::cout << "record: waiting for the writers of";
    for (const auto& w : waits) std::cout << " " << w.topic << (w.count > 1 ? "=" + std::to_string(w.count) : "");
    std::cout << " before reading the rig's topics" << std::endl;
  }
  // Opens the gate once every --wait-writers topic has its writers; true once open.
  bool gate_open = waits.empty();
  std::deque<dds::RawReader> presence;  // readers of rig topics not recorded (opened with the gate)
  auto try_open_gate = [&] {
    if (gate_open) return;
    bool all = true;
    for (auto& w : waits) {
      const int n = by_topic.at(w.topic)->reader.matched();
      if (n >= w.count && !w.said) {
        std::cout << "record: " << w.topic << " has " << n << " writer(s)" << std::endl;
        w.said = true;
      }
      all = all && n >= w.count;
    }
    if (!all) return;
    add_declared(true);
    // A rig topic this recorder does not keep (a replay's rig/frames, when only the regions'
    // answers are recorded) still gets a reader, best effort so that it never holds the writer
    // back: a rig or replay waiting for N readers counts this recorder only once it is ready.
    for (const auto& b : neuroservo::loop::Declaration::get().node("rig").outputs) {
      if (by_topic.count(b.topic)) continue;
      dds::ReaderQos qos;
      qos.reliable = false;
      qos.transient_local = false;
      const auto& schema = neuroservo::msgs::omgidl_schema(b.message);
      presence.emplace_back(node, b.topic, std::string(schema.type_name), b.qos,
                            [](dds::RawSample&, const dds::SampleMeta&) {}, dds::StatusHooks{}, qos);
      std::cout << "record: reading " << b.topic << " (not recorded: a reader a waiting rig or "
                << "replay counts)" << std::endl;
    }
    gate_open = true;
    std::cout << "record: reading the rig's topics" << std::endl;
  };

  // --all: a topic discovered on the domain that the declaration does not have. Its reader takes
  // the profile "state" with the reliability and durability the discovered endpoint has, so that
  // it matches: a discovered writer offers at least that, and
  // the writers a discovered reader matches do too. Said once per topic: a type outside
  // idl/ (recorded without a schema), a keyed type and a name outside rt/ (not recorded).
  std::set<std::string> said;
  auto discovered = [&](const dds::DiscoveredEndpoint& e) {
    const auto say = [&](const std::string& key, const std::string& what) {
      if (said.insert(key).second) std::cout << "record: warning: " << what << std::endl;
    };
    const auto name = dds::topic_from_wire(e.wire_topic);
    if (!name) {
      say(e.wire_topic, "DDS topic '" + e.wire_topic + "' (type " + e.type_name +
                            ") is not a ROS 2 topic (rt/ prefix): not recorded");
      return;
    }
    if (!gate_open && held.count(*name)) return;  // declared: added when the gate opens
    if (const auto it = by_topic.find(*name); it != by_topic.end()) {
      if (it->second->type_name != e.type_name) {
        say(*name + "\n" + e.type_name, "topic " + *name + " also has type " + e.type_name +
                                            "; only its type " + it->second->type_name +
                                            " is recorded");
      }
      return;
    }
    if (e.keyed) {
      say(*name, "topic " + *name + " (type " + e.type_name +
                     ") is keyed: a type-agnostic reader cannot match it; not recorded");
      return;
    }
    const auto* schema = known_schema(e.type_name);
    // Not a declared topic (those are all recorded already): match what was discovered.
    dds::ReaderQos qos;
    qos.reliable = e.reliable;
    qos.transient_local = e.transient_local;
    // "state", not "latched" for a transient-local one: replay takes latched channels for states
    // published as they come, and Fast DDS's default writer durability is transient local anyway.
    const std::string profile = "state";
    if (!schema) {
      say(*name, "topic " + *name + " has type " + e.type_name +
                     ", which is not a message of idl/: recorded without a schema (MCAP schema "
                     "id 0; its bytes are kept, but tools cannot decode them)");
    }
    add(*name, e.type_name, schema, profile, qos);
    std::cout << "record: discovered " << *name << " (" << e.type_name << ")" << std::endl;
  };

  // The writer thread: drains the queue, flushes a chunk at least every flush_s.
  std::atomic<bool> stop{false};
  std::exception_ptr failure;
  std::map<std::uint16_t, std::uint32_t> sequence;
  std::map<std::uint16_t, std::uint64_t> written;
  std::thread writer_thread([&] {
    try {
      std::deque<Pending> batch;
      auto last_flush = std::chrono::steady_clock::now();
      const auto flush_every = std::chrono::duration<double>(a.flush_s);
      while (true) {
        const bool last = stop.load();
        queue.drain(batch, std::chrono::milliseconds(20));
        std::lock_guard lock(writer_mutex);
        for (auto& p : batch) {
          writer.write(p.channel, sequence[p.channel]++, p.log_time, p.publish_time, p.bytes.data(),
                       p.bytes.size());
          ++written[p.channel];
          queue.done(p.bytes.size());
          std::vector<std::uint8_t>().swap(p.bytes);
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
      queue.close();
      io::request_shutdown();
    }
  });

  const auto start = std::chrono::steady_clock::now();
  while (!io::shutdown_requested()) {
    try_open_gate();
    if (a.duration_s > 0 &&
        std::chrono::steady_clock::now() - start >= std::chrono::duration<double>(a.duration_s)) {
      break;
    }
    for (const auto& e : node.take_discovered()) {
      try {
        discovered(e);
      } catch (const std::exception& ex) {
        // One topic that cannot be read (e.g. a type name clash) does not end the recording.
        std::cout << "record: warning: cannot record " << e.wire_topic << ": " << ex.what() << std::endl;
      }
    }
    io::sleep_or_shutdown(std::chrono::milliseconds(50));
  }
  for (auto& r : recorded) r.reader = {};  // no callback runs after this
  stop = true;
  writer_thread.join();
  if (failure) std::rethrow_exception(failure);
  writer.close();

  bool any_lost = false;
  for (const auto& r : recorded) {
    std::cout << "record: " << std::left << std::setw(24) << r.topic << std::right << std::setw(9)
              << written[r.channel] << " recorded";
    if (r.lost > 0) {
      std::cout << ", " << r.lost << " lost (reported " << std::fixed << std::setprecision(1)
                << r.first_loss_s.load() << " .. " << r.last_loss_s.load() << " s after start)"
                << std::defaultfloat;
      any_lost = true;
    }
    std::cout << "\n";
  }
  std::cout << "record: closed " << a.out << " (" << writer.bytes_written() << " bytes, "
            << writer.message_count() << " messages, queue peak " << queue.peak() << " samples, "
            << queue.peak_bytes() / 1000000 << " MB)"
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
      app.add_flag("--all", a->all,
                   "record every declared topic and every other topic discovered on the domain, "
                   "also those that appear while recording")
          ->excludes(topics);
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
      app.add_option("--queue-mb", a->queue_mb,
                     "most received bytes waiting for the file writer [MB]; beyond it DDS delivery "
                     "waits (and what the DDS writers drop meanwhile is counted lost), >= 1")
          ->capture_default_str()
          ->check(CLI::Range(1.0, 1e6));
      app.add_option("--wait-writers", a->wait_writers,
                     "read the rig's topics (rig/frames, rig/truth, task/goal) only once each of "
                     "these recorded topics has N (default 1) writers: a rig started with "
                     "--wait-readers/--wait-goal-readers counting this recorder then begins step 0 "
                     "when the loop's answers to it are recorded too (a rig topic outside "
                     "--topics is then read, best effort, and not recorded: a replay's "
                     "--wait-readers counts it)")
          ->option_text("TOPIC[=N] ...");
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
          "--all: a discovered topic whose type is not a message of idl/ is recorded without a\n"
          "schema (schema id 0, metadata dds_type; a warning names it); keyed topics and names\n"
          "outside ROS 2's rt/ are not recorded (a warning names them).\n"
          "SIGINT/SIGTERM close the file; after a SIGKILL every flushed chunk still reads and\n"
          "`neuroservo info` says the file was not closed. Exit status 0 when closed, 1 on a\n"
          "write error (the file is then left without a footer).");
      return [a]() -> int { return run_record(*a); };
    }};

}  // namespace
