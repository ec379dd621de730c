// `neuroservo tune`, each stage on a copy of the shipped gains file with small budgets: the file
// it writes parses and says which command made the stage's part, the other stages' keys and lines
// are kept byte for byte, and bad options are refused naming them (the file left as it was).
#include <gtest/gtest.h>

#include "neuroservo/control/gains.hpp"
#include "neuroservo/control/gains_update.hpp"
#include "tune_cli.hpp"

using namespace neuroservo::control;
using neuroservo::control::test::GainsCopy;
using neuroservo::control::test::kShippedGains;
using neuroservo::control::test::lines_but;
using neuroservo::control::test::run_cli;
using neuroservo::control::test::read_text;

namespace {

std::vector<std::string> key_names(TuningStage stage) {
  std::vector<std::string> keys;
  for (const auto& k : owned_keys(stage)) keys.push_back(k.substr(k.find('.') + 1));
  return keys;
}

/// Runs `tune <stage> <args> --out COPY`; checks that the copy parses, starts the stage's lines
/// with `command` and keeps every line that is not the stage's. Returns the copy's gains.
ControlGains run_stage(const std::string& stage, const std::string& args,
                       const std::string& command) {
  GainsCopy copy(stage);
  const auto r = run_cli("tune " + stage + " " + args + " --out " + copy.path());
  EXPECT_EQ(r.rc, 0) << r.output;
  const std::string text = copy.text();
  const std::string shipped = read_text(kShippedGains);
  const auto keys = key_names(tuning_stage_from_string(stage));
  EXPECT_EQ(lines_but(text, stage, keys), lines_but(shipped, stage, keys)) << text;
  EXPECT_NE(text.find("\n# " + stage + ": " + command + "\n"), std::string::npos) << text;
  EXPECT_NE(r.output.find("updated " + copy.path()), std::string::npos) << r.output;
  return parse_gains(text, copy.path());
}

}  // namespace

TEST(TuneCli, AttractionStageReproducesTheShippedFile) {
  GainsCopy copy("attraction_same");
  const auto r = run_cli("tune attraction --out " + copy.path());
  ASSERT_EQ(r.rc, 0) << r.output;
  EXPECT_EQ(copy.text(), read_text(kShippedGains));  // same gains, same provenance
}

TEST(TuneCli, RepulsionAndBaselineStagesWriteOnlyTheirKeys) {
  const ControlGains shipped = load_gains(kShippedGains);
  const ControlGains rep = run_stage(
      "repulsion", "--seed 3 --episodes 4 --evaluations 12",
      "neuroservo tune repulsion --seed 3 --episodes 4 --evaluations 12 --s-T 400 --tau-max 2000");
  EXPECT_NE(rep.K_rs, shipped.K_rs);
  EXPECT_EQ(rep.baseline_k_s, shipped.baseline_k_s);
  const ControlGains base = run_stage(
      "baseline", "--seed 3 --episodes 4 --evaluations 12 --s-T 350",
      "neuroservo tune baseline --seed 3 --episodes 4 --evaluations 12 --s-T 350 --tau-max 2000");
  EXPECT_NE(base.baseline_k_s, shipped.baseline_k_s);
  EXPECT_EQ(base.K_rs, shipped.K_rs);
}

TEST(TunePredictive, ASmallSweepWritesTheSmallestGainThatMeetsTheCriteria) {
  // A target no controller can miss: the smallest k with no collision and as many goals.
  const ControlGains g = run_stage(
      "predictive", "--episodes 2 --k 40,5 --target-ratio 1000 --jobs 2",
      "neuroservo tune predictive --seed 1001 --episodes 2 --k 5,40 --target-ratio 1000");
  EXPECT_EQ(g.K_ar, Eigen::Matrix3d::Identity() * 5.0);
}

TEST(TuneCli, BadOptionsAreRefusedNamingThemAndLeaveTheFile) {
  GainsCopy copy("bad");
  const std::string out = " --out " + copy.path();
  auto expect_refused = [&](const std::string& args, const std::string& named) {
    const auto r = run_cli("tune " + args);
    EXPECT_NE(r.rc, 0) << args;
    EXPECT_NE(r.output.find(named), std::string::npos) << args << ":\n" << r.output;
    EXPECT_EQ(copy.text(), read_text(kShippedGains)) << args;
  };
  expect_refused("repulsion --out /nonexistent/gains.yaml", "--out: cannot read");
  expect_refused("repulsion --episodes 0" + out, "--episodes");
  expect_refused("baseline --s-T -1" + out, "--s-T");
  expect_refused("predictive --k 5,abc" + out, "--k");
  expect_refused("predictive --k 0" + out, "--k");
  expect_refused("predictive --planner-saturation sideways" + out, "--planner-saturation");
  expect_refused("all --episodes 5" + out, "--episodes");  // `all` runs the stages' defaults
  expect_refused("cerebellum" + out, "cerebellum");
  expect_refused("", "name a stage: repulsion, baseline, attraction, predictive or all");
  expect_refused("predictive --episodes 2 --k 5 --target-ratio 1e-9" + out, "no k of --k met");
  // A gains file that does not parse: a config error (exit 2), the key named, nothing written.
  GainsCopy broken("broken");
  std::string text = broken.text();
  text.replace(text.find("sigma0: 13.6"), 12, "sigma0: abc");
  std::ofstream(broken.path()) << text;
  const auto r = run_cli("tune attraction --out " + broken.path());
  EXPECT_EQ(r.rc, 2);
  EXPECT_NE(r.output.find("predictive.sigma0"), std::string::npos) << r.output;
  EXPECT_EQ(broken.text(), text);
}
