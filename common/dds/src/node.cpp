#include "neuroservo/dds/node.hpp"

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/DataWriterListener.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>
#include <fastdds/rtps/flowcontrol/FlowControllerDescriptor.hpp>
#include <fastdds/rtps/transport/shared_mem/SharedMemTransportDescriptor.h>

#include <neuroservo/dds/security.hpp>
#include <neuroservo/dds/shm_ports.hpp>
#include <neuroservo/io/home.hpp>

#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <mutex>
#include <set>
#include <sstream>
#include <stdexcept>
#include <thread>
#include <utility>

#include "security_impl.hpp"

namespace fdds = eprosima::fastdds::dds;

namespace neuroservo::dds {

std::string wire_topic_name(const std::string& topic) {
  if (topic.empty()) throw std::invalid_argument("topic name must not be empty");
  if (topic.rfind("rt/", 0) == 0) return topic;
  return "rt/" + topic;
}

std::optional<std::string> topic_from_wire(const std::string& wire) {
  if (wire.size() <= 3 || wire.rfind("rt/", 0) != 0) return std::nullopt;
  return wire.substr(3);
}

std::int64_t now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

namespace {

/// Whether a participant of this QoS has a shared-memory transport (2.9.1's builtin transports
/// are UDPv4 and shared memory).
bool uses_shared_memory(const fdds::DomainParticipantQos& qos) {
  if (qos.transport().use_builtin_transports) return true;
  for (const auto& t : qos.transport().user_transports) {
    if (std::dynamic_pointer_cast<eprosima::fastdds::rtps::SharedMemTransportDescriptor>(t))
      return true;
  }
  return false;
}

std::string resolve_profiles(const std::string& requested) {
  std::string path = requested;
  if (path.empty()) {
    if (const char* env = std::getenv("NEUROSERVO_DDS_PROFILES"); env && *env) path = env;
  }
  if (!path.empty()) {
    if (!std::filesystem::exists(path))
      throw std::runtime_error("DDS profiles file not found: '" + path +
                               "' (set --dds-profiles or NEUROSERVO_DDS_PROFILES)");
    return path;
  }
  path = io::resolve_data("deploy/fastdds/profiles.xml");
  if (!std::filesystem::exists(path)) {
    throw std::runtime_error(
        "DDS profiles file not found: '" + path + "' (" +
        io::default_hint("pass --dds-profiles FILE or set NEUROSERVO_DDS_PROFILES") + ")");
  }
  return path;
}

/// Fast DDS keeps loaded profiles process-wide; load each file once.
void load_profiles_once(const std::string& path) {
  static std::mutex m;
  static std::set<std::string> loaded;
  std::lock_guard lock(m);
  if (loaded.count(path)) return;
  if (fdds::DomainParticipantFactory::get_instance()->load_XML_profiles_file(path) !=
      ReturnCode_t::RETCODE_OK) {
    throw std::runtime_error("cannot load DDS profiles from '" + path + "' (XML error above)");
  }
  loaded.insert(path);
}

int count_matched_writer(fdds::DataWriter* w) {
  fdds::PublicationMatchedStatus st;
  w->get_publication_matched_status(st);
  return st.current_count;
}
int count_matched_reader(fdds::DataReader* r) {
  fdds::SubscriptionMatchedStatus st;
  r->get_subscription_matched_status(st);
  return st.current_count;
}

template <class F>
bool poll_until(F done, std::chrono::milliseconds timeout) {
  const auto end = std::chrono::steady_clock::now() + timeout;
  while (!done()) {
    if (std::chrono::steady_clock::now() >= end) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return true;
}

/// The flow controller of $NEUROSERVO_DDS_FLOW_MBPS (docs/hosts.md). Fast DDS 2.9 has no XML for
/// flow controllers, so it is made here. Between hosts a full-resolution frame pair (~10 MB) leaves
/// as ~150 datagrams at once, which may overflow a receiver's socket buffer (a lost fragment costs
/// a repair round). A controller spreads every asynchronous writer's bytes (the frames profile is
/// the only one) over 10 ms periods at the given rate instead; docs/hosts.md has what it changed.
constexpr const char* kFlowController = "neuroservo_flow";
constexpr std::uint64_t kFlowPeriodMs = 10;

/// Megabytes per second from $NEUROSERVO_DDS_FLOW_MBPS; 0 when unset (no controller). A bad value
/// is refused with the variable's name.
double flow_mbps() {
  const char* env = std::getenv("NEUROSERVO_DDS_FLOW_MBPS");
  if (!env || !*env) return 0.0;
  char* end = nullptr;
  const double v = std::strtod(env, &end);
  if (end == env || *end != '\0' || !(v > 0.0) || v > 100000.0)
    throw std::invalid_argument(std::string("NEUROSERVO_DDS_FLOW_MBPS must be a rate in MB/s in (0, ") +
                                "100000], got '" + env + "'");
  return v;
}

/// The pause a secure participant makes at each newly discovered participant, from
/// $NEUROSERVO_DDS_DISCOVERY_GAP_MS (default 50; 0: none). Without it Fast DDS 2.9.1 left a few
/// percent of the PKI-DH handshakes of participants that discover each other at once unfinished
/// for good: both sides discovered, neither authorized, the resends lead nowhere (measured:
/// docs/security.md). eProsima fixed races in that set-up after 2.9.1 (Fast-DDS#3362, in 2.9.2:
/// shared temporary proxies in SecurityManager, "incomplete DH negotiations" with several
/// participants at once). The discovery callback runs on the receiving thread just before Fast
/// DDS sets up the new participant's handshake endpoints, under its discovery callback mutex, so
/// a pause here spaces those set-ups by the gap.
std::chrono::milliseconds discovery_gap() {
  static const std::chrono::milliseconds gap = [] {
    const char* env = std::getenv("NEUROSERVO_DDS_DISCOVERY_GAP_MS");
    if (!env || !*env) return std::chrono::milliseconds(50);
    char* end = nullptr;
    const long v = std::strtol(env, &end, 10);
    if (end == env || *end != '\0' || v < 0 || v > 10000)
      throw std::invalid_argument(std::string("NEUROSERVO_DDS_DISCOVERY_GAP_MS must be a pause in ms "
                                              "in [0, 10000], got '") + env + "'");
    return std::chrono::milliseconds(v);
  }();
  return gap;
}

/// $NEUROSERVO_DDS_TRACE=1: every participant prints to stderr, one line an event, what Fast DDS
/// reports of discovery, authentication and endpoint matching. Release builds of 2.9.1 have its
/// info log compiled out and its security log names no handshake step, so this is the one way
/// to see which pair of a secure loop did not match, and at which stage (docs/security.md).
bool trace_on() {
  static const bool on = [] {
    const char* e = std::getenv("NEUROSERVO_DDS_TRACE");
    return e && *e && std::string_view(e) != "0";
  }();
  return on;
}

template <class... T>
void trace(const T&... parts) {
  std::ostringstream line;
  line << "dds-trace " << now_ns() / 1000000 << ' ';
  (line << ... << parts);
  line << " tid " << gettid() << '\n';  // Fast DDS runs a receive thread per locator
  std::fputs(line.str().c_str(), stderr);
}

}  // namespace

/// Keeps what built-in discovery reports (NodeOptions::discover_endpoints). Discovery callbacks
/// are called whatever the listener's status mask, so the participant's mask stays none: with
/// data_on_readers in it, Fast DDS would hand every sample to this listener instead of the
/// readers' on_data_available.
struct DiscoveryListener : fdds::DomainParticipantListener {
  DiscoveryListener(std::string node, bool keep_endpoints, std::chrono::milliseconds gap)
      : name(std::move(node)), keeping(keep_endpoints), discovery_gap(gap) {}
  template <class Info>
  void keep(bool writer, const Info& info) {
    if (trace_on())
      trace(name, writer ? " remote writer " : " remote reader ", info.guid(), ' ',
            info.topicName().to_string());
    if (!keeping) return;
    DiscoveredEndpoint e;
    e.writer = writer;
    e.wire_topic = info.topicName().to_string();
    e.type_name = info.typeName().to_string();
    e.keyed = info.topicKind() == eprosima::fastrtps::rtps::WITH_KEY;
    e.reliable = info.m_qos.m_reliability.kind == fdds::RELIABLE_RELIABILITY_QOS;
    e.transient_local = info.m_qos.m_durability.kind != fdds::VOLATILE_DURABILITY_QOS;
    std::lock_guard lock(mutex);
    found.push_back(std::move(e));
  }
  void on_publisher_discovery(fdds::DomainParticipant*,
                              eprosima::fastrtps::rtps::WriterDiscoveryInfo&& info) override {
    if (info.status == eprosima::fastrtps::rtps::WriterDiscoveryInfo::DISCOVERED_WRITER)
      keep(true, info.info);
  }
  void on_subscriber_discovery(fdds::DomainParticipant*,
                               eprosima::fastrtps::rtps::ReaderDiscoveryInfo&& info) override {
    if (info.status == eprosima::fastrtps::rtps::ReaderDiscoveryInfo::DISCOVERED_READER)
      keep(false, info.info);
  }
  void on_participant_discovery(fdds::DomainParticipant*,
                                eprosima::fastrtps::rtps::ParticipantDiscoveryInfo&& info) override {
    using I = eprosima::fastrtps::rtps::ParticipantDiscoveryInfo;
    static const char* const status[] = {"DISCOVERED", "CHANGED_QOS", "REMOVED", "DROPPED"};
    if (trace_on())
      trace(name, " participant ", status[static_cast<int>(info.status) % 4], ' ', info.info.m_guid,
            ' ', info.info.m_participantName.to_string());
    // discovery_gap(): Fast DDS sets up the handshake with this participant right after.
    if (info.status == I::DISCOVERED_PARTICIPANT && discovery_gap.count() > 0)
      std::this_thread::sleep_for(discovery_gap);
  }
  void onParticipantAuthentication(
      fdds::DomainParticipant*, eprosima::fastrtps::rtps::ParticipantAuthenticationInfo&& info) override {
    if (trace_on())
      trace(name, " authentication ",
            info.status == eprosima::fastrtps::rtps::ParticipantAuthenticationInfo::AUTHORIZED_PARTICIPANT
                ? "AUTHORIZED "
                : "UNAUTHORIZED ",
            info.guid);
  }
  std::string name;
  bool keeping;  ///< NodeOptions::discover_endpoints
  std::chrono::milliseconds discovery_gap;  ///< secure participants: discovery_gap(), else 0
  std::mutex mutex;
  std::vector<DiscoveredEndpoint> found;
};

struct Node::Impl {
  std::map<std::string, fdds::Topic*> topics;
  bool flow_controller = false;  ///< the participant has kFlowController
  std::unique_ptr<DiscoveryListener> discovery;  ///< discover_endpoints, a trace or a secure node
};

std::vector<DiscoveredEndpoint> Node::take_discovered() {
  if (!impl_->discovery) return {};
  std::lock_guard lock(impl_->discovery->mutex);
  return std::exchange(impl_->discovery->found, {});
}

std::string Node::denied(const std::string& topic_name, const char* action) const {
  if (security_dir_.empty()) return {};
  const std::string why = detail::take_security_errors();
  return ": the permissions of " + security_dir_ + " may not allow " + action + " on " +
         wire_topic_name(topic_name) + (why.empty() ? std::string() : " (" + why + ")");
}

Node::Node(std::string name, int domain_id, NodeOptions options)
    : name_(std::move(name)), domain_id_(domain_id), impl_(std::make_unique<Impl>()) {
  if (domain_id < 0 || domain_id > 232) {
    throw std::invalid_argument("DDS domain id must be in [0, 232], got " +
                                std::to_string(domain_id));
  }
  profiles_file_ = resolve_profiles(options.profiles_file);
  load_profiles_once(profiles_file_);
  auto* factory = fdds::DomainParticipantFactory::get_instance();
  fdds::DomainParticipantQos qos;
  if (factory->get_participant_qos_from_profile(options.participant_profile, qos) !=
      ReturnCode_t::RETCODE_OK) {
    throw std::runtime_error("no participant profile '" + options.participant_profile +
                             "' in " + profiles_file_);
  }
  qos.name(name_);
  if (const double mbps = flow_mbps(); mbps > 0.0) {
    auto fc = std::make_shared<eprosima::fastdds::rtps::FlowControllerDescriptor>();
    fc->name = kFlowController;
    fc->scheduler = eprosima::fastdds::rtps::FlowControllerSchedulerPolicy::FIFO;
    fc->max_bytes_per_period = static_cast<std::int32_t>(
        std::min(mbps * 1e6 * static_cast<double>(kFlowPeriodMs) / 1000.0, 2147483647.0));
    fc->period_ms = kFlowPeriodMs;
    qos.flow_controllers().push_back(fc);
    impl_->flow_controller = true;
  }
  security_dir_ = resolve_security_dir(options.security_dir);
  if (!security_dir_.empty()) detail::apply_security(qos, security_dir_);
  const auto gap = security_dir_.empty() ? std::chrono::milliseconds(0) : discovery_gap();
  if (options.discover_endpoints || trace_on() || gap.count() > 0)
    impl_->discovery = std::make_unique<DiscoveryListener>(name_, options.discover_endpoints, gap);
  {
    // Nodes of one process pick ids one at a time: Fast DDS refuses a second participant of an id
    // its process already has (other processes' clashes it resolves by moving to the next port).
    static std::mutex picking;
    std::lock_guard lock(picking);
    if (qos.wire_protocol().participant_id < 0 && uses_shared_memory(qos)) {
      qos.wire_protocol().participant_id = first_clean_participant_id(domain_id);  // -1: Fast DDS's
    }
    participant_ = factory->create_participant(domain_id, qos, impl_->discovery.get(),
                                               fdds::StatusMask::none());
  }
  if (!participant_ && !security_dir_.empty()) {
    std::string why = detail::diagnose_credentials(security_dir_);
    const std::string logged = detail::take_security_errors();
    if (why.empty()) why = logged;
    throw std::runtime_error(
        "cannot create secure DDS participant '" + name_ + "': Fast DDS refused the credentials in " +
        security_dir_ + ": " +
        (why.empty() ? std::string("no check of ours fails (see Fast DDS's log above)") : why) +
        " (remake them with deploy/security/make-credentials)");
  }
  if (!participant_) throw std::runtime_error("cannot create DDS participant '" + name_ + "'");
  if (trace_on())
    trace(name_, " local participant ", participant_->guid(), " id ",
          qos.wire_protocol().participant_id, security_dir_.empty() ? " plain" : " secure");
  publisher_ = participant_->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
  subscriber_ = participant_->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
  if (!publisher_ || !subscriber_) throw std::runtime_error("cannot create publisher/subscriber");
}

Node::~Node() {
  // Writers and readers must be gone already (they hold shared_ptrs to their cores; services keep
  // them as members declared after the node). Deleting contained entities covers the rest.
  if (participant_) {
    participant_->delete_contained_entities();
    participant_->set_listener(nullptr);
    fdds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
  }
}

fdds::Topic* Node::topic(const std::string& topic_name, fdds::TopicDataType* type) {
  fdds::TypeSupport ts(type);  // takes ownership; dropped if the type is registered already
  std::lock_guard lock(mutex_);
  const std::string wire = wire_topic_name(topic_name);
  if (auto it = impl_->topics.find(wire); it != impl_->topics.end()) {
    if (it->second->get_type_name() != ts.get_type_name()) {
      throw std::invalid_argument("topic '" + topic_name + "' already has type " +
                                  it->second->get_type_name() + ", not " + ts.get_type_name());
    }
    return it->second;
  }
  if (!participant_->find_type(ts.get_type_name()).get()) {
    if (ts.register_type(participant_) != ReturnCode_t::RETCODE_OK) {
      throw std::runtime_error("cannot register type " + ts.get_type_name());
    }
  }
  fdds::Topic* t = participant_->create_topic(wire, ts.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
  if (!t) throw std::runtime_error("cannot create topic " + wire);
  impl_->topics[wire] = t;
  return t;
}

// ---------------------------------------------------------------------------------------------
namespace detail {

struct WriterCore::Listener : fdds::DataWriterListener {
  explicit Listener(StatusHooks h) : hooks(std::move(h)) {}
  void on_publication_matched(fdds::DataWriter* w, const fdds::PublicationMatchedStatus& s) override {
    if (trace_on())
      trace(w->get_publisher()->get_participant()->get_qos().name().to_string(), " writer ",
            w->get_topic()->get_name(), s.current_count_change > 0 ? " matched " : " unmatched ",
            eprosima::fastrtps::rtps::iHandle2GUID(s.last_subscription_handle), " now ",
            s.current_count);
    if (hooks.matched_changed) hooks.matched_changed(s.current_count);
  }
  void on_offered_deadline_missed(fdds::DataWriter*,
                                  const fdds::OfferedDeadlineMissedStatus&) override {
    if (hooks.deadline_missed) hooks.deadline_missed();
  }
  void on_liveliness_lost(fdds::DataWriter*, const fdds::LivelinessLostStatus&) override {
    if (hooks.liveliness_lost) hooks.liveliness_lost();
  }
  StatusHooks hooks;
};

struct ReaderListener : fdds::DataReaderListener {
  ReaderListener(StatusHooks h, std::function<void(ReaderCore&)> d)
      : hooks(std::move(h)), on_data(std::move(d)) {}
  void on_data_available(fdds::DataReader*) override { dispatch(); }
  /// Serialised, so a callback never runs twice at once for one reader, without a lock held
  /// around it: Fast DDS 2.9.1 calls on_data_available holding the reader's mutex, and take()
  /// locks that mutex, so a dispatch mutex taken before it (the constructor's dispatch) and after
  /// it (a delivery) could deadlock (TSan's lock-order-inversion, tests/README.md "Sanitizers").
  /// A dispatch that finds another running only counts itself; the running one takes again until
  /// every request it saw is served, so a sample is never left unread.
  void dispatch() {
    if (requests.fetch_add(1, std::memory_order_acq_rel) != 0) return;
    int served = 1;
    for (;;) {
      if (on_data && core) on_data(*core);
      const int left = requests.fetch_sub(served, std::memory_order_acq_rel) - served;
      if (left == 0) return;
      served = left;
    }
  }
  std::atomic<int> requests{0};  ///< dispatches asked for and not yet served
  void on_subscription_matched(fdds::DataReader* r,
                               const fdds::SubscriptionMatchedStatus& s) override {
    if (trace_on())
      trace(r->get_subscriber()->get_participant()->get_qos().name().to_string(), " reader ",
            r->get_topicdescription()->get_name(), s.current_count_change > 0 ? " matched " : " unmatched ",
            eprosima::fastrtps::rtps::iHandle2GUID(s.last_publication_handle), " now ",
            s.current_count);
    if (hooks.matched_changed) hooks.matched_changed(s.current_count);
  }
  void on_requested_deadline_missed(fdds::DataReader*,
                                    const fdds::RequestedDeadlineMissedStatus&) override {
    if (hooks.deadline_missed) hooks.deadline_missed();
  }
  void on_liveliness_changed(fdds::DataReader*, const fdds::LivelinessChangedStatus& s) override {
    if (hooks.liveliness_changed) hooks.liveliness_changed(s.alive_count, s.not_alive_count);
  }
  void on_sample_lost(fdds::DataReader*, const fdds::SampleLostStatus& s) override {
    if (hooks.sample_lost) hooks.sample_lost(s.total_count);
  }
  StatusHooks hooks;
  std::function<void(ReaderCore&)> on_data;
  std::atomic<ReaderCore*> core{nullptr};
};

WriterCore::WriterCore(fdds::Publisher* pub, fdds::DataWriter* w, StatusHooks hooks)
    : publisher_(pub), writer_(w), listener_(std::make_unique<Listener>(std::move(hooks))) {
  writer_->set_listener(listener_.get());
}
WriterCore::~WriterCore() {
  writer_->set_listener(nullptr);
  publisher_->delete_datawriter(writer_);
}
bool WriterCore::write(void* sample) { return writer_->write(sample); }
bool WriterCore::assert_liveliness() {
  return writer_->assert_liveliness() == eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK;
}
int WriterCore::matched() const { return count_matched_writer(writer_); }
bool WriterCore::wait_for_matched(int count, std::chrono::milliseconds timeout) const {
  return poll_until([&] { return matched() >= count; }, timeout);
}
bool WriterCore::wait_for_acknowledgments(std::chrono::milliseconds timeout) const {
  const auto s = std::chrono::duration_cast<std::chrono::seconds>(timeout);
  const auto ns = std::chrono::duration_cast<std::chrono::nanoseconds>(timeout - s);
  const eprosima::fastrtps::Duration_t max_wait(static_cast<std::int32_t>(s.count()),
                                                static_cast<std::uint32_t>(ns.count()));
  return writer_->wait_for_acknowledgments(max_wait) == ReturnCode_t::RETCODE_OK;
}

ReaderCore::ReaderCore(fdds::Subscriber* sub, fdds::DataReader* r,
                       std::unique_ptr<ReaderListener> listener)
    : subscriber_(sub), reader_(r), listener_(std::move(listener)) {
  listener_->core = this;
  reader_->set_listener(listener_.get());
  // Samples that arrived before the listener was attached would otherwise wait for the next one.
  if (reader_->get_unread_count() > 0) listener_->dispatch();
}
ReaderCore::~ReaderCore() {
  reader_->set_listener(nullptr);
  listener_->core = nullptr;
  subscriber_->delete_datareader(reader_);
}
bool ReaderCore::take(void* sample, SampleMeta* meta) {
  fdds::SampleInfo info;
  while (reader_->take_next_sample(sample, &info) == ReturnCode_t::RETCODE_OK) {
    if (!info.valid_data) continue;  // instance state changes, not data
    if (meta) {
      meta->source_stamp_ns = static_cast<std::int64_t>(info.source_timestamp.to_ns());
      meta->receive_stamp_ns = now_ns();
    }
    return true;
  }
  return false;
}
bool ReaderCore::wait(std::chrono::nanoseconds timeout) {
  const auto secs = std::chrono::duration_cast<std::chrono::seconds>(timeout);
  const auto ns = timeout - secs;
  return reader_->wait_for_unread_message(
      eprosima::fastrtps::Duration_t(static_cast<int32_t>(secs.count()),
                                     static_cast<uint32_t>(ns.count())));
}
int ReaderCore::matched() const { return count_matched_reader(reader_); }
bool ReaderCore::wait_for_matched(int count, std::chrono::milliseconds timeout) const {
  return poll_until([&] { return matched() >= count; }, timeout);
}

}  // namespace detail

std::shared_ptr<detail::WriterCore> Node::make_writer(const std::string& topic_name,
                                                      fdds::TopicDataType* type,
                                                      const std::string& profile,
                                                      StatusHooks hooks, bool any_size) {
  fdds::Topic* t = topic(topic_name, type);
  fdds::DataWriterQos qos;
  if (publisher_->get_datawriter_qos_from_profile(profile, qos) != ReturnCode_t::RETCODE_OK) {
    throw std::runtime_error("no data_writer profile '" + profile + "' in " + profiles_file_ +
                             " (topic " + topic_name + ")");
  }
  if (impl_->flow_controller && qos.publish_mode().kind == fdds::ASYNCHRONOUS_PUBLISH_MODE)
    qos.publish_mode().flow_controller_name = kFlowController;
  if (!security_dir_.empty()) qos.data_sharing().off();  // 2.9.1 refuses it with security
  if (any_size) qos.endpoint().history_memory_policy =
      eprosima::fastrtps::rtps::PREALLOCATED_WITH_REALLOC_MEMORY_MODE;
  fdds::DataWriter* w = publisher_->create_datawriter(t, qos);
  if (!w) throw std::runtime_error("cannot create writer on " + topic_name + denied(topic_name, "publish"));
  return std::make_shared<detail::WriterCore>(publisher_, w, std::move(hooks));
}

std::shared_ptr<detail::ReaderCore> Node::make_reader(
    const std::string& topic_name, fdds::TopicDataType* type, const std::string& profile,
    StatusHooks hooks, std::function<void(detail::ReaderCore&)> on_data, ReaderQos changes) {
  fdds::Topic* t = topic(topic_name, type);
  fdds::DataReaderQos qos;
  if (subscriber_->get_datareader_qos_from_profile(profile, qos) != ReturnCode_t::RETCODE_OK) {
    throw std::runtime_error("no data_reader profile '" + profile + "' in " + profiles_file_ +
                             " (topic " + topic_name + ")");
  }
  if (changes.keep_all) qos.history().kind = fdds::KEEP_ALL_HISTORY_QOS;
  if (changes.reliable) {
    qos.reliability().kind =
        *changes.reliable ? fdds::RELIABLE_RELIABILITY_QOS : fdds::BEST_EFFORT_RELIABILITY_QOS;
  }
  if (changes.transient_local) {
    qos.durability().kind = *changes.transient_local ? fdds::TRANSIENT_LOCAL_DURABILITY_QOS
                                                     : fdds::VOLATILE_DURABILITY_QOS;
  }
  if (changes.any_size) qos.endpoint().history_memory_policy =
      eprosima::fastrtps::rtps::PREALLOCATED_WITH_REALLOC_MEMORY_MODE;
  if (!security_dir_.empty()) qos.data_sharing().off();  // 2.9.1 refuses it with security
  // The listener is attached only after the core exists, so no callback sees a half-built reader.
  auto listener = std::make_unique<detail::ReaderListener>(std::move(hooks), std::move(on_data));
  fdds::DataReader* r = subscriber_->create_datareader(t, qos, nullptr, fdds::StatusMask::none());
  if (!r) throw std::runtime_error("cannot create reader on " + topic_name + denied(topic_name, "subscribe"));
  auto core = std::make_shared<detail::ReaderCore>(subscriber_, r, std::move(listener));
  return core;
}

namespace {
std::string shm_port_file(int port) { return "/dev/shm/fastrtps_port" + std::to_string(port); }
constexpr int kPortBase = 7400, kDomainGain = 250, kUnicastOffset = 10, kParticipantGain = 2;
}  // namespace

int remove_shm_ports(int domain) {
  int removed = 0;
  std::error_code ec;
  for (int port = kPortBase + kDomainGain * domain; port < kPortBase + kDomainGain * (domain + 1);
       ++port) {
    const std::string f = shm_port_file(port);
    for (const std::string& each : {f, f + "_el", "/dev/shm/sem.fastrtps_port" +
                                                     std::to_string(port) + "_mutex"})
      removed += std::filesystem::remove(each, ec) ? 1 : 0;
  }
  return removed;
}

int first_clean_participant_id(int domain) {
  const int metatraffic = kPortBase + kDomainGain * domain + kUnicastOffset;
  for (int id = 0; metatraffic + kParticipantGain * id + 1 < kPortBase + kDomainGain * (domain + 1);
       ++id) {
    const int port = metatraffic + kParticipantGain * id;  // and port + 1, its user traffic
    std::error_code ec;
    if (!std::filesystem::exists(shm_port_file(port), ec) &&
        !std::filesystem::exists(shm_port_file(port + 1), ec))
      return id;
  }
  return -1;
}

}  // namespace neuroservo::dds
