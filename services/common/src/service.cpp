#include "neuroservo/service/service.hpp"

#include <neuroservo/io/home.hpp>
#include <neuroservo/io/runtime.hpp>

#include <spdlog/spdlog.h>

#include <cstdlib>
#include <iostream>

namespace neuroservo::service {

int resolve_domain(int requested) {
  if (requested >= 0) return requested;
  if (const char* env = std::getenv("NEUROSERVO_DOMAIN_ID"); env && *env) {
    try {
      return std::stoi(env);
    } catch (const std::exception&) {
      throw io::ConfigError(std::string("NEUROSERVO_DOMAIN_ID must be an integer in [0, 232], "
                                        "got '") + env + "'");
    }
  }
  return 0;
}

HealthReporter::HealthReporter(dds::Node& node, std::string source)
    : source_(std::move(source)),
      writer_(node, loop::Declaration::get().topic("health").name,
              loop::Declaration::get().topic("health").qos) {}

void HealthReporter::report(msg::HealthLevel level, const std::string& message,
                            std::uint64_t step) {
  {
    std::lock_guard lock(mutex_);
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
  if (add_options) add_options(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);  // --help prints and exits 0; errors exit non-zero with the message
  }
  if (opt.instance.empty()) opt.instance = service;
  if (opt.participant_profile.empty()) {
    const char* env = std::getenv("NEUROSERVO_DDS_PARTICIPANT");
    opt.participant_profile = env && *env ? env : "neuroservo";
  }
  try {
    io::setup_logging(opt.instance, opt.log_level);
    io::install_signal_handlers();
    Context ctx(service, opt,
                opt.config.empty() ? io::ConfigReader(YAML::Node(YAML::NodeType::Map), "<defaults>")
                                   : io::ConfigReader::from_file(opt.config));
    resolve_domain(opt.domain);  // a bad $NEUROSERVO_DOMAIN_ID fails before anything runs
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
