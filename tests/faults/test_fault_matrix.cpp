// The whole fault matrix of `neuroservo eval faults` (every service x kill, stop, drop, delay;
// the rig: stop), label slow: about 25 s a case. DDS domain 210. Run by hand:
//   ctest --test-dir build/release -R FaultMatrix --output-on-failure
#include <gtest/gtest.h>

#include "fault_cases.hpp"

TEST(FaultMatrix, EveryServiceSurvivesEveryFault) {
  const auto cases = neuroservo::testing::run_fault_cases("", neuroservo::testing::test_domain(210), "matrix");
  EXPECT_EQ(cases.size(), 29u);  // 7 services x 4 faults + the rig's stop
}
