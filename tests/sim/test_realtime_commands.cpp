// The real-time rig's staleness bound (sim::RealtimeCommands): a drive computed for step j is
// applied at step k only while k - j <= max_command_age; a refused or aged-out drive halts the
// stages (they do not coast), and a safe stop of any age halts as before.
#include <gtest/gtest.h>

#include "neuroservo/io/config.hpp"
#include "neuroservo/sim/realtime_commands.hpp"
#include "neuroservo/sim/rig.hpp"
#include "neuroservo/sim/rig_service.hpp"

namespace neuroservo::sim {
namespace {

Drive push_a(double rate) {
  Drive d = Drive::Zero();
  d[0] = rate;
  return d;
}

TEST(RealtimeCommands, CommandsOfTheCurrentAndRecentStepsAreApplied) {
  RealtimeCommands in(2);
  for (std::uint64_t j : {10u, 9u, 8u}) {  // ages 0, 1, 2 (the bound) at step 10
    EXPECT_EQ(in.take(10, {j, false, push_a(100.0 + j)}), RealtimeCommands::Taken::Drive) << j;
    const auto a = in.apply(10);
    EXPECT_FALSE(a.halt) << j;
    EXPECT_EQ(a.tau[0], 100.0 + j) << j;
  }
  EXPECT_EQ(in.refused(), 0u);
  EXPECT_EQ(in.ages()[0], 1u);
  EXPECT_EQ(in.ages()[1], 1u);
  EXPECT_EQ(in.ages()[2], 1u);
}

TEST(RealtimeCommands, ACommandOlderThanTheBoundIsRefusedAndHaltsTheStages) {
  RealtimeCommands in(2);
  ASSERT_EQ(in.take(5, {5, false, push_a(300)}), RealtimeCommands::Taken::Drive);
  ASSERT_EQ(in.apply(5).tau[0], 300.0);
  // At step 10 a command computed for step 7 lands: 3 periods old.
  EXPECT_EQ(in.take(10, {7, false, push_a(500)}), RealtimeCommands::Taken::Refused);
  EXPECT_EQ(in.refused(), 1u);
  const auto a = in.apply(10);
  EXPECT_TRUE(a.halt);
  EXPECT_TRUE(a.tau.isZero()) << "neither the stale drive nor the last one is applied";
  const auto b = in.apply(11);
  EXPECT_FALSE(b.halt) << "one halt; the zero drive stays";
  EXPECT_TRUE(b.tau.isZero());
  // A fresh command drives again.
  EXPECT_EQ(in.take(12, {11, false, push_a(200)}), RealtimeCommands::Taken::Drive);
  EXPECT_EQ(in.apply(12).tau[0], 200.0);
  EXPECT_EQ(in.ages()[RealtimeCommands::kAges - 1], 0u);
  EXPECT_EQ(in.ages()[3], 1u);
}

TEST(RealtimeCommands, BoundZeroTakesOnlyTheCurrentStepsCommand) {
  RealtimeCommands in(0);
  EXPECT_EQ(in.take(4, {4, false, push_a(1)}), RealtimeCommands::Taken::Drive);
  EXPECT_EQ(in.take(4, {3, false, push_a(1)}), RealtimeCommands::Taken::Refused);
}

TEST(RealtimeCommands, AHeldDriveIsDroppedWhenItGrowsOlderThanTheBound) {
  RealtimeCommands in(2);
  ASSERT_EQ(in.take(5, {5, false, push_a(300)}), RealtimeCommands::Taken::Drive);
  for (std::uint64_t k = 5; k <= 7; ++k) {  // no newer command: held while k - 5 <= 2
    const auto a = in.apply(k);
    EXPECT_EQ(a.tau[0], 300.0) << k;
    EXPECT_FALSE(a.halt) << k;
  }
  const auto a = in.apply(8);
  EXPECT_TRUE(a.halt);
  EXPECT_TRUE(a.tau.isZero());
  EXPECT_EQ(in.aged_out(), 1u);
  EXPECT_EQ(in.refused(), 0u);
  in.apply(9);
  EXPECT_EQ(in.aged_out(), 1u) << "counted once, not every halted step";
}

TEST(RealtimeCommands, ASafeStopOfAnyAgeHalts) {
  RealtimeCommands in(2);
  ASSERT_EQ(in.take(50, {50, false, push_a(300)}), RealtimeCommands::Taken::Drive);
  EXPECT_EQ(in.take(50, {1, true, Drive::Zero()}), RealtimeCommands::Taken::SafeStop);
  const auto a = in.apply(50);
  EXPECT_TRUE(a.halt);
  EXPECT_TRUE(a.tau.isZero());
  EXPECT_EQ(in.safe_stops(), 1u);
  EXPECT_EQ(in.refused(), 0u);
}

TEST(RealtimeCommands, ANonFiniteDriveIsTakenAsZero) {
  RealtimeCommands in(2);
  Drive bad = push_a(1);
  bad[3] = std::nan("");
  EXPECT_EQ(in.take(1, {1, false, bad}), RealtimeCommands::Taken::Drive);
  EXPECT_TRUE(in.apply(1).tau.isZero());
}

TEST(RealtimeCommands, TheWatchdogStopAndANewEpisodeZeroTheDrive) {
  RealtimeCommands in(100);
  in.take(1, {1, false, push_a(5)});
  EXPECT_TRUE(in.stop()) << "a drive was being applied";
  EXPECT_TRUE(in.apply(2).halt);
  EXPECT_FALSE(in.stop());
  in.take(3, {3, false, push_a(5)});
  in.restart(10);
  const auto a = in.apply(10);
  EXPECT_TRUE(a.tau.isZero());
  EXPECT_FALSE(a.halt);
}

// With the rig: a refused command stops a moving stage where it is (it does not coast on under
// the zero drive, and the stale drive is not applied).
TEST(RealtimeCommands, ARigFedAStaleCommandHaltsAndStaysPut) {
  constexpr double kDt = 0.05;
  Rig rig(RigConfig{});
  RealtimeCommands in(2);
  std::uint64_t k = 0;
  auto step = [&] {
    const auto a = in.apply(k);
    if (a.halt) rig.halt();
    rig.step(a.tau, kDt);
    ++k;
  };
  for (; k < 10;) {
    in.take(k, {k, false, push_a(300)});
    step();
  }
  const double moving_from = rig.pose(0).position_um[0];
  step();  // held drive (age 1): still moving
  EXPECT_GT(rig.pose(0).position_um[0], moving_from + 1.0);
  ASSERT_EQ(in.take(k, {k - 3, false, push_a(-2000)}), RealtimeCommands::Taken::Refused);
  step();
  const double stopped_at = rig.pose(0).position_um[0];
  for (int i = 0; i < 5; ++i) step();
  EXPECT_EQ(rig.pose(0).position_um[0], stopped_at) << "coasted or moved after the refusal";
  EXPECT_EQ(in.refused(), 1u);
}

TEST(RealtimeCommands, TheBoundIsACheckedConfigKey) {
  auto read = [](const std::string& yaml) {
    auto c = io::ConfigReader::from_string(yaml, "rig.yaml");
    return load_rig_service_config(c);
  };
  EXPECT_EQ(read("mode: realtime\n").max_command_age, 2u) << "the default";
  EXPECT_EQ(read("mode: realtime\nmax_command_age: 5\n").max_command_age, 5u);
  for (const char* bad : {"max_command_age: -1\n", "max_command_age: 2.5\n",
                          "max_command_age: 1001\n", "max_command_age: soon\n"}) {
    try {
      read(bad);
      ADD_FAILURE() << "accepted " << bad;
    } catch (const io::ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find("max_command_age"), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace neuroservo::sim
