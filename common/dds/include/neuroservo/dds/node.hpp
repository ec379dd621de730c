#pragma once
/// @file node.hpp
/// The one place NeuroServo touches the Fast DDS API (2.9). A `Node` is a domain participant with
/// a name; it creates typed `Writer<T>` and `Reader<T>` whose QoS come from named profiles in the
/// XML file(s) under deploy/fastdds/. Topics carry ROS 2 names (`rt/` prefix) and the types are
/// registered as `neuroservo::msg::dds_::T_` (fastddsgen -typeros2), so ROS 2 tools can see them.
///
/// Everything is RAII: destroying a Writer/Reader deletes its DDS entity, destroying the Node
/// deletes the participant (and with it its shared-memory segments).
#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

namespace eprosima::fastdds::dds {
class DomainParticipant;
class Publisher;
class Subscriber;
class Topic;
class DataWriter;
class DataReader;
class TopicDataType;
}  // namespace eprosima::fastdds::dds

namespace neuroservo::dds {

/// Maps a generated message type T to its fastddsgen PubSubType. Specialised for every message in
/// <neuroservo/msgs/msgs.hpp>.
template <class T>
struct TypeSupport;

/// Where the QoS profiles come from and which participant profile to use.
struct NodeOptions {
  NodeOptions() = default;
  // A constructor rather than aggregate initialisation, so callers naming two fields need not
  // name the third.
  NodeOptions(std::string profiles, std::string participant = "neuroservo",
              std::string security = {})
      : profiles_file(std::move(profiles)),
        participant_profile(std::move(participant)),
        security_dir(std::move(security)) {}
  /// XML profiles file. Empty: $NEUROSERVO_DDS_PROFILES, else deploy/fastdds/profiles.xml of the
  /// neuroservo home (io::home(): the source tree of a build, share/neuroservo of an install).
  std::string profiles_file;
  /// Participant profile in that file. "loopback" restricts traffic to 127.0.0.1 and shared memory.
  std::string participant_profile = "neuroservo";
  /// DDS Security credentials directory (security.hpp; one per service, made by
  /// deploy/security/make-credentials). Empty: $NEUROSERVO_DDS_SECURITY, else a plain participant.
  /// A secure participant's writers and readers have data sharing off (Fast DDS 2.9.1 refuses it
  /// with security), and a discovery-server client is refused (secure servers need 2.10).
  std::string security_dir;
  /// Keep what built-in discovery reports about other participants' writers and readers, for
  /// Node::take_discovered() (a recorder of every topic). Set before the participant exists, so
  /// nothing discovered at start is missed.
  bool discover_endpoints = false;
};

/// A writer or reader that built-in discovery reported (on_publisher_discovery /
/// on_subscriber_discovery): what a type-agnostic reader needs to match it.
struct DiscoveredEndpoint {
  bool writer = false;           ///< a DataWriter (else a DataReader)
  std::string wire_topic;        ///< as on the wire: "rt/rig/frames"
  std::string type_name;         ///< DDS type name: "neuroservo::msg::dds_::CameraPair_"
  bool keyed = false;            ///< WITH_KEY topic (a RawReader, NO_KEY, cannot match it)
  bool reliable = false;         ///< offers (writer) / requests (reader) RELIABLE
  bool transient_local = false;  ///< durability TRANSIENT_LOCAL or stronger
};

/// A reader's QoS changes against its profile.
struct ReaderQos {
  /// History widened to KEEP_ALL (a recorder drops nothing it was delivered; reliability and
  /// durability stay the profile's, so it matches the same writers).
  bool keep_all = false;
  /// Set: reliability / durability as a discovered writer offers them, so a reader of a topic
  /// outside the declaration matches whatever writes it (a reliable reader never matches a
  /// best-effort writer, a transient-local reader never a volatile one).
  std::optional<bool> reliable, transient_local;
  /// Payload pools grow to the largest sample (PREALLOCATED_WITH_REALLOC): for types whose bound
  /// the reader does not know (dds::RawReader).
  bool any_size = false;
};

/// Metadata handed to reader callbacks beside the sample.
struct SampleMeta {
  std::int64_t source_stamp_ns = 0;   ///< writer's source timestamp
  std::int64_t receive_stamp_ns = 0;  ///< CLOCK_REALTIME when the sample was taken
};

/// Status hooks (all optional). Called from a DDS thread: keep them short and thread-safe.
struct StatusHooks {
  std::function<void()> deadline_missed;               ///< offered (writer) / requested (reader)
  std::function<void()> liveliness_lost;               ///< writer: own liveliness lost
  std::function<void(int alive, int not_alive)> liveliness_changed;  ///< reader
  std::function<void(int matched)> matched_changed;    ///< current number of matched peers
  std::function<void(int total)> sample_lost;  ///< reader: samples lost so far (DDS's total_count)
};

/// Topic name as it goes on the wire: "rig/frames" -> "rt/rig/frames".
std::string wire_topic_name(const std::string& topic);
/// The inverse: "rt/rig/frames" -> "rig/frames"; nullopt for a name outside the ROS 2 topic
/// namespace ("rt/"), e.g. a service's "rq/..." or a plain-DDS topic.
std::optional<std::string> topic_from_wire(const std::string& wire);

/// Nanoseconds since the epoch, CLOCK_REALTIME (stamps of message headers).
std::int64_t now_ns();

namespace detail {
class WriterCore;
class ReaderCore;
}  // namespace detail

class Node {
 public:
  /// Creates the participant on `domain_id` with the participant profile of `options`. Throws
  /// std::runtime_error naming the file/profile when they cannot be loaded.
  Node(std::string name, int domain_id, NodeOptions options = {});
  ~Node();
  Node(const Node&) = delete;
  Node& operator=(const Node&) = delete;

  const std::string& name() const { return name_; }
  int domain_id() const { return domain_id_; }
  const std::string& profiles_file() const { return profiles_file_; }
  /// The credentials directory of a secure participant; empty for a plain one.
  const std::string& security_dir() const { return security_dir_; }
  /// With NodeOptions::discover_endpoints: the endpoints of other participants discovered since
  /// the last call (new ones only, not QoS changes or removals), in discovery order; empty
  /// otherwise. Thread-safe; poll it (entities must not be created on the discovery thread).
  std::vector<DiscoveredEndpoint> take_discovered();

  // Used by Writer/Reader; not part of the user API.
  /// `any_size`: payload pools grow to the largest sample (see ReaderQos::any_size).
  std::shared_ptr<detail::WriterCore> make_writer(const std::string& topic,
                                                  eprosima::fastdds::dds::TopicDataType* type,
                                                  const std::string& profile, StatusHooks hooks,
                                                  bool any_size = false);
  /// `changes`: what differs from the profile (ReaderQos).
  std::shared_ptr<detail::ReaderCore> make_reader(
      const std::string& topic, eprosima::fastdds::dds::TopicDataType* type,
      const std::string& profile, StatusHooks hooks,
      std::function<void(detail::ReaderCore&)> on_data, ReaderQos changes = {});

 private:
  eprosima::fastdds::dds::Topic* topic(const std::string& topic,
                                       eprosima::fastdds::dds::TopicDataType* type);
  /// Why creating an entity on `topic` may have failed on a secure participant ("" otherwise).
  std::string denied(const std::string& topic, const char* action) const;
  std::string name_;
  int domain_id_;
  std::string profiles_file_;
  std::string security_dir_;
  std::mutex mutex_;
  eprosima::fastdds::dds::DomainParticipant* participant_ = nullptr;
  eprosima::fastdds::dds::Publisher* publisher_ = nullptr;
  eprosima::fastdds::dds::Subscriber* subscriber_ = nullptr;
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

namespace detail {

/// Untyped writer: owns the DataWriter.
class WriterCore {
 public:
  WriterCore(eprosima::fastdds::dds::Publisher* pub, eprosima::fastdds::dds::DataWriter* w,
             StatusHooks hooks);
  ~WriterCore();
  bool write(void* sample);
  int matched() const;
  bool wait_for_matched(int count, std::chrono::milliseconds timeout) const;
  bool wait_for_acknowledgments(std::chrono::milliseconds timeout) const;
  bool assert_liveliness();
  struct Listener;

 private:
  eprosima::fastdds::dds::Publisher* publisher_;
  eprosima::fastdds::dds::DataWriter* writer_;
  std::unique_ptr<Listener> listener_;
};

/// Untyped reader: owns the DataReader.
class ReaderCore {
 public:
  ReaderCore(eprosima::fastdds::dds::Subscriber* sub, eprosima::fastdds::dds::DataReader* r,
             std::unique_ptr<struct ReaderListener> listener);
  ~ReaderCore();
  /// Takes the next valid sample into `sample`; false when none is available.
  bool take(void* sample, SampleMeta* meta);
  /// Waits until a sample is unread or `timeout` passes.
  bool wait(std::chrono::nanoseconds timeout);
  int matched() const;
  bool wait_for_matched(int count, std::chrono::milliseconds timeout) const;

 private:
  eprosima::fastdds::dds::Subscriber* subscriber_;
  eprosima::fastdds::dds::DataReader* reader_;
  std::unique_ptr<ReaderListener> listener_;
};

}  // namespace detail

/// Typed writer of messages T on one topic.
template <class T>
class Writer {
 public:
  Writer() = default;
  /// `profile`: a <data_writer profile_name> of the profiles file.
  Writer(Node& node, const std::string& topic, const std::string& profile, StatusHooks hooks = {})
      : core_(node.make_writer(topic, type_instance(), profile, std::move(hooks))) {}
  /// Publishes one sample; false if DDS refused it (the reason is logged by DDS).
  bool write(const T& sample) { return core_->write(const_cast<T*>(&sample)); }
  int matched() const { return core_->matched(); }
  bool wait_for_matched(int count, std::chrono::milliseconds timeout) const {
    return core_->wait_for_matched(count, timeout);
  }
  /// Waits until every matched reliable reader has acknowledged every sample written so far
  /// (DataWriter::wait_for_acknowledgments); false after `timeout`. With wait_for_matched first,
  /// this is how a writer knows its readers hold a latched sample before it goes on.
  bool wait_for_acknowledgments(std::chrono::milliseconds timeout) const {
    return core_->wait_for_acknowledgments(timeout);
  }
  /// Tells the readers this writer is alive without a sample (DataWriter::assert_liveliness).
  /// Only needed with MANUAL_BY_TOPIC liveliness (every write asserts it too), which a profile
  /// uses because in Fast DDS 2.9.1 AUTOMATIC and MANUAL_BY_PARTICIPANT liveliness cannot tell a
  /// dead remote writer while another participant's writers of that kind live (a reader asserts
  /// them all on any participant's liveliness message; fixed upstream by Fast-DDS#4501).
  bool assert_liveliness() { return core_->assert_liveliness(); }
  explicit operator bool() const { return static_cast<bool>(core_); }

 private:
  static eprosima::fastdds::dds::TopicDataType* type_instance() {
    return new typename TypeSupport<T>::type();  // owned by the TypeSupport handle of the node
  }
  std::shared_ptr<detail::WriterCore> core_;
};

/// Typed reader of messages T on one topic. Two styles:
///  - callback: pass `on_sample`; it runs on the DDS listener thread for every valid sample;
///  - wait-set: pass no callback and call `take()` / `wait_take(timeout)` from your own thread.
template <class T>
class Reader {
 public:
  using Callback = std::function<void(const T&, const SampleMeta&)>;
  Reader() = default;
  Reader(Node& node, const std::string& topic, const std::string& profile, Callback on_sample = {},
         StatusHooks hooks = {}) {
    std::function<void(detail::ReaderCore&)> on_data;
    if (on_sample) {
      on_data = [cb = std::move(on_sample)](detail::ReaderCore& core) {
        T sample;
        SampleMeta meta;
        while (core.take(&sample, &meta)) cb(sample, meta);
      };
    }
    core_ = node.make_reader(topic, new typename TypeSupport<T>::type(), profile,
                             std::move(hooks), std::move(on_data));
  }
  /// Next valid sample, if any (wait-set style).
  std::optional<T> take(SampleMeta* meta = nullptr) {
    T sample;
    SampleMeta m;
    if (!core_->take(&sample, &m)) return std::nullopt;
    if (meta) *meta = m;
    return sample;
  }
  /// Waits up to `timeout` for a sample and takes it.
  template <class Rep, class Period>
  std::optional<T> wait_take(std::chrono::duration<Rep, Period> timeout, SampleMeta* meta = nullptr) {
    if (auto s = take(meta)) return s;
    if (!core_->wait(std::chrono::duration_cast<std::chrono::nanoseconds>(timeout))) {
      return std::nullopt;
    }
    return take(meta);
  }
  int matched() const { return core_->matched(); }
  bool wait_for_matched(int count, std::chrono::milliseconds timeout) const {
    return core_->wait_for_matched(count, timeout);
  }
  explicit operator bool() const { return static_cast<bool>(core_); }

 private:
  std::shared_ptr<detail::ReaderCore> core_;
};

/// Removes the shared-memory port files of DDS domain `domain` (/dev/shm/fastrtps_port<P>, its _el
/// lock and sem.fastrtps_port<P>_mutex, P in [7400 + 250·domain, 7400 + 250·(domain + 1)): the RTPS
/// default port base and domain gain). A SIGKILLed participant leaves them; 2.9.1's `fastdds shm
/// clean` removes a port only where its _el lock file is there and free (SPEC §9 saw none
/// removed). Call it only once every participant of the domain is gone. Returns how many files it
/// removed. (Why a Node avoids those ports: shm_ports.hpp.)
int remove_shm_ports(int domain);

}  // namespace neuroservo::dds
