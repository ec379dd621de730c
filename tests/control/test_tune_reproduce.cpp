// The shipped gains file is what its stages write: each stage's first provenance line, the
// command that made its part, run again on a copy in the file's order gives the file back byte
// for byte (gains and provenance). Slow: the predictive stage runs its whole closed-loop sweep.
#include <gtest/gtest.h>

#include "neuroservo/control/gains_update.hpp"
#include "tune_cli.hpp"

using namespace neuroservo::control;
using neuroservo::control::test::GainsCopy;
using neuroservo::control::test::kShippedGains;
using neuroservo::control::test::run_cli;
using neuroservo::control::test::read_text;

TEST(TuneReproduce, EveryStageCommandOfTheShippedFileGivesItBack) {
  const std::string shipped = read_text(kShippedGains);
  GainsCopy copy("reproduce");
  int stages = 0;
  for (const std::string& name : kTuningStageValues) {
    const std::string head = "# " + name + ": neuroservo tune " + name;
    const auto at = shipped.find(head);
    ASSERT_NE(at, std::string::npos) << "no command line for stage " << name;
    const auto from = at + std::string("# " + name + ": neuroservo ").size();
    const std::string args = shipped.substr(from, shipped.find('\n', at) - from);
    const auto r = run_cli(args + " --out " + copy.path());
    ASSERT_EQ(r.rc, 0) << args << ":\n" << r.output;
    ++stages;
  }
  EXPECT_EQ(stages, 4);
  EXPECT_EQ(copy.text(), shipped);
}
