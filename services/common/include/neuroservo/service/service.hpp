#pragma once
/// @file service.hpp
/// The thin shell every service process shares: common command-line options, config file,
/// logging, signals, the DDS node and a health reporter. A service's main() is
///
///   int main(int argc, char** argv) {
///     return neuroservo::service::run("gateway", "Sums and saturates the drives ...", argc, argv,
///       [&](CLI::App& app) { /* extra options */ },
///       [&](neuroservo::service::Context& ctx) { /* bind the region to topics; loop */ return 0; });
///   }
///
/// Exit codes: 0 ok, 1 runtime failure, 2 bad command line or bad config (the message names the
/// key and the allowed values).
#include <neuroservo/dds/node.hpp>
#include <neuroservo/loop/declaration.hpp>
#include <neuroservo/io/config.hpp>
#include <neuroservo/msgs/msgs.hpp>
#include <neuroservo/regions/shadow.hpp>

#include <CLI/CLI.hpp>

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

namespace neuroservo::service {

struct CommonOptions {
  std::string config;                          ///< --config FILE (YAML)
  int domain = -1;                             ///< --domain; <0: $NEUROSERVO_DOMAIN_ID or 0
  std::string profiles;                        ///< --dds-profiles FILE
  std::string participant_profile;             ///< --dds-participant (default: neuroservo, or
                                               ///< $NEUROSERVO_DDS_PARTICIPANT)
  std::string security_dir;                    ///< --dds-security DIR (or $NEUROSERVO_DDS_SECURITY)
  std::string instance;                        ///< --name: instance name (default: service name)
  std::string log_level = "info";              ///< --log-level
  /// --check-config: read and check the config (and build the regions it chooses), then exit 0
  /// before joining DDS (`neuroservo launch --check` runs every service so).
  bool check_config = false;
  /// --fault SPEC: fault injection for `neuroservo eval faults` (OutputFault), empty: none.
  std::string fault;
};

/// A fault injected into this service's declared outputs (--fault), so `neuroservo eval faults`
/// can lose or delay one region's answers without touching the region: drop:K:N drops the first
/// N outputs of a step >= K (lost messages), delay:K:N:S writes each of them S seconds late (a
/// stalled process; the writer's thread waits). Counted in messages, not steps: a lockstep loop
/// re-sends a step whose answer is lost, so a step window could hold it forever.
struct OutputFault {
  enum class Kind { None, Drop, Delay };
  Kind kind = Kind::None;
  std::uint64_t from = 0, count = 0;
  double delay_s = 0;
  /// Throws io::ConfigError naming --fault and the accepted forms.
  static OutputFault parse(const std::string& spec);
};

namespace detail {
/// The process's --fault (set once by run()).
const OutputFault& output_fault();
void set_output_fault(const OutputFault& f);
/// Whether an output of `step` is faulted: one of the first --fault N outputs of a step >= K.
bool take_fault(std::uint64_t step);
/// `hooks` with its matched_changed also logging "TOPIC: N reader(s) matched" (info): what a
/// user reads to see discovery finish, and what tests wait for before they start a step that a
/// late reader would miss (a reliable volatile writer sends a reader only what it writes after
/// it matched that reader, however early the reader matched the writer).
dds::StatusHooks logging_matches(std::string topic, dds::StatusHooks hooks);
}  // namespace detail

/// A declared output: a dds::Writer whose write() honours --fault (OutputFault); with no fault
/// it is the writer's write.
template <class T>
class Output : public dds::Writer<T> {
 public:
  Output() = default;
  explicit Output(dds::Writer<T>&& w) : dds::Writer<T>(std::move(w)) {}
  bool write(const T& sample) {
    const OutputFault& f = detail::output_fault();
    if (f.kind != OutputFault::Kind::None && detail::take_fault(sample.header().step())) {
      if (f.kind == OutputFault::Kind::Drop) return true;
      std::this_thread::sleep_for(std::chrono::duration<double>(f.delay_s));
    }
    return dds::Writer<T>::write(sample);
  }
};

/// Publishes the service's health on the `health` topic when it changes, and logs it.
class HealthReporter {
 public:
  HealthReporter(dds::Node& node, std::string source);
  void report(msg::HealthLevel level, const std::string& message, std::uint64_t step = 0);
  msg::HealthLevel level() const;
  /// A standing detail appended to every message from now on (" | detail"), e.g. a shadowed
  /// region's running statistics; empty: none.
  void set_detail(std::string detail);

 private:
  std::string source_;
  dds::Writer<msg::Health> writer_;
  mutable std::mutex mutex_;
  std::optional<msg::HealthLevel> last_level_;
  std::string last_message_;
  std::string detail_;
};

/// What a running service gets: its options, config (strict reader) and DDS node. The node is
/// created on first use, so a service reads and checks its whole config before joining DDS.
class Context {
 public:
  Context(std::string service, CommonOptions options, io::ConfigReader config);
  std::string service;                  ///< service kind, e.g. "gateway"
  CommonOptions options;
  io::ConfigReader config;              ///< the --config file, or an empty map
  dds::Node& node();
  HealthReporter& health();
  /// Name used in message headers: the instance name.
  const std::string& source() const { return options.instance; }

 private:
  std::unique_ptr<dds::Node> node_;
  std::unique_ptr<HealthReporter> health_;
};

/// Parses the command line, loads config, sets up logging and signals, creates the node, and runs
/// `body`. Catches io::ConfigError (exit 2) and std::exception (exit 1) with a clear message.
int run(const std::string& service, const std::string& description, int argc, char** argv,
        const std::function<void(CLI::App&)>& add_options,
        const std::function<int(Context&)>& body);

/// The DDS domain id to use: `requested` if >= 0, else $NEUROSERVO_DOMAIN_ID, else 0. Throws
/// io::ConfigError when the variable is not an integer in [0, 232].
int resolve_domain(int requested);
/// The participant profile to use: `requested` if not empty, else $NEUROSERVO_DDS_PARTICIPANT,
/// else "neuroservo".
std::string resolve_participant(const std::string& requested);

/// Throws std::logic_error when message type T is not the one the loop declares for `b` (a
/// service reading a port with the wrong type would never match its writer).
template <class T>
const loop::Binding& checked(const loop::Binding& b) {
  const std::string name = typename dds::TypeSupport<T>::type().getName();
  const std::string want = "neuroservo::msg::dds_::" + b.message + "_";
  if (name != want)
    throw std::logic_error("port '" + b.port + "' (" + b.topic + ") carries " + b.message +
                           ", not " + name);
  return b;
}

/// Shadow mode (regions/shadow.hpp): when the service's region is shadowed (`shadow: teacher`),
/// publish() writes its newest record on `<service>/shadow` (once per step: a re-published step
/// is not written again), and every `every` records its running statistics become the detail of
/// the service's health. For a region that is not shadowed it does nothing and creates no
/// writer.
class ShadowReporter {
 public:
  template <class Region>
  ShadowReporter(Context& ctx, const Region& region, int every = 100)
      : ShadowReporter(ctx, dynamic_cast<const regions::Shadowed*>(&region), every) {}
  ShadowReporter(Context& ctx, const regions::Shadowed* shadowed, int every);
  /// After the region answered a step.
  void publish();

 private:
  Context& ctx_;
  const regions::Shadowed* shadowed_;
  int every_;
  std::optional<dds::Writer<msg::Shadow>> writer_;
  long published_ = 0;
  std::optional<std::uint64_t> last_written_;
};

/// A reader of this service's input `port`, on the topic and QoS profile the loop declaration
/// (common/loop) gives it; `node` is the declared node this service runs (default: its kind).
template <class T>
dds::Reader<T> input(Context& ctx, std::string_view port,
                     typename dds::Reader<T>::Callback on_sample = {}, dds::StatusHooks hooks = {},
                     std::string_view node = {}) {
  const loop::Binding& b = checked<T>(
      loop::Declaration::get().input(node.empty() ? std::string_view(ctx.service) : node, port));
  return dds::Reader<T>(ctx.node(), b.topic, b.qos, std::move(on_sample), std::move(hooks));
}

/// A writer of this service's output `port`, as declared (see input()), honouring --fault.
template <class T>
Output<T> output(Context& ctx, std::string_view port, dds::StatusHooks hooks = {},
                      std::string_view node = {}) {
  const loop::Binding& b = checked<T>(
      loop::Declaration::get().output(node.empty() ? std::string_view(ctx.service) : node, port));
  return Output<T>(
      dds::Writer<T>(ctx.node(), b.topic, b.qos, detail::logging_matches(b.topic, std::move(hooks))));
}

}  // namespace neuroservo::service
