// `neuroservo eval report`: the page is assembled from the steps' files (numbers read from their
// JSON, a missing one shown as such), --resume skips finished steps, bad choices are refused.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <unistd.h>

#include "../support/cli.hpp"

namespace fs = std::filesystem;
using neuroservo::testing::run_neuroservo;

namespace {

const char* kSteps[] = {"data_v1", "data_vh", "data_pfc_predict", "data_plan", "v1", "vh",
                        "cerebellum", "pfc_predict", "pfc_plan", "loop_snn", "fig13_run", "loop_teacher",
                        "fig11", "fig13"};

fs::path temp_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("neuroservo_report_" + name + "_" +
                                                  std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

void write(const fs::path& p, const std::string& text) {
  fs::create_directories(p.parent_path());
  std::ofstream(p) << text;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace

TEST(EvalReport, ThePageCarriesTheStepsNumbersAndSaysWhatIsMissing) {
  const fs::path d = temp_dir("page");
  // Every step but Fig. 13 finished earlier; Fig. 13 runs and fails (no run of its episode here).
  for (const char* s : kSteps)
    if (std::string(s) != "fig13") write(d / "logs" / (std::string(s) + ".done"), "ok\n");
  write(d / "v1/perception_v1.json",
        R"({"snn": {"position_full_res_px": {"mean": 0.123, "std": 4.567},
                    "angle_rad": {"mean": 0.0011, "std": 0.0222}}})");
  write(d / "loop_snn/summary.json",
        R"({"controllers": {"predictive": {"episodes_with_collision": 3, "goals_reached": 17}},
            "comparison": {"predictive_mean_intrusion_um": 12.5, "baseline_mean_intrusion_um": 250.0,
                           "ratio_predictive_to_baseline": 0.05}})");
  const auto r = run_neuroservo("eval report --resume --out " + d.string());
  EXPECT_EQ(r.rc, 1) << r.output;
  EXPECT_NE(r.output.find("Fig. 13 (logs/fig13.log) ... FAILED (exit 1, logs/fig13.log)"), std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("1 steps failed"), std::string::npos) << r.output;
  EXPECT_NE(slurp(d / "logs/fig13.log").find("fig13.py: cannot read"), std::string::npos);
  std::size_t skipped = 0;
  for (std::size_t p = r.output.find("done earlier"); p != std::string::npos;
       p = r.output.find("done earlier", p + 1))
    ++skipped;
  EXPECT_EQ(skipped, std::size(kSteps) - 1) << r.output;
  const std::string page = slurp(d / "report.md");
  EXPECT_NE(page.find("| 0.12 / 4.57 |"), std::string::npos) << page;      // V1 positions
  EXPECT_NE(page.find("| 0.0011 / 0.0222 |"), std::string::npos) << page;  // V1 angles
  EXPECT_NE(page.find("| 12.5 / 250.0 (ratio 0.050) |"), std::string::npos) << page;
  EXPECT_NE(page.find("episodes with a collision | 0 (\"collision-free\") | 3 |"), std::string::npos)
      << page;
  // VH's file is absent: its cells say so instead of a number, its figure is named as not drawn.
  EXPECT_NE(page.find("VH distance r error, mean / std [µm] | 0.88 / 13.77 | – / – |"),
            std::string::npos)
      << page;
  EXPECT_NE(page.find("Fig. 7, VH: not drawn"), std::string::npos) << page;
  EXPECT_NE(page.find("| Fig. 13 | **failed** |"), std::string::npos) << page;
  EXPECT_FALSE(fs::exists(d / "report.md.part"));
  fs::remove_all(d);
}

TEST(EvalReport, PaperPresetWithoutModelsAndTeacherConfigsAreRefused) {
  const fs::path d = temp_dir("refused");
  const auto paper = run_neuroservo("eval report --preset paper --out " + (d / "out").string());
  EXPECT_EQ(paper.rc, 2);
  EXPECT_NE(paper.output.find("no paper-scale models are shipped"), std::string::npos)
      << paper.output;
  // The teacher configs name no networks: the report runs networks, so it says which file.
  const auto teacher = run_neuroservo("eval report --snn-config " NEUROSERVO_SOURCE_DIR
                                      "/deploy/config/teacher --out " + (d / "out").string());
  EXPECT_EQ(teacher.rc, 2);
  EXPECT_NE(teacher.output.find("cerebellum.yaml: backend is not snn"), std::string::npos)
      << teacher.output;
  fs::remove_all(d);
}
