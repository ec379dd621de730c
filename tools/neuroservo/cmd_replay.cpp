/// `neuroservo replay`: publishes a recording (common/mcap) back onto DDS, each channel on its
/// topic (or --remap'ped) with its recorded QoS profile (channel metadata qos_profile) and type, the
/// payloads as recorded (dds::RawWriter: never decoded). Two ways to pace it:
///  - timed (default): at the recorded log times, scaled by --rate (0: as fast as possible; the
///    profiles' keep-last histories then decide what a slower reader gets: like a live rig that
///    runs faster than its consumer, it keeps the newest samples and skips the rest);
///  - --step (lockstep): the recorded per-step messages are grouped by the step of their header
///    (every message of idl/ starts with MessageHeader), and step k+1 is published once every
///    expected reader has answered step k, as the lockstep rig does: the answers are the declared
///    outputs of the loop's nodes (loop::Declaration, optional nodes left out) that read a
///    replayed per-step topic, or --answer topics. A step not answered within --step-timeout-s is
///    published again (services answer a re-published step again, the lockstep contract).
/// Latched topics (the declared `latched` profile: task/goal, health) are published as they come.
/// Before it exits, replay waits until every matched reader has acknowledged every sample.
#include <neuroservo/dds/raw.hpp>
#include <neuroservo/io/runtime.hpp>
#include <neuroservo/mcap/reader.hpp>
#include <neuroservo/msgs/schemas.hpp>
#include <neuroservo/service/service.hpp>

#include <atomic>
#include <chrono>
#include <condition_variable>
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
using Clock = std::chrono::steady_clock;

struct Args {
  std::string file;
  double rate = 1.0;
  bool step = false;
  std::vector<std::string> topics, remaps, answers;
  bool loop = false;
  double start_s = 0.0;
  double end_s = -1.0;
  double step_timeout_s = 1.0;
  double answer_timeout_s = 30.0;
  int wait_readers = 0;
  double wait_timeout_s = 30.0;
  double ack_timeout_s = 30.0;
  int domain = -1;
  std::string profiles;
  std::string participant;
};

struct Interrupted {};

/// The step of a message's header: the first member of every message of idl/ (CDR: right after
/// the 4-byte encapsulation header, in the byte order it names).
std::uint64_t header_step(const mcap::Channel& c, const mcap::MessageView& m) {
  if (m.size < 12) {
    throw std::runtime_error("replay --step: a message on " + c.topic + " has " +
                             std::to_string(m.size) + " bytes, too few for a MessageHeader");
  }
  const auto* p = reinterpret_cast<const std::uint8_t*>(m.data);
  const bool little = (p[1] & 1) != 0;
  std::uint64_t v = 0;
  for (int i = 0; i < 8; ++i) {
    const std::uint64_t b = p[4 + (little ? i : 7 - i)];
    v |= b << (8 * i);
  }
  return v;
}

/// The answers of a lockstep replay: the last step seen on each answer topic.
class Answers {
 public:
  void arrived(const std::string& topic, std::uint64_t step) {
    {
      std::lock_guard lock(m_);
      last_[topic] = static_cast<std::int64_t>(step);
    }
    cv_.notify_all();
  }
  void expect(const std::string& topic) {
    std::lock_guard lock(m_);
    last_[topic] = -1;
  }
  void reset() {
    std::lock_guard lock(m_);
    for (auto& [t, s] : last_) s = -1;
  }
  /// Waits until every topic's last answer is `step`; false after `timeout`. The topics still
  /// missing go to `missing`.
  bool wait(std::uint64_t step, std::chrono::nanoseconds timeout, std::string* missing) {
    std::unique_lock lock(m_);
    const auto done = [&] {
      for (const auto& [t, s] : last_)
        if (s != static_cast<std::int64_t>(step)) return false;
      return true;
    };
    const auto end = Clock::now() + timeout;
    while (!done()) {
      if (io::shutdown_requested()) throw Interrupted{};
      if (cv_.wait_until(lock, std::min(end, Clock::now() + std::chrono::milliseconds(50))) ==
              std::cv_status::timeout &&
          Clock::now() >= end) {
        if (missing) {
          missing->clear();
          for (const auto& [t, s] : last_)
            if (s != static_cast<std::int64_t>(step)) *missing += (missing->empty() ? "" : ", ") + t;
        }
        return done();
      }
    }
    return true;
  }

 private:
  std::mutex m_;
  std::condition_variable cv_;
  std::map<std::string, std::int64_t> last_;
};

struct Out {
  std::string topic;  ///< as published (after --remap)
  bool latched = false;
  dds::RawWriter writer;
};

int run_replay(const Args& a) {
  io::install_signal_handlers();
  const auto& decl = neuroservo::loop::Declaration::get();
  const mcap::Reader reader(a.file);
  const mcap::Summary& summary = reader.summary();
  if (!reader.closed()) {
    std::cout << "replay: warning: " << a.file << " was not closed (" << reader.end_note()
              << "); replaying its complete chunks" << std::endl;
  }
  std::map<std::string, std::string> remap;
  for (const auto& r : a.remaps) {
    const auto eq = r.find('=');
    if (eq == std::string::npos || eq == 0 || eq + 1 == r.size()) {
      throw std::invalid_argument("--remap: '" + r + "' is not OLD=NEW");
    }
    remap[r.substr(0, eq)] = r.substr(eq + 1);
  }
  // The channels to replay.
  std::set<std::string> in_file;
  for (const auto& [id, c] : summary.channels) in_file.insert(c.topic);
  for (const auto& t : a.topics) {
    if (!in_file.count(t)) {
      std::string list;
      for (const auto& x : in_file) list += (list.empty() ? "" : ", ") + x;
      throw std::invalid_argument("--topics: " + a.file + " has no channel '" + t + "' (it has " + list + ")");
    }
  }
  for (const auto& [from, to] : remap) {
    if (!in_file.count(from)) throw std::invalid_argument("--remap: " + a.file + " has no channel '" + from + "'");
  }

  dds::Node node("replay", neuroservo::service::resolve_domain(a.domain),
                 dds::NodeOptions{a.profiles, neuroservo::service::resolve_participant(a.participant)});
  std::map<std::uint16_t, Out> outs;
  std::set<std::string> replayed_per_step, replayed;
  for (const auto& [id, c] : summary.channels) {
    if (!a.topics.empty() && std::find(a.topics.begin(), a.topics.end(), c.topic) == a.topics.end()) {
      continue;
    }
    if (c.message_encoding != rec::kMessageEncoding) {
      throw std::runtime_error("channel " + c.topic + ": message encoding '" + c.message_encoding +
                               "', replay sends cdr only");
    }
    // The DDS type name: the schema's name, else (record --all of a type outside idl/) the
    // channel's dds_type.
    const auto schema = summary.schemas.find(c.schema_id);
    const auto dds_type = c.metadata.find(rec::kTypeKey);
    if (schema == summary.schemas.end() && dds_type == c.metadata.end()) {
      throw std::runtime_error("channel " + c.topic + ": no schema and no " + rec::kTypeKey +
                               " in its metadata, so no DDS type name");
    }
    const std::string type_name =
        schema != summary.schemas.end() ? schema->second.name : dds_type->second;
    const auto qos = c.metadata.find(rec::kQosKey);
    if (qos == c.metadata.end()) {
      throw std::runtime_error("channel " + c.topic + ": no " + rec::kQosKey +
                               " in its metadata (not a neuroservo recording?)");
    }
    Out o;
    o.topic = remap.count(c.topic) ? remap.at(c.topic) : c.topic;
    o.latched = qos->second == "latched";  // the declared profile of states, not per-step samples
    o.writer = dds::RawWriter(node, o.topic, type_name, qos->second);
    (o.latched ? replayed : replayed_per_step).insert(o.topic);
    replayed.insert(o.topic);
    outs.emplace(id, std::move(o));
  }
  if (outs.empty()) throw std::runtime_error(a.file + ": no channel to replay");

  // Lockstep answers.
  Answers answers;
  std::vector<dds::RawReader> answer_readers;
  std::vector<std::string> answer_topics = a.answers;
  if (a.step && answer_topics.empty()) {
    std::set<std::string> seen;
    for (const auto& n : decl.nodes()) {
      if (n.optional) continue;
      bool reads = false;
      for (const auto& in : n.inputs) reads = reads || replayed_per_step.count(in.topic);
      if (!reads) continue;
      for (const auto& out : n.outputs)
        if (!replayed.count(out.topic) && seen.insert(out.topic).second) answer_topics.push_back(out.topic);
    }
    if (answer_topics.empty()) {
      throw std::runtime_error("--step: no node of the loop reads the replayed topics; name the "
                               "topics that answer a step with --answer");
    }
  }
  if (a.step) {
    for (const auto& t : answer_topics) {
      const auto& topic = decl.topic(t);  // throws naming an undeclared topic
      answers.expect(t);
      answer_readers.emplace_back(
          node, t, std::string(neuroservo::msgs::omgidl_schema(topic.message).type_name), topic.qos,
          [&answers, t](dds::RawSample& s, const dds::SampleMeta&) {
            if (s.bytes.size() < 12) return;
            mcap::MessageView m;
            m.data = reinterpret_cast<const std::byte*>(s.bytes.data());
            m.size = s.bytes.size();
            answers.arrived(t, header_step(mcap::Channel{0, 0, t, "cdr", {}}, m));
          },
          dds::StatusHooks{}, /*keep_all=*/false);
    }
    std::string list;
    for (const auto& t : answer_topics) list += (list.empty() ? "" : ", ") + t;
    std::cout << "replay: lockstep; a step is answered on " << list << std::endl;
  }

  // Readers first: every per-step writer has --wait-readers (lockstep: 1) readers, and in
  // lockstep every answer topic a writer.
  const int wait_readers = std::max(a.wait_readers, a.step ? 1 : 0);
  const auto wait_timeout = std::chrono::milliseconds(static_cast<long>(a.wait_timeout_s * 1000));
  for (auto& [id, o] : outs) {
    if (o.latched || wait_readers == 0) continue;
    if (!o.writer.wait_for_matched(wait_readers, wait_timeout)) {
      throw std::runtime_error("no " + std::to_string(wait_readers) + " reader(s) of " + o.topic +
                               " within --wait-timeout-s " + std::to_string(a.wait_timeout_s) + " s");
    }
  }
  for (std::size_t i = 0; i < answer_readers.size(); ++i) {
    if (!answer_readers[i].wait_for_matched(1, wait_timeout)) {
      throw std::runtime_error("no writer of " + answer_topics[i] + " (the step's answer) within " +
                               "--wait-timeout-s " + std::to_string(a.wait_timeout_s) + " s");
    }
  }

  const auto& st = summary.statistics;
  mcap::ReadFilter filter;
  filter.start_time = st.message_start_time + static_cast<std::uint64_t>(a.start_s * 1e9);
  if (a.end_s >= 0) filter.end_time = st.message_start_time + static_cast<std::uint64_t>(a.end_s * 1e9);

  std::uint64_t published = 0, steps = 0, republished = 0;
  auto publish = [&](Out& o, const std::uint8_t* data, std::size_t size) {
    if (!o.writer.write(data, size)) throw std::runtime_error("DDS refused a sample on " + o.topic);
    ++published;
  };
  // The open lockstep group: one step's per-step messages, kept to re-publish.
  struct Held {
    Out* out;
    std::vector<std::uint8_t> bytes;
  };
  std::optional<std::uint64_t> group_step;
  std::vector<Held> group;
  auto finish_group = [&] {
    if (!group_step) return;
    const auto step_timeout = std::chrono::duration_cast<std::chrono::nanoseconds>(
        std::chrono::duration<double>(a.step_timeout_s));
    const auto give_up = Clock::now() + std::chrono::duration<double>(a.answer_timeout_s);
    std::string missing;
    while (!answers.wait(*group_step, step_timeout, &missing)) {
      if (Clock::now() >= give_up) {
        throw std::runtime_error("step " + std::to_string(*group_step) + " not answered on " +
                                 missing + " within --answer-timeout-s " +
                                 std::to_string(a.answer_timeout_s) + " s");
      }
      for (auto& h : group) publish(*h.out, h.bytes.data(), h.bytes.size());
      ++republished;
    }
    ++steps;
    group.clear();
    group_step.reset();
  };

  const auto wall_start = Clock::now();
  std::uint64_t replayed_ns = 0;
  try {
    do {
      answers.reset();
      const auto pass_start = Clock::now();
      std::optional<std::uint64_t> first_log;
      reader.read(filter, [&](const mcap::Channel& c, const mcap::MessageView& m) {
        if (io::shutdown_requested()) throw Interrupted{};
        const auto it = outs.find(c.id);
        if (it == outs.end()) return;
        Out& o = it->second;
        const auto* data = reinterpret_cast<const std::uint8_t*>(m.data);
        if (!first_log) first_log = m.log_time;
        replayed_ns = std::max(replayed_ns, m.log_time - *first_log);
        if (a.step) {
          if (o.latched) {
            publish(o, data, m.size);
            return;
          }
          const std::uint64_t k = header_step(c, m);
          if (group_step && *group_step != k) finish_group();
          group_step = k;
          group.push_back({&o, std::vector<std::uint8_t>(data, data + m.size)});
          publish(o, data, m.size);
          return;
        }
        if (a.rate > 0) {
          const auto due = pass_start + std::chrono::nanoseconds(static_cast<std::int64_t>(
                                            static_cast<double>(m.log_time - *first_log) / a.rate));
          while (Clock::now() < due) {
            if (io::shutdown_requested()) throw Interrupted{};
            std::this_thread::sleep_for(std::min<Clock::duration>(due - Clock::now(), std::chrono::milliseconds(10)));
          }
        }
        publish(o, data, m.size);
      });
      finish_group();
    } while (a.loop && !io::shutdown_requested());
  } catch (const Interrupted&) {
    std::cout << "replay: interrupted" << std::endl;
  }
  // Every matched reader holds every sample before the process (and its writers' histories) go.
  const auto ack_timeout = std::chrono::milliseconds(static_cast<long>(a.ack_timeout_s * 1000));
  for (auto& [id, o] : outs) {
    if (!o.writer.wait_for_acknowledgments(ack_timeout)) {
      throw std::runtime_error("the readers of " + o.topic + " did not acknowledge the last samples within --ack-timeout-s " +
                               std::to_string(a.ack_timeout_s) + " s");
    }
  }
  const double wall = std::chrono::duration<double>(Clock::now() - wall_start).count();
  std::cout << "replay: " << published << " samples";
  if (a.step) std::cout << ", " << steps << " steps (" << republished << " re-published)";
  std::cout << " in " << wall << " s";
  if (wall > 0 && replayed_ns > 0) std::cout << " (" << (replayed_ns / 1e9) / wall << " x real time)";
  std::cout << std::endl;
  return 0;
}

neuroservo::cli::Registration reg{
    "replay",
    "Publish an MCAP recording back onto DDS (recorded QoS and timing, or lockstep with --step)",
    [](CLI::App& app) -> neuroservo::cli::Run {
      auto a = std::make_shared<Args>();
      app.add_option("file", a->file, "MCAP recording (neuroservo record)")->required()->check(CLI::ExistingFile);
      auto* rate = app.add_option("--rate", a->rate, "speed factor against the recorded times (0: as fast as possible; a reader slower than that "
                                  "keeps only the newest samples its keep-last history holds, e.g. 4 frames: use --step "
                                  "for every step answered)")
                       ->capture_default_str()
                       ->check(CLI::NonNegativeNumber);
      app.add_flag("--step", a->step,
                   "lockstep: publish step k+1 once every expected reader has answered step k")
          ->excludes(rate);
      app.add_option("--topics", a->topics, "recorded topics to replay (default: all)")->option_text("TOPIC ...");
      app.add_option("--remap", a->remaps, "publish recorded topic OLD as NEW")->option_text("OLD=NEW ...");
      app.add_flag("--loop", a->loop, "replay again from the start until SIGINT/SIGTERM");
      app.add_option("--start", a->start_s, "start this many seconds into the recording")
          ->capture_default_str()
          ->check(CLI::NonNegativeNumber);
      app.add_option("--end", a->end_s, "end this many seconds into the recording (default: its end)")
          ->check(CLI::NonNegativeNumber);
      app.add_option("--answer", a->answers,
                     "--step: declared topics whose step-k sample answers step k (default: the outputs "
                     "of the loop's nodes that read a replayed per-step topic)")
          ->option_text("TOPIC ...");
      app.add_option("--step-timeout-s", a->step_timeout_s, "--step: re-publish a step not answered for this long [s]")
          ->capture_default_str()
          ->check(CLI::PositiveNumber);
      app.add_option("--answer-timeout-s", a->answer_timeout_s, "--step: fail when a step stays unanswered this long [s]")
          ->capture_default_str()
          ->check(CLI::PositiveNumber);
      app.add_option("--wait-readers", a->wait_readers,
                     "before the first sample, wait for this many readers on every per-step topic "
                     "(--step: at least 1)")
          ->capture_default_str()
          ->check(CLI::NonNegativeNumber);
      app.add_option("--wait-timeout-s", a->wait_timeout_s, "fail when the readers do not come within this [s]")
          ->capture_default_str()
          ->check(CLI::PositiveNumber);
      app.add_option("--ack-timeout-s", a->ack_timeout_s,
                     "at the end, wait this long for every reader to acknowledge the last samples [s]")
          ->capture_default_str()
          ->check(CLI::PositiveNumber);
      app.add_option("--domain", a->domain, "DDS domain id [0, 232] (default: $NEUROSERVO_DOMAIN_ID, else 0)")
          ->check(CLI::Range(0, 232));
      app.add_option("--dds-profiles", a->profiles, "Fast DDS profiles file (default: the home's deploy/fastdds/profiles.xml)")
          ->option_text("FILE");
      app.add_option("--dds-participant", a->participant,
                     "participant profile (default $NEUROSERVO_DDS_PARTICIPANT, else neuroservo)");
      app.footer(
          "Exit status 0 once every sample was published and acknowledged; 1 with an error naming\n"
          "the record and offset for a corrupt, truncated or foreign file, or naming the topic that\n"
          "had no reader, no answer or no acknowledgement in time.");
      return [a]() -> int { return run_replay(*a); };
    }};

}  // namespace
