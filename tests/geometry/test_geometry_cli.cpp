// `neuroservo distance` end to end: runs the built CLI on a small stream with bad lines.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cstdio>
#include <cstdlib>
#include <numbers>
#include <unistd.h>
#include <filesystem>
#include <fstream>
#include <string>
#include <sys/wait.h>
#include <vector>

namespace {

struct CliRun {
  int status = -1;
  std::vector<std::string> lines;
};

CliRun run_cli(const std::string& args, const std::string& input) {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("geom_cli_" + std::to_string(::getpid()) + "_" + std::to_string(std::rand()));
  std::filesystem::create_directories(dir);
  const auto in = dir / "in.jsonl";
  std::ofstream(in) << input;
  const std::string cmd = std::string(NEUROSERVO_BINARY_DIR "/bin/neuroservo distance ") + args +
                          " < " + in.string() + " 2>&1";
  CliRun r;
  FILE* p = ::popen(cmd.c_str(), "r");
  if (!p) return r;
  char buf[4096];
  std::string cur;
  while (std::fgets(buf, sizeof buf, p)) {
    cur += buf;
    if (!cur.empty() && cur.back() == '\n') {
      cur.pop_back();
      r.lines.push_back(cur);
      cur.clear();
    }
  }
  const int st = ::pclose(p);
  r.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  std::filesystem::remove_all(dir);
  return r;
}

const char* kGood =
    R"({"a":{"p":[0,0,0],"d":[1,0,0],"R":492.5},"b":{"p":[0,2000,0],"d":[0,1,0],"R":492.5,"L":5000}})";

}  // namespace

TEST(GeometryCli, StreamWithBadLinesInTheMiddle) {
  const std::string input = std::string(kGood) + "\n" +
                            R"({"a":{"p":[0,0,0],"d":[0,0,0],"R":1},"b":{"p":[0,0,0],"d":[1,0,0],"R":1}})" "\n" +
                            R"({"a":{"p":[0,0,0],"d":[1,0,0],"R":1}})" "\n" +
                            "{not json\n" +
                            R"({"id":"x","a":{"p":[0,0,0],"d":[2,0,0],"R":100,"L":1000},"b":{"p":[500,300,0],"d":[1,0,0],"R":100,"L":"5"}})" "\n" +
                            R"({"a":{"p":[0,0,0],"d":[1,0,0],"R":0},"b":{"p":[0,0,0],"d":[1,0,0],"R":1}})" "\n" +
                            R"({"id":"y","a":{"p":[0,0,0],"d":[2,0,0],"R":100,"L":1000},"b":{"p":[500,300,0],"d":[1,0,0],"R":100}})" "\n";
  const CliRun r = run_cli("", input);
  EXPECT_EQ(r.status, 1);  // some lines were errors
  ASSERT_EQ(r.lines.size(), 7u);
  using nlohmann::json;
  const json first = json::parse(r.lines[0]);
  EXPECT_NEAR(first["r"].get<double>(), 1507.5, 1e-6);
  EXPECT_NEAR(first["theta"].get<double>(), std::numbers::pi / 2, 1e-9);
  EXPECT_FALSE(first["overlap"].get<bool>());
  EXPECT_LE(first["gap"].get<double>(), 1e-3);
  EXPECT_EQ(first["s"].size(), 3u);
  auto error_of = [&](int i) { return json::parse(r.lines[i]).value("error", std::string()); };
  EXPECT_NE(error_of(1).find("line 2: a.d: must be non-zero"), std::string::npos) << error_of(1);
  EXPECT_NE(error_of(2).find("missing key \"b\""), std::string::npos) << error_of(2);
  EXPECT_NE(error_of(3).find("not valid JSON"), std::string::npos) << error_of(3);
  EXPECT_NE(error_of(4).find("b.L: must be a number"), std::string::npos) << error_of(4);
  EXPECT_EQ(json::parse(r.lines[4])["id"], "x");
  EXPECT_NE(error_of(5).find("a.R: must be > 0"), std::string::npos) << error_of(5);
  // The stream goes on after the bad lines; a non-unit d is normalised.
  const json last = json::parse(r.lines[6]);
  EXPECT_EQ(last["id"], "y");
  EXPECT_NEAR(last["r"].get<double>(), 100.0, 1e-6);
  EXPECT_NEAR(last["s"][1].get<double>(), 100.0, 1e-6);
}

TEST(GeometryCli, AllGoodLinesExitZero) {
  const CliRun r = run_cli("--gap-tolerance 1e-4", std::string(kGood) + "\n" + kGood + "\n");
  EXPECT_EQ(r.status, 0);
  EXPECT_EQ(r.lines.size(), 2u);
}

TEST(GeometryCli, BadOptionIsRejected) {
  const CliRun r = run_cli("--gap-tolerance -1", std::string(kGood) + "\n");
  EXPECT_NE(r.status, 0);
  ASSERT_FALSE(r.lines.empty());
  EXPECT_NE(r.lines[0].find("gap-tolerance"), std::string::npos) << r.lines[0];
}
