/// `neuroservo security FILE --out DIR`: the DDS Security documents of a launch file, unsigned,
/// from the loop declaration (common/loop), so the topics each service may use are written down
/// once: DIR/governance.xml (one rule per declared topic, everything encrypted, no unauthenticated
/// participants), DIR/<service>/permissions.xml (the service may publish its declared outputs and
/// `health`, subscribe its declared inputs, nothing else) and DIR/services.txt (one line per
/// service: name, then the certificate subject in openssl's -subj form). deploy/security/
/// make-credentials runs it, then makes the CA and identities and signs every document with
/// openssl smime (docs/security.md).
#include <neuroservo/loop/declaration.hpp>

#include <chrono>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <set>
#include <sstream>

#include "command.hpp"
#include "launcher.hpp"

namespace {

namespace fs = std::filesystem;
namespace loop = neuroservo::loop;

constexpr const char* kOrganisation = "NeuroServo";
constexpr int kMaxDomain = 232;  // dds::Node's range

std::string wire(const std::string& topic) { return "rt/" + topic; }  // dds::wire_topic_name

std::string domains_xml(const char* indent) {
  std::ostringstream o;
  o << indent << "<domains><id_range><min>0</min><max>" << kMaxDomain
    << "</max></id_range></domains>\n";
  return o.str();
}

std::string governance_xml() {
  std::ostringstream o;
  o << "<?xml version=\"1.0\" encoding=\"utf-8\"?>\n"
       "<!-- made by `neuroservo security` from the loop declaration: one rule per topic (a topic "
       "without a rule cannot be created) -->\n"
       "<dds xmlns:xsi=\"http://www.w3.org/2001/XMLSchema-instance\" "
       "xsi:noNamespaceSchemaLocation=\"http://www.omg.org/spec/DDS-Security/20170801/"
       "omg_shared_ca_governance.xsd\">\n"
       "  <domain_access_rules>\n"
       "    <domain_rule>\n"
    << domains_xml("      ")
    << "      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>\n"
       "      <enable_join_access_control>true</enable_join_access_control>\n"
       "      <discovery_protection_kind>ENCRYPT</discovery_protection_kind>\n"
       "      <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>\n"
       "      <rtps_protection_kind>ENCRYPT</rtps_protection_kind>\n"
       "      <topic_access_rules>\n";
  for (const auto& t : loop::Declaration::get().topics()) {
    o << "        <topic_rule>\n"
         "          <topic_expression>"
      << wire(t.name)
      << "</topic_expression>\n"
         "          <enable_discovery_protection>true</enable_discovery_protection>\n"
         "          <enable_liveliness_protection>true</enable_liveliness_protection>\n"
         "          <enable_read_access_control>true</enable_read_access_control>\n"
         "          <enable_write_access_control>true</enable_write_access_control>\n"
         "          <metadata_protection_kind>ENCRYPT</metadata_protection_kind>\n"
         "          <data_protection_kind>ENCRYPT</data_protection_kind>\n"
         "        </topic_rule>\n";
  }
  o << "      </topic_access_rules>\n    </domain_rule>\n  </domain_access_rules>\n</dds>\n";
  return o.str();
}

/// UTC, as the permissions' validity wants it.
std::string utc(std::chrono::system_clock::time_point t) {
  const std::time_t tt = std::chrono::system_clock::to_time_t(t);
  std::tm tm{};
  gmtime_r(&tt, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%S", &tm);
  return buf;
}

/// The permissions' subject: the certificate's DN as an RFC 2253 string, which lists the RDNs in
/// the reverse of the certificate's order (subject_openssl's). Fast DDS 2.9.1 refuses a grant
/// whose subject lists them in the certificate's order (tried: no log line, the participant is
/// not created).
std::string subject(const std::string& service) {
  return std::string("CN=") + service + ",O=" + kOrganisation;
}
std::string subject_openssl(const std::string& service) {
  return std::string("/O=") + kOrganisation + "/CN=" + service;
}

std::string topics_xml(const char* tag, const std::set<std::string>& topics) {
  if (topics.empty()) return {};
  std::string s = std::string("        <") + tag + "><topics>\n";
  for (const auto& t : topics) s += "          <topic>" + wire(t) + "</topic>\n";
  return s + "        </topics></" + tag + ">\n";
}

std::string permissions_xml(const std::string& service, const loop::Node& node, int days) {
  std::set<std::string> pub{"health"}, sub;  // every service reports health (service::HealthReporter)
  for (const auto& b : node.outputs) pub.insert(b.topic);
  for (const auto& t : loop::Declaration::get().topics())  // shadow: teacher (regions/shadow.hpp)
    if (t.name == node.name + "/shadow") pub.insert(t.name);
  for (const auto& b : node.inputs) sub.insert(b.topic);
  const auto now = std::chrono::system_clock::now();
  std::ostringstream o;
  o << "<?xml version=\"1.0\" encoding=\"utf-8\"?>\n"
       "<!-- made by `neuroservo security`: "
    << service << " runs node " << node.name
    << " of the loop declaration -->\n"
       "<dds xmlns:xsi=\"http://www.w3.org/2001/XMLSchema-instance\" "
       "xsi:noNamespaceSchemaLocation=\"http://www.omg.org/spec/DDS-Security/20170801/"
       "omg_shared_ca_permissions.xsd\">\n"
       "  <permissions>\n"
       "    <grant name=\""
    << service << "\">\n      <subject_name>" << subject(service)
    << "</subject_name>\n"
       "      <validity><not_before>"
    << utc(now - std::chrono::hours(24)) << "</not_before><not_after>"
    << utc(now + std::chrono::hours(24) * days) << "</not_after></validity>\n"
    << "      <allow_rule>\n"
    << domains_xml("        ") << topics_xml("publish", pub) << topics_xml("subscribe", sub)
    << "      </allow_rule>\n      <default>DENY</default>\n    </grant>\n  </permissions>\n"
       "</dds>\n";
  return o.str();
}

void write_file(const fs::path& p, const std::string& text) {
  std::ofstream f(p);
  f << text;
  if (!f) throw std::runtime_error("cannot write " + p.string());
}

struct SecurityArgs {
  std::string launch_file;
  std::string out;
  int days = 3650;
};

int run_security(const SecurityArgs& a) {
  const auto spec = neuroservo::launch::load_launch_file(a.launch_file);
  const auto& decl = loop::Declaration::get();
  fs::create_directories(a.out);
  write_file(fs::path(a.out) / "governance.xml", governance_xml());
  std::ostringstream list;
  for (const auto& s : spec.services) {
    const loop::Node* node =
        decl.node_of_executable(s.exec, s.args.empty() ? std::string_view{} : s.args.front());
    if (!node) {
      std::cerr << a.launch_file << ": service " << s.name << " (" << s.exec
                << ") runs no node of the loop declaration: no permissions can be derived for it\n";
      return 2;
    }
    fs::create_directories(fs::path(a.out) / s.name);
    write_file(fs::path(a.out) / s.name / "permissions.xml", permissions_xml(s.name, *node, a.days));
    list << s.name << " " << subject_openssl(s.name) << "\n";
  }
  write_file(fs::path(a.out) / "services.txt", list.str());
  std::cout << "wrote governance.xml and the permissions of " << spec.services.size()
            << " services of " << a.launch_file << " to " << a.out << " (unsigned)\n";
  return 0;
}

neuroservo::cli::Registration reg{
    "security",
    "Write the DDS Security governance and per-service permissions of a launch file (unsigned; "
    "deploy/security/make-credentials signs them)",
    [](CLI::App& app) {
      auto a = std::make_shared<SecurityArgs>();
      app.add_option("file", a->launch_file, "launch file (YAML) whose services get permissions")
          ->required()
          ->check(CLI::ExistingFile);
      app.add_option("--out", a->out, "output directory")->required();
      app.add_option("--days", a->days, "validity of the permissions, in days from now")
          ->check(CLI::Range(1, 36500))
          ->capture_default_str();
      return [a]() -> int { return run_security(*a); };
    }};

}  // namespace
