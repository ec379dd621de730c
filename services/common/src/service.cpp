#include "neuroservo/service/service.hpp"

#include <neuroservo/msgs/convert.hpp>

#include <neuroservo/io/home.hpp>
#include <neuroservo/io/runtime.hpp>

#include <spdlog/spdlog.h>

#include <cmath>
#include <cstdlib>
#include <iostream>
#include <sstream>
#include <utility>
#include <vector>

namespace neuroservo::service {

int resolve_domain(int requested) {
  if (requested >= 0) return requested;
  if (const char* env = std::getenv("NEUROSERVO_DOMAIN_ID"); env && *env) {
    std::size_t used = 0;
    int d = -1;
    try {
      d = std::stoi(env, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || env[used] != '\0' || d < 0 || d > 232)
      throw io::ConfigError(std::string("NEUROSERVO_DOMAIN_ID must be an integer in [0, 232], "
                                        "got '") + env + "'");
    return d;
  }
  return 0;
}

std::string resolve_participant(const std::string& requested) {
  if (!requested.empty()) return requested;
  const char* env = std::getenv("NEUROSERVO_DDS_PARTICIPANT");
  return env && *env ? env : "neuroservo";
}

OutputFault OutputFault::parse(const std::string& spec) {
  const auto bad = [&](const std::string& why) {
    return io::ConfigError("--fault '" + spec + "': " + why +
                           " (use drop:K:N or delay:K:N:S: the first N outputs of a step >= K, "
                           "N >= 1, S > 0 s)");
  };
  std::vector<std::string> parts;
  std::stringstream ss(spec);
  for (std::string p; std::getline(ss, p, ':');) parts.push_back(p);
  OutputFault f;
  if (parts.empty() || (parts[0] != "drop" && parts[0] != "delay")) throw bad("unknown kind");
  f.kind = parts[0] == "drop" ? Kind::Drop : Kind::Delay;
  if (parts.size() != (f.kind == Kind::Drop ? 3u : 4u)) throw bad("wrong number of fields");
  auto whole = [&](const std::string& t) -> std::uint64_t {
    if (t.empty() || t.find_first_not_of("0123456789") != std::string::npos)
      throw bad("'" + t + "' is not a step count");
    return std::stoull(t);
  };
  f.from = whole(parts[1]);
  f.count = whole(parts[2]);
  if (f.count == 0) throw bad("N must be >= 1");
  if (f.kind == Kind::Delay) {
    std::size_t used = 0;
    try {
      f.delay_s = std::stod(parts[3], &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != parts[3].size() || !std::isfinite(f.delay_s) || f.delay_s <= 0 || f.delay_s > 3600)
      throw bad("S must be a number of seconds in (0, 3600]");
  }
  return f;
}

namespace detail {
namespace {
OutputFault g_fault;
std::mutex g_fault_mutex;
std::uint64_t g_faulted = 0;
}  // namespace
const OutputFault& output_fault() { return g_fault; }
void set_output_fault(const OutputFault& f) { g_fault = f; }
bool take_fault(std::uint64_t step) {
  std::lock_guard lock(g_fault_mutex);
  if (g_fault.kind == OutputFault::Kind::None || step < g_fault.from || g_faulted >= g_fault.count)
    return false;
  ++g_faulted;
  return true;
}
dds::StatusHooks logging_matches(std::string topic, dds::StatusHooks hooks) {
  hooks.matched_changed = [topic = std::move(topic), then = std::move(hooks.matched_changed)](int n) {
    spdlog::info("{}: {} reader(s) matched", topic, n);
    if (then) then(n);
  };
  return hooks;
}
}  // namespace detail

HealthReporter::HealthReporter(dds::Node& node, std::string source)
    : source_(std::move(source)),
      writer_(node, loop::Declaration::get().topic("health").name,
              loop::Declaration::get().topic("health").qos) {}

void HealthReporter::set_detail(std::string detail) {
  std::lock_guard lock(mutex_);
  detail_ = std::move(detail);
}

void HealthReporter::report(msg::HealthLevel level, const std::string& text,
                            std::uint64_t step) {
  std::string message;
  {
    std::lock_guard lock(mutex_);
    message = detail_.empty() ? text : text + " | " + detail_;
    if (last_level_ && *last_level_ == level && last_message_ == message) return;
    last_level_ = level;
    last_message_ = message;
  }
  switch (level) {
    case msg::HEALTH_OK: spdlog::info("health: ok: {}", message); break;
    case msg::HEALTH_WARN: spdlog::warn("health: {}", message); break;
    default: spdlog::error("health: {}", message); break;
  }
  msg::Health h;
  h.header(msg::make_header(step, source_));
  h.level(level);
  h.message(message.substr(0, 256));
  writer_.write(h);
}

ShadowReporter::ShadowReporter(Context& ctx, const regions::Shadowed* shadowed, int every)
    : ctx_(ctx), shadowed_(shadowed), every_(std::max(1, every)) {
  if (!shadowed_) return;
  const loop::Topic& t = loop::Declaration::get().topic(ctx.service + "/shadow");
  writer_.emplace(ctx.node(), t.name, t.qos);
  spdlog::info("shadow: teacher beside the network, disagreement on {}", t.name);
}

void ShadowReporter::publish() {
  if (!shadowed_ || !shadowed_->last_shadow()) return;
  const regions::ShadowRecord& r = *shadowed_->last_shadow();
  if (last_written_ && *last_written_ == r.step) return;
  last_written_ = r.step;
  writer_->write(msg::to_message(r, ctx_.service, msg::make_header(r.step, ctx_.source())));
  if (++published_ % every_ == 0) ctx_.health().set_detail(shadowed_->shadow_stats().text());
}

msg::HealthLevel HealthReporter::level() const {
  std::lock_guard lock(mutex_);
  return last_level_.value_or(msg::HEALTH_OK);
}

Context::Context(std::string service_, CommonOptions options_, io::ConfigReader config_)
    : service(std::move(service_)), options(std::move(options_)), config(std::move(config_)) {}

namespace {
/// Thrown by Context::node() under --check-config: the body has read its whole config by then.
struct ConfigChecked {};
}  // namespace

dds::Node& Context::node() {
  if (options.check_config) throw ConfigChecked{};
  if (!node_) {
    const int domain = resolve_domain(options.domain);
    node_ = std::make_unique<dds::Node>(
        options.instance, domain,
        dds::NodeOptions{options.profiles, options.participant_profile, options.security_dir});
    spdlog::info("{} up on DDS domain {} (profiles {}, participant {}{})", service, domain,
                 node_->profiles_file(), options.participant_profile,
                 node_->security_dir().empty() ? std::string()
                                               : ", DDS Security " + node_->security_dir());
  }
  return *node_;
}

HealthReporter& Context::health() {
  if (!health_) health_ = std::make_unique<HealthReporter>(node(), options.instance);
  return *health_;
}

int run(const std::string& service, const std::string& description, int argc, char** argv,
        const std::function<void(CLI::App&)>& add_options,
        const std::function<int(Context&)>& body) {
  CLI::App app{description, "neuroservo-" + service};
  CommonOptions opt;
  app.add_option("--config", opt.config, "YAML config file of this service")
      ->check(CLI::ExistingFile);
  app.add_option("--domain", opt.domain,
                 "DDS domain id [0, 232] (default: $NEUROSERVO_DOMAIN_ID, else 0)");
  app.add_option("--dds-profiles", opt.profiles,
                 "Fast DDS XML profiles (default: $NEUROSERVO_DDS_PROFILES, else " +
                     io::resolve_data("deploy/fastdds/profiles.xml") +
                     " of the neuroservo home; $NEUROSERVO_HOME sets another home)");
  app.add_option("--dds-participant", opt.participant_profile,
                 "participant profile: neuroservo (all interfaces), loopback (127.0.0.1 only), lan "
                 "(between hosts: UDPv4 only, multicast discovery or $ROS_DISCOVERY_SERVER) or "
                 "lan_client (a discovery server's client); default $NEUROSERVO_DDS_PARTICIPANT, "
                 "else neuroservo");
  app.add_option("--dds-security", opt.security_dir,
                 "DDS Security credentials directory of this service (PKI-DH, Access-Permissions, "
                 "AES-GCM-GMAC; made by deploy/security/make-credentials); default "
                 "$NEUROSERVO_DDS_SECURITY, else none (a plain participant)");
  app.add_option("--name", opt.instance, "instance name used in headers and logs")
      ->default_str(service);
  app.add_option("--log-level", opt.log_level, "trace, debug, info, warn, error, off")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error", "off"}))
      ->capture_default_str();
  app.add_flag("--check-config", opt.check_config,
               "only read and check the config (and build what it chooses), then exit 0 "
               "without joining DDS");
  app.add_option("--fault", opt.fault,
                 "testing only (neuroservo eval faults): drop:K:N drops the first N outputs of "
                 "this service of a step >= K; delay:K:N:S writes each of them S seconds late");
  if (add_options) add_options(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);  // --help prints and exits 0; errors exit non-zero with the message
  }
  if (opt.instance.empty()) opt.instance = service;
  opt.participant_profile = resolve_participant(opt.participant_profile);
  try {
    io::setup_logging(opt.instance, opt.log_level);
    io::install_signal_handlers();
    Context ctx(service, opt,
                opt.config.empty() ? io::ConfigReader(YAML::Node(YAML::NodeType::Map), "<defaults>")
                                   : io::ConfigReader::from_file(opt.config));
    resolve_domain(opt.domain);  // a bad $NEUROSERVO_DOMAIN_ID fails before anything runs
    if (!opt.fault.empty()) {
      detail::set_output_fault(OutputFault::parse(opt.fault));
      spdlog::warn("fault injection: {}", opt.fault);
    }
    const int rc = body(ctx);
    spdlog::info("{} stopped (exit {})", service, rc);
    return rc;
  } catch (const ConfigChecked&) {
    std::cout << "neuroservo-" << service << ": config ok"
              << (opt.config.empty() ? std::string(" (defaults)") : ": " + opt.config) << "\n";
    return 0;
  } catch (const io::ConfigError& e) {
    std::cerr << "neuroservo-" << service << ": config error: " << e.what() << "\n";
    return 2;
  } catch (const std::invalid_argument& e) {
    std::cerr << "neuroservo-" << service << ": invalid value: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "neuroservo-" << service << ": error: " << e.what() << "\n";
    return 1;
  }
}

}  // namespace neuroservo::service
