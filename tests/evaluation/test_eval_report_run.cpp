// `neuroservo eval report --quick`: every step of the pipeline runs on the shipped models and the
// page links every figure it drew (slow label: about two minutes on 2 idle cores).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <unistd.h>

#include "../support/cli.hpp"

namespace fs = std::filesystem;

TEST(EvalReportRun, QuickRunFinishesEveryStepAndDrawsEveryFigure) {
  const fs::path d = fs::temp_directory_path() / ("neuroservo_report_run_" + std::to_string(::getpid()));
  fs::remove_all(d);
  const auto r = neuroservo::testing::run_neuroservo("eval report --quick --episodes 1 -j 2 --out " +
                                                     d.string());
  ASSERT_EQ(r.rc, 0) << r.output;
  EXPECT_EQ(r.output.find("FAILED"), std::string::npos) << r.output;
  for (const char* f : {"v1/fig7_v1.png", "v1/fig10_v1.png", "vh/fig7_vh.png", "vh/fig10_vh.png",
                        "cerebellum/fig8.png", "pfc_predict/fig9.png", "loop_snn/fig11.png",
                        "fig13.png", "report.md"})
    EXPECT_TRUE(fs::exists(d / f)) << f;
  std::ifstream in(d / "report.md");
  std::stringstream page;
  page << in.rdbuf();
  EXPECT_EQ(page.str().find("not drawn, see"), std::string::npos) << page.str();
  EXPECT_EQ(page.str().find("**failed**"), std::string::npos) << page.str();
  fs::remove_all(d);
}
