// `neuroservo bench loop`: a few real-time steps of the teacher loop on the case's own domain,
// until 5 measured steps have their command (an event, so a loaded machine only makes it slower).
// Checks the summary's shape (every declared hop measured, ordered statistics, the commands
// counted, the split summing to the whole) and that nothing of the domain is left in /dev/shm;
// never a timing. And the refusals that need no DDS.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <set>

#include <nlohmann/json.hpp>

#include <neuroservo/loop/declaration.hpp>

#include "../support/cli.hpp"
#include "../support/process.hpp"

namespace {

namespace fs = std::filesystem;
using neuroservo::testing::run_neuroservo;

/// A fresh work folder, removed when the case ends (also when an assertion ends it early).
struct WorkDir {
  fs::path path;
  explicit WorkDir(const std::string& name)
      : path(fs::temp_directory_path() /
             ("neuroservo-bench-loop-" + name + "-" + std::to_string(getpid()))) {
    fs::remove_all(path);
    fs::create_directories(path);
  }
  ~WorkDir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
};

void expect_ordered(const nlohmann::json& s, const std::string& what) {
  ASSERT_GT(s["count"].get<int>(), 0) << what;
  const double p50 = s["p50_ms"], p99 = s["p99_ms"], max = s["max_ms"];
  EXPECT_LE(p50, p99) << what;
  EXPECT_LE(p99, max) << what;
}

TEST(BenchLoop, AFewRealTimeStepsMeasureEveryDeclaredHop) {
  const int domain = neuroservo::testing::test_domain(130);
  const WorkDir work("teacher");
  const fs::path& dir = work.path;
  const auto r = run_neuroservo("bench loop --backends teacher --commands 5 --warmup 2 --domain " +
                                std::to_string(domain) + " --out '" + dir.string() + "'");
  ASSERT_EQ(r.rc, 0) << r.output;
  EXPECT_NE(r.output.find("end to end: rig/frames -> gateway/command"), std::string::npos) << r.output;
  std::ifstream f(dir / "summary.json");
  ASSERT_TRUE(f) << r.output;
  const auto s = nlohmann::json::parse(f);

  // Every hop the declaration makes: a non-optional node's per-step input to its output.
  const auto& decl = neuroservo::loop::Declaration::get();
  std::set<std::string> declared, measured;
  for (const auto& n : decl.nodes()) {
    if (n.optional || n.name == "rig") continue;
    for (const auto& in : n.inputs) {
      if (decl.topic(in.topic).qos == "latched") continue;
      for (const auto& out : n.outputs) declared.insert(n.name + ": " + in.topic + " > " + out.topic);
    }
  }
  ASSERT_EQ(declared.size(), 9u);  // v1, vh, pfc_predict, pfc_summary, pfc_plan 2, cerebellum, gateway 2
  for (const auto& h : s["hops"]) {
    const std::string name = h["node"].get<std::string>() + ": " + h["from"].get<std::string>() +
                             " > " + h["to"].get<std::string>();
    measured.insert(name);
    expect_ordered(h, name);
    expect_ordered(h["dds_of_upstream"], name + " (DDS)");
  }
  EXPECT_EQ(measured, declared);
  EXPECT_EQ(s["members"].get<int>(), 3);  // pfc_summary.yaml's members, one process each

  const auto& e2e = s["end_to_end"];
  expect_ordered(e2e, "end to end");
  EXPECT_EQ(e2e["from"], "rig/frames");
  EXPECT_EQ(e2e["to"], "gateway/command");
  const auto& split = e2e["split"];
  const double sum = split["publish_share"].get<double>() + split["dds_share"].get<double>() +
                     split["node_share"].get<double>();
  EXPECT_NEAR(sum, 1.0, 1e-9);  // the three parts telescope to the whole
  EXPECT_GT(split["dds_share"].get<double>(), 0.0);

  const auto& c = s["commands"];
  EXPECT_GE(c["expected"].get<int>(), 5);  // the measured steps, each with a frame
  EXPECT_GE(c["received"].get<int>(), 5);  // --commands 5: it ran until it had them
  EXPECT_EQ(c["received"].get<int>() + c["none"].get<int>(), c["expected"].get<int>());
  EXPECT_EQ(c["missed_period"].get<int>(), c["late"].get<int>() + c["none"].get<int>());
  EXPECT_LE(c["missed_period"].get<int>(), c["expected"].get<int>());
  EXPECT_GT(c["received"].get<int>(), 0);
  EXPECT_EQ(s["period_ms"].get<double>(), 50.0);
  EXPECT_TRUE(s["error"].is_null());
  EXPECT_TRUE(fs::is_regular_file(dir / "launch.yaml"));

  // Nothing of the domain is left: every process gone, the port files removed.
  EXPECT_TRUE(neuroservo::testing::dds_shm_ports(domain).empty());
}

TEST(BenchLoop, BadOptionsAreRefusedBeforeAnythingRuns) {
  auto r = run_neuroservo("bench loop --backends neural");
  EXPECT_NE(r.rc, 0);
  EXPECT_NE(r.output.find("--backends"), std::string::npos) << r.output;
  r = run_neuroservo("bench loop --steps 0");
  EXPECT_NE(r.rc, 0);
  EXPECT_NE(r.output.find("--steps"), std::string::npos) << r.output;
  const WorkDir work("noregions");
  const fs::path& dir = work.path;
  r = run_neuroservo("bench loop --config '" + dir.string() + "' --out '" + (dir / "o").string() + "'");
  EXPECT_EQ(r.rc, 1);
  EXPECT_NE(r.output.find("v1.yaml (every region's file is needed)"), std::string::npos) << r.output;
}

}  // namespace
