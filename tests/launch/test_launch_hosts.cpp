// `neuroservo launch` placement (issue 14, launch_hosts.hpp): --host starts only that host's
// services, errors name what is wrong, and the shipped deploy/hosts/ files check. Quick: no
// network namespace is made here (tests/hosts runs the loop over them, as root).
#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <set>

#include "../support/process.hpp"

using neuroservo::testing::bin;
using neuroservo::testing::Process;
using neuroservo::testing::source;
namespace fs = std::filesystem;
using namespace std::chrono_literals;

namespace {

struct HostsFile {
  explicit HostsFile(const std::string& body) {
    dir = fs::temp_directory_path() / ("ns-launch-hosts-" + std::to_string(getpid()) + "-" +
                                       std::to_string(n++));
    fs::create_directories(dir);
    path = (dir / "launch.yaml").string();
    std::ofstream(path) << "log_dir: " << (dir / "logs").string() << "\n" << body;
  }
  ~HostsFile() { fs::remove_all(dir); }
  static inline int n = 0;
  fs::path dir;
  std::string path;
};

/// A service named `name` on `host` that says "started" once its TERM trap is set.
std::string sleeper(const std::string& name, const std::string& host) {
  return "  - name: " + name + "\n    host: " + host +
         "\n    exec: /bin/sh\n    args: [-c, \"trap 'exit 0' TERM; echo started; while true; do "
         "sleep 0.05; done\"]\n";
}

Process& run(std::unique_ptr<Process>& p, std::vector<std::string> args) {
  args.insert(args.begin(), {bin("neuroservo"), "launch"});
  p = std::make_unique<Process>(args);
  return *p;
}

}  // namespace

TEST(LaunchHosts, HostStartsOnlyThatHostsServices) {
  HostsFile f("stop_timeout_s: 3\nservices:\n" + sleeper("a1", "h1") + sleeper("b2", "h2") +
              sleeper("c1", "h1"));
  std::unique_ptr<Process> p;
  run(p, {f.path, "--host", "h1"});
  const auto until = std::chrono::steady_clock::now() + 20s;
  while (p->output().find("[c1] started") == std::string::npos ||
         p->output().find("[a1] started") == std::string::npos) {
    ASSERT_TRUE(p->running()) << p->output();
    ASSERT_LT(std::chrono::steady_clock::now(), until) << p->output();
    std::this_thread::sleep_for(50ms);
  }
  p->signal(SIGTERM);
  ASSERT_TRUE(p->wait(20s)) << p->output();
  EXPECT_EQ(p->exit_code(), 0) << p->output();
  const auto out = p->output();
  EXPECT_EQ(out.find("b2"), std::string::npos) << out;  // h2's service is not even named
  EXPECT_NE(out.find("starting 2 services"), std::string::npos) << out;
  EXPECT_NE(out.find("host h1 has no main service"), std::string::npos) << out;
}

TEST(LaunchHosts, AnUnknownHostIsNamedWithTheKnownOnes) {
  HostsFile f("services:\n" + sleeper("a", "h2") + sleeper("b", "h1"));
  std::unique_ptr<Process> p;
  run(p, {f.path, "--host", "h9"});
  ASSERT_TRUE(p->wait(20s));
  EXPECT_EQ(p->exit_code(), 2);
  EXPECT_NE(p->output().find("no service on host 'h9' (hosts: h1, h2)"), std::string::npos)
      << p->output();
}

TEST(LaunchHosts, AFileThatPlacesOnlySomeServicesIsRefused) {
  HostsFile f("services:\n" + sleeper("a", "h1") +
              "  - name: loose\n    exec: /bin/true\n");
  for (const std::vector<std::string>& extra :
       {std::vector<std::string>{"--host", "h1"}, {"--check"}, {}}) {
    std::unique_ptr<Process> p;
    std::vector<std::string> args{f.path};
    args.insert(args.end(), extra.begin(), extra.end());
    run(p, args);
    ASSERT_TRUE(p->wait(20s));
    EXPECT_EQ(p->exit_code(), 2) << p->output();
    EXPECT_NE(p->output().find("service loose has no host, though others do"), std::string::npos)
        << p->output();
  }
}

TEST(LaunchHosts, PlacementOptionsNeedAPlacedFile) {
  HostsFile f("services:\n  - name: a\n    exec: /bin/true\n");
  for (const std::vector<std::string>& opt :
       {std::vector<std::string>{"--host", "h1"}, {"--hosts", "netns"}}) {
    std::unique_ptr<Process> p;
    std::vector<std::string> args{f.path};
    args.insert(args.end(), opt.begin(), opt.end());
    run(p, args);
    ASSERT_TRUE(p->wait(20s));
    EXPECT_EQ(p->exit_code(), 2) << p->output();
    EXPECT_NE(p->output().find("needs services placed with 'host:'"), std::string::npos)
        << p->output();
  }
  std::unique_ptr<Process> p;
  run(p, {f.path, "--hosts", "ssh"});
  ASSERT_TRUE(p->wait(20s));
  EXPECT_NE(p->exit_code(), 0);
  EXPECT_NE(p->output().find("netns"), std::string::npos) << p->output();
}

TEST(LaunchHosts, AMissingNamespaceNamesTheCommandThatMakesIt) {
  HostsFile f("services:\n" + sleeper("a", "h1") + sleeper("b", "h2"));
  std::unique_ptr<Process> p;
  run(p, {f.path, "--hosts", "netns", "--netns-prefix", "absent-"});
  ASSERT_TRUE(p->wait(20s));
  EXPECT_EQ(p->exit_code(), 2) << p->output();
  // Root is checked first: without it the message says so, with it the namespace is named.
  const std::string expected =
      geteuid() == 0 ? "no network namespace 'absent-h1' (make the hosts with: scripts/hosts up 2 "
                       "--prefix absent-)"
                     : "--hosts netns needs root";
  EXPECT_NE(p->output().find(expected), std::string::npos) << p->output();
}

TEST(LaunchHosts, ShippedHostsFilesCheckAndSpreadTheEnsembleOverTwoHosts) {
  for (const char* name : {"one_host.yaml", "two_hosts.yaml", "three_hosts.yaml", "discovery.yaml"}) {
    std::unique_ptr<Process> p;
    run(p, {"--check", source(std::string("deploy/hosts/") + name)});
    ASSERT_TRUE(p->wait(120s)) << name;
    EXPECT_EQ(p->exit_code(), 0) << name << ": " << p->output();
  }
  // two_hosts.yaml: pfc_predict members on both hosts.
  std::ifstream in(source("deploy/hosts/two_hosts.yaml"));
  std::set<std::string> member_hosts;
  std::string line, current;
  while (std::getline(in, line)) {
    if (line.rfind("  - name: ", 0) == 0) current = line.substr(10);
    if (line.rfind("    host: ", 0) == 0 && current.rfind("pfc_predict_", 0) == 0)
      member_hosts.insert(line.substr(10));
  }
  EXPECT_EQ(member_hosts, (std::set<std::string>{"h1", "h2"}));
}
