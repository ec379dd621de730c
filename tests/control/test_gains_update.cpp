// One gains file, several tuning stages (control/gains_update.hpp): a stage sets its own keys and
// provenance lines and keeps every other line byte for byte, so no stage undoes another.
#include <gtest/gtest.h>

#include <functional>
#include <sstream>
#include <stdexcept>

#include "neuroservo/control/gains.hpp"
#include "neuroservo/control/gains_update.hpp"
#include "tune_cli.hpp"

using namespace neuroservo::control;
using neuroservo::control::test::kShippedGains;
using neuroservo::control::test::lines_but;
using neuroservo::control::test::read_text;

namespace {

/// Every gain other than the shipped file's.
ControlGains other_gains() {
  ControlGains g = load_gains(kShippedGains);
  g.K_rs = Eigen::Vector3d(1.5, 2.5, 3.5).asDiagonal();
  g.K_rd = Eigen::Vector3d(0.15, 0.25, 0.35).asDiagonal();
  g.K_ap = {11, 12, 13, 14};
  g.K_ai = {5, 6, 7, 8};
  g.K_ar = Eigen::Matrix3d::Identity() * 7.0;
  g.baseline_k_s = 2.75;
  g.baseline_k_d = 0.125;
  return g;
}

std::string message_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(GainsUpdate, AStageSetsItsKeysAndKeepsEveryOtherLineByteForByte) {
  const std::string shipped = read_text(kShippedGains);
  const ControlGains before = parse_gains(shipped), tuned = other_gains();
  for (const std::string& name : kTuningStageValues) {
    const TuningStage stage = tuning_stage_from_string(name);
    std::vector<std::string> keys;
    for (const auto& k : owned_keys(stage)) keys.push_back(k.substr(k.find('.') + 1));
    const std::string out =
        update_gains_text(shipped, stage, tuned, {"neuroservo tune " + name + " --x 1", "why"});
    EXPECT_EQ(lines_but(out, name, keys), lines_but(shipped, name, keys)) << name;
    EXPECT_NE(out, shipped) << name;
    const ControlGains g = parse_gains(out);
    const bool rep = name == "repulsion", base = name == "baseline", att = name == "attraction",
               pre = name == "predictive";
    EXPECT_EQ(g.K_rs, (rep ? tuned : before).K_rs) << name;
    EXPECT_EQ(g.K_rd, (rep ? tuned : before).K_rd) << name;
    EXPECT_EQ(g.baseline_k_s, (base ? tuned : before).baseline_k_s) << name;
    EXPECT_EQ(g.baseline_k_d, (base ? tuned : before).baseline_k_d) << name;
    EXPECT_EQ(g.K_ap, (att ? tuned : before).K_ap) << name;
    EXPECT_EQ(g.K_ai, (att ? tuned : before).K_ai) << name;
    EXPECT_EQ(g.K_ar, (pre ? tuned : before).K_ar) << name;
    EXPECT_EQ(g.dt, before.dt);
    EXPECT_EQ(g.epsilon, before.epsilon);
    EXPECT_EQ(g.sigma0, before.sigma0);
    // The stage's provenance replaces its old lines, in their place.
    const std::string mine = "# " + name + ": neuroservo tune " + name + " --x 1\n# " + name +
                             ": why\n";
    EXPECT_NE(out.find(mine), std::string::npos) << out;
    EXPECT_EQ(out.find("# " + name + ":"), shipped.find("# " + name + ":")) << name;
    EXPECT_EQ(out.find("# " + name + ":", out.find(mine) + mine.size()), std::string::npos);
    // Again with the same result: the same text.
    EXPECT_EQ(update_gains_text(out, stage, tuned, {"neuroservo tune " + name + " --x 1", "why"}),
              out);
  }
}

TEST(GainsUpdate, StagesComposeWithoutUndoingEachOther) {
  const ControlGains tuned = other_gains();
  std::string text = read_text(kShippedGains);
  for (const std::string& name : kTuningStageValues)
    text = update_gains_text(text, tuning_stage_from_string(name), tuned, {name + " made it"});
  const ControlGains g = parse_gains(text);
  EXPECT_EQ(g.K_rs, tuned.K_rs);
  EXPECT_EQ(g.baseline_k_d, tuned.baseline_k_d);
  EXPECT_EQ(g.K_ai, tuned.K_ai);
  EXPECT_EQ(g.K_ar, tuned.K_ar);
  for (const std::string& name : kTuningStageValues)
    EXPECT_NE(text.find("# " + name + ": " + name + " made it\n"), std::string::npos) << name;
}

TEST(GainsUpdate, FirstProvenanceEndsTheLeadingCommentsAndIndentationIsKept) {
  std::ostringstream s;
  write_gains_yaml(s, ControlGains{}, "hand-written");
  std::string text = s.str();
  // Four-space entries and a comment on a key no stage owns.
  std::string four;
  std::istringstream in(text);
  for (std::string l; std::getline(in, l);) {
    if (l.rfind("  ", 0) == 0) l = "  " + l;
    if (l.rfind("    epsilon:", 0) == 0) l += "  # set by hand";
    four += l + "\n";
  }
  ControlGains tuned;
  tuned.K_ar = Eigen::Matrix3d::Identity() * 3.0;
  const std::string out = update_gains_text(four, TuningStage::predictive, tuned, {"p"});
  EXPECT_EQ(out.rfind("# hand-written\n# predictive: p\n", 0), 0u) << out;
  EXPECT_NE(out.find("    K_ar:\n      - [3, 0, 0]\n"), std::string::npos) << out;
  EXPECT_NE(out.find("    epsilon: 800  # set by hand\n"), std::string::npos) << out;
  EXPECT_EQ(parse_gains(out).K_ar, tuned.K_ar);
  // No comment at all: the provenance starts the file.
  const std::string bare = four.substr(four.find('\n') + 1);
  const std::string first = update_gains_text(bare, TuningStage::predictive, tuned, {"p"});
  EXPECT_EQ(first.rfind("# predictive: p\n", 0), 0u);
}

TEST(GainsUpdate, ErrorsNameTheFileAndTheKey) {
  const std::string shipped = read_text(kShippedGains);
  const ControlGains g;
  const std::string bad =
      message_of([&] { update_gains_text("dt: 0.05\n", TuningStage::baseline, g, {}, "f.yaml"); });
  EXPECT_NE(bad.find("f.yaml: "), std::string::npos) << bad;
  // A layout the stage cannot rewrite line by line (flow map): named, nothing guessed.
  std::string flow = shipped;
  const auto at = flow.find("predictive:\n");
  const auto end = flow.find("baseline:\n");
  flow.replace(at, end - at, "predictive: {K_ar: [40, 40, 40], sigma0: 13.6}\n");
  ASSERT_NO_THROW(parse_gains(flow));
  const std::string m =
      message_of([&] { update_gains_text(flow, TuningStage::predictive, g, {}, "f.yaml"); });
  EXPECT_NE(m.find("f.yaml: predictive.K_ar: not found"), std::string::npos) << m;
  EXPECT_NO_THROW(update_gains_text(flow, TuningStage::repulsion, g, {}, "f.yaml"));
  const std::string s = message_of([] { tuning_stage_from_string("cerebellum"); });
  EXPECT_NE(s.find("[repulsion, baseline, attraction, predictive]"), std::string::npos) << s;
  EXPECT_THROW(update_gains_file("/nonexistent/gains.yaml", TuningStage::baseline, g, {}),
               std::runtime_error);
}
