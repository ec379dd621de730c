// Faults in the multi-process teacher loop, the quick subset (the whole matrix:
// test_fault_matrix, label slow). Each case is one episode of `neuroservo eval faults` on its own
// DDS domain (base 200); the harness waits on events (rig steps, the monitor's exit), never on a
// fixed time. And the two rules they rest on, without processes: a bad --fault is refused, and a
// safe stop halts the simulated stages instead of letting them coast.
#include <gtest/gtest.h>

#include <neuroservo/sim/rig.hpp>

#include "../support/cli.hpp"
#include "fault_cases.hpp"

namespace {

using neuroservo::testing::run_fault_cases;
using neuroservo::testing::test_domain;

TEST(Faults, PlannerKilledMidEpisodeIsRestartedAndTheEpisodeReachesItsGoal) {
  const auto cases = run_fault_cases("--services pfc_plan --faults kill", test_domain(200), "kill");
  ASSERT_EQ(cases.size(), 1u);
}

TEST(Faults, V1StoppedPastTheDeadlineGetsASafeStopAndNothingMoves) {
  const auto cases = run_fault_cases("--services v1 --faults stop", test_domain(200), "stop");
  ASSERT_EQ(cases.size(), 1u);
  EXPECT_GE(cases[0]["steps_stopped"].get<int>(), 1);
}

TEST(Faults, ABadFaultSpecIsRefusedNamingTheForms) {
  const auto r = neuroservo::testing::run_neuroservo("--help");  // the CLI exists
  ASSERT_EQ(r.rc, 0) << r.output;
  const std::string cmd = "'" NEUROSERVO_BINARY_DIR "/bin/neuroservo-v1' --fault drop:5 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  ASSERT_NE(p, nullptr);
  std::string out;
  char buf[512];
  for (std::size_t n; (n = fread(buf, 1, sizeof buf, p)) > 0;) out.append(buf, n);
  const int st = pclose(p);
  EXPECT_EQ(WEXITSTATUS(st), 2) << out;
  EXPECT_NE(out.find("--fault 'drop:5': wrong number of fields (use drop:K:N or delay:K:N:S"),
            std::string::npos)
      << out;
}

TEST(SafeStop, AHaltedRigDoesNotCoast) {
  using neuroservo::sim::Rig;
  Rig moving{neuroservo::sim::RigConfig{}}, halted{neuroservo::sim::RigConfig{}};
  neuroservo::sim::Drive push = neuroservo::sim::Drive::Zero();
  push[0] = 500;  // µm/s on object a's x
  for (Rig* r : {&moving, &halted})
    for (int i = 0; i < 5; ++i) r->step(push, 0.05);
  const double before = halted.pose(0).position_um.x();
  halted.halt();
  halted.step(neuroservo::sim::Drive::Zero(), 0.05);
  moving.step(neuroservo::sim::Drive::Zero(), 0.05);
  EXPECT_EQ(halted.pose(0).position_um.x(), before);        // a safe stop: nothing moves
  EXPECT_GT(moving.pose(0).position_um.x(), before + 1.0);  // a zero drive alone: it coasts
}

}  // namespace
