// `neuroservo launch`: processes, prefixes and logs, restart policy, clean stop, failure exit.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <functional>

#include "../support/process.hpp"

using neuroservo::testing::bin;
using neuroservo::testing::Process;
namespace fs = std::filesystem;
using namespace std::chrono_literals;

namespace {

struct LaunchFile {
  explicit LaunchFile(const std::string& body) {
    dir = fs::temp_directory_path() / ("ns-launch-" + std::to_string(getpid()) + "-" +
                                       std::to_string(n++));
    fs::create_directories(dir);
    path = (dir / "launch.yaml").string();
    std::ofstream(path) << "log_dir: " << (dir / "logs").string() << "\n" << body;
  }
  ~LaunchFile() { fs::remove_all(dir); }
  std::string log(const std::string& service) const {
    std::ifstream in(dir / "logs" / (service + ".log"));
    return std::string(std::istreambuf_iterator<char>(in), {});
  }
  static inline int n = 0;
  fs::path dir;
  std::string path;
};

/// A service that says "started" once its TERM trap is set (so a test that waits for "started"
/// before sending SIGTERM cannot kill it before the trap exists), then sleeps until TERM.
const char* kSleeper =
    "    exec: /bin/sh\n"
    "    args: [-c, \"trap 'echo got TERM; exit 0' TERM; echo started; while true; do sleep 0.05; "
    "done\"]\n";

}  // namespace

TEST(Launch, HelpDescribesTheCommand) {
  Process p({bin("neuroservo"), "launch", "--help"});
  ASSERT_TRUE(p.wait(10s));
  EXPECT_EQ(p.exit_code(), 0);
  EXPECT_NE(p.output().find("launch file"), std::string::npos) << p.output();
}

TEST(Launch, MainServiceEndsTheLaunchAndOthersAreStopped) {
  LaunchFile f(std::string("stop_timeout_s: 3\nservices:\n  - name: worker\n") + kSleeper +
               "  - name: boss\n    exec: /bin/sh\n    args: [-c, \"sleep 0.5; echo boss done\"]\n"
               "    main: true\n");
  Process p({bin("neuroservo"), "launch", f.path});
  ASSERT_TRUE(p.wait(20s)) << p.output();
  EXPECT_EQ(p.exit_code(), 0) << p.output();
  const auto out = p.output();
  EXPECT_NE(out.find("[boss] boss done"), std::string::npos) << out;       // prefixed
  EXPECT_NE(out.find("[worker] got TERM"), std::string::npos) << out;      // stopped with SIGTERM
  EXPECT_NE(f.log("worker").find("started"), std::string::npos);           // log kept
}

TEST(Launch, RequiredServiceDeathFailsTheLaunchAfterRestarts) {
  LaunchFile f(std::string("services:\n  - name: worker\n") + kSleeper +
               "  - name: flaky\n    exec: /bin/sh\n    args: [-c, \"echo run; exit 3\"]\n"
               "    restart: on-failure\n    max_restarts: 2\n    restart_delay_s: 0.05\n");
  Process p({bin("neuroservo"), "launch", f.path});
  ASSERT_TRUE(p.wait(20s)) << p.output();
  EXPECT_NE(p.exit_code(), 0);
  const auto out = p.output();
  EXPECT_NE(out.find("required service flaky died (exit code 3, restarts used up)"),
            std::string::npos) << out;
  // 1 run + 2 restarts.
  const auto log = f.log("flaky");
  EXPECT_EQ(std::count(log.begin(), log.end(), '\n'), 3) << log;
}

TEST(Launch, OptionalServiceMayDie) {
  LaunchFile f(std::string("services:\n  - name: boss\n    exec: /bin/sh\n"
                           "    args: [-c, \"sleep 0.6\"]\n    main: true\n"
                           "  - name: helper\n    exec: /bin/sh\n    args: [-c, \"exit 4\"]\n"
                           "    required: false\n"));
  Process p({bin("neuroservo"), "launch", f.path});
  ASSERT_TRUE(p.wait(20s)) << p.output();
  EXPECT_EQ(p.exit_code(), 0) << p.output();
}

TEST(Launch, SigtermStopsEveryServiceCleanly) {
  LaunchFile f(std::string("services:\n  - name: one\n") + kSleeper + "  - name: two\n" + kSleeper);
  Process p({bin("neuroservo"), "launch", f.path});
  // Wait until both children run.
  for (int i = 0; i < 200 && (f.log("one").empty() || f.log("two").empty()); ++i) {
    std::this_thread::sleep_for(20ms);
  }
  ASSERT_NE(f.log("one").find("started"), std::string::npos);
  ASSERT_NE(f.log("two").find("started"), std::string::npos);
  p.signal(SIGTERM);
  ASSERT_TRUE(p.wait(20s)) << p.output();
  EXPECT_EQ(p.exit_code(), 0) << p.output();
  EXPECT_NE(f.log("one").find("got TERM"), std::string::npos);
  EXPECT_NE(f.log("two").find("got TERM"), std::string::npos);
}

TEST(Launch, BadLaunchFilesAreRejectedNamingTheKey) {
  {
    LaunchFile f("services:\n  - name: x\n    exec: /bin/true\n    restart: sometimes\n");
    Process p({bin("neuroservo"), "launch", f.path});
    ASSERT_TRUE(p.wait(10s));
    EXPECT_NE(p.exit_code(), 0);
    EXPECT_NE(p.output().find("services[0].restart"), std::string::npos) << p.output();
    EXPECT_NE(p.output().find("[never, on-failure, always]"), std::string::npos) << p.output();
  }
  {
    LaunchFile f("services:\n  - name: x\n    exec: /bin/true\n    colour: red\n");
    Process p({bin("neuroservo"), "launch", f.path});
    ASSERT_TRUE(p.wait(10s));
    EXPECT_NE(p.exit_code(), 0);
    EXPECT_NE(p.output().find("'services[0].colour'"), std::string::npos) << p.output();
  }
  {
    LaunchFile f("services: []\n");
    Process p({bin("neuroservo"), "launch", f.path});
    ASSERT_TRUE(p.wait(10s));
    EXPECT_NE(p.exit_code(), 0);
    EXPECT_NE(p.output().find("'services'"), std::string::npos) << p.output();
  }
}

TEST(Launch, MissingExecutableIsReported) {
  LaunchFile f("services:\n  - name: ghost\n    exec: /nonexistent/neuroservo-ghost\n");
  Process p({bin("neuroservo"), "launch", f.path});
  ASSERT_TRUE(p.wait(10s));
  EXPECT_NE(p.exit_code(), 0);
  EXPECT_NE(p.output().find("cannot run '/nonexistent/neuroservo-ghost'"), std::string::npos)
      << p.output();
  EXPECT_NE(p.output().find("required service ghost died"), std::string::npos) << p.output();
}

TEST(Launch, ShippedLaunchFilesCheckAndNameExistingConfigs) {
  // The demo (local.yaml, the SNN loop) and the other shipped launch files: they parse, and every
  // config file they pass to a service exists (a rename would otherwise surface only at launch).
  for (const char* name :
       {"local.yaml", "teacher.yaml", "bringup.yaml", "calibrate.yaml", "record.yaml", "replay.yaml",
        "soak.yaml"}) {
    const std::string file = neuroservo::testing::source(std::string("deploy/") + name);
    Process p({bin("neuroservo"), "launch", "--check", file});
    ASSERT_TRUE(p.wait(120s)) << name;
    EXPECT_EQ(p.exit_code(), 0) << name << ": " << p.output();
    std::ifstream in(file);
    const std::string text((std::istreambuf_iterator<char>(in)), {});
    const std::string dir = "${LAUNCH_DIR}/";
    int configs = 0;
    for (std::size_t at = text.find(dir); at != std::string::npos; at = text.find(dir, at + 1)) {
      const std::size_t end = text.find('"', at);
      const std::string rel = text.substr(at + dir.size(), end - at - dir.size());
      EXPECT_TRUE(fs::exists(neuroservo::testing::source("deploy/" + rel))) << name << ": " << rel;
      ++configs;
    }
    EXPECT_GT(configs, 0) << name;
  }
}

namespace {

/// deploy/teacher.yaml (the teacher loop) with its configs taken from the source tree, edited by
/// `edit`.
std::string teacher_launch(const std::function<void(std::string&)>& edit) {
  std::ifstream in(neuroservo::testing::source("deploy/teacher.yaml"));
  std::string text((std::istreambuf_iterator<char>(in)), {});
  const std::string dir = "${LAUNCH_DIR}";
  for (std::size_t at = text.find(dir); at != std::string::npos; at = text.find(dir, at))
    text.replace(at, dir.size(), neuroservo::testing::source("deploy"));
  edit(text);
  return text;
}

void remove_block(std::string& text, const std::string& first_line) {
  const std::size_t at = text.find(first_line);
  ASSERT_NE(at, std::string::npos) << first_line;
  const std::size_t next = text.find("  - name:", at + first_line.size());
  text.erase(at, next - at);
}

}  // namespace

TEST(LaunchCheck, TooFewMembersForTheSummaryAreNamed) {
  LaunchFile f(teacher_launch([](std::string& t) { remove_block(t, "  - name: pfc_predict_2\n"); }));
  Process p({bin("neuroservo"), "launch", "--check", f.path});
  ASSERT_TRUE(p.wait(120s));
  EXPECT_EQ(p.exit_code(), 2) << p.output();
  EXPECT_NE(p.output().find("expects 3 members"), std::string::npos) << p.output();
  EXPECT_NE(p.output().find("the launch runs 2 pfc_predict services"), std::string::npos)
      << p.output();
}

TEST(LaunchCheck, AnInputNobodyWritesIsNamed) {
  // Without the cerebellum, the gateway's required input cerebellum/torque has no writer.
  LaunchFile f(teacher_launch([](std::string& t) { remove_block(t, "  - name: cerebellum\n"); }));
  Process p({bin("neuroservo"), "launch", "--check", f.path});
  ASSERT_TRUE(p.wait(120s));
  EXPECT_EQ(p.exit_code(), 2) << p.output();
  EXPECT_NE(p.output().find("service 'gateway' reads cerebellum/torque, which no service of this "
                            "launch writes"),
            std::string::npos)
      << p.output();
}

TEST(LaunchCheck, AServiceConfigThatDoesNotParseIsNamedWithItsKey) {
  // A region file choosing the snn backend without the model file it needs.
  LaunchFile f("");
  const std::string cfg = (f.dir / "cerebellum.yaml").string();
  std::ofstream(cfg) << "backend: snn\n";
  std::ofstream(f.path, std::ios::app) << teacher_launch([&](std::string& t) {
    const std::string from = neuroservo::testing::source("deploy") + "/config/teacher/cerebellum.yaml";
    const std::size_t at = t.find(from);
    ASSERT_NE(at, std::string::npos);
    t.replace(at, from.size(), cfg);
  });
  Process p({bin("neuroservo"), "launch", "--check", f.path});
  ASSERT_TRUE(p.wait(120s));
  EXPECT_EQ(p.exit_code(), 2) << p.output();
  EXPECT_NE(p.output().find(cfg + ": key 'model' is required with backend: snn"),
            std::string::npos)
      << p.output();
}

TEST(LaunchCheck, AServiceOutsideTheDeclarationIsNamed) {
  LaunchFile f(std::string("services:\n  - name: worker\n") + kSleeper);
  Process p({bin("neuroservo"), "launch", "--check", f.path});
  ASSERT_TRUE(p.wait(60s));
  EXPECT_EQ(p.exit_code(), 2) << p.output();
  EXPECT_NE(p.output().find("service 'worker' (/bin/sh): not a node of the loop declaration"),
            std::string::npos)
      << p.output();
}
