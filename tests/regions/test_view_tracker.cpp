/// ViewTracker (regions/view_tracker.hpp), V1's tracking rule: the views' height agreement, the
/// innovation gate, and where a view is not accepted, its track's estimate at the other view's
/// height.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <stdexcept>

#include <Eigen/Core>

#include <neuroservo/regions/view_tracker.hpp>

namespace {

using neuroservo::regions::Calibration;
using neuroservo::regions::ViewTracker;
namespace task = neuroservo::task;

/// Two orthographic horizontal cameras at 0.05 px/µm (camera 1 sees x, −z; camera 2 y, −z),
/// principal rows 250 and 260: an object at height z has v = v0_c − 0.05 z in both.
Calibration calibration() {
  Calibration c;
  const double k = 0.05;
  c.J_u << k, 0, 0, 0, 0, -k, 0, k, 0, 0, 0, -k;
  c.v0_px = {250.0, 260.0};
  return c;
}

/// The views of objects a and b at heights za, zb (µm), a at u = ua in both cameras.
std::array<Eigen::Vector3d, 4> seen(double ua, double za, double zb) {
  const Calibration c = calibration();
  auto v = [&](int cam, double z) { return c.v0_px[cam] - 0.05 * z; };
  return {Eigen::Vector3d(ua, v(0, za), 0.1), Eigen::Vector3d(ua, v(1, za), 0.1),
          Eigen::Vector3d(300, v(0, zb), 3.0), Eigen::Vector3d(310, v(1, zb), 3.0)};
}

ViewTracker::Params agreeing(double px) {
  ViewTracker::Params p;
  p.view_agreement_px = px;
  return p;
}

TEST(ViewTracker, AViewWhoseHeightDisagreesIsNotAcceptedAndSitsAtTheOtherViewsHeight) {
  ViewTracker t(calibration(), agreeing(4.0));
  task::ViewFlags valid{true, true, true, true};
  t.published(t.track(seen(100, 0, 500), valid));
  ASSERT_EQ(valid, (task::ViewFlags{true, true, true, true}));
  // Next frame: camera 1 reads a 12 px low (misread), camera 2 agrees with the track.
  std::array<Eigen::Vector3d, 4> m = seen(102, 0, 500);
  m[0][1] += 12.0;
  valid = {true, true, true, true};
  task::StateX x = t.track(m, valid);
  EXPECT_FALSE(valid[0]);  // farther from its track: the misread one
  EXPECT_TRUE(valid[1]);
  EXPECT_TRUE(valid[2] && valid[3]);
  EXPECT_EQ(x.u(0, 0), 100.0);  // held: camera 2 saw no motion it shares with camera 1
  ASSERT_TRUE(t.height_from_other_view(x, valid, 0, 0));
  EXPECT_DOUBLE_EQ(x.v(0, 0), 250.0);  // camera 2's height, in camera 1
  EXPECT_FALSE(t.height_from_other_view(x, valid, 0, 1));  // accepted: left as measured
  // Within the agreement: accepted.
  m = seen(104, 0, 500);
  m[0][1] += 3.0;
  valid = {true, true, true, true};
  t.track(m, valid);
  EXPECT_TRUE(valid[0] && valid[1]);
}

TEST(ViewTracker, WithoutTracksADisagreeingPairIsNeitherAcceptedNorGuessed) {
  ViewTracker t(calibration(), agreeing(4.0));
  std::array<Eigen::Vector3d, 4> m = seen(100, 0, 500);
  m[1][1] -= 20.0;
  task::ViewFlags valid{true, true, true, true};
  const task::StateX x = t.track(m, valid);
  EXPECT_FALSE(valid[0]);
  EXPECT_FALSE(valid[1]);
  EXPECT_TRUE(std::isnan(x.u(0, 0)));  // never accepted: unknown
  EXPECT_TRUE(valid[2] && valid[3]);
  EXPECT_EQ(x.u(1, 1), 310.0);
  // Agreement off: the same pair is accepted.
  ViewTracker off(calibration(), agreeing(0.0));
  valid = {true, true, true, true};
  off.track(m, valid);
  EXPECT_TRUE(valid[0] && valid[1]);
}

// A view's first answer (no track yet) while its other view is unreliable but tracked must
// agree with that track's height: a network's confident misread at an episode's start would
// otherwise be taken, and the tracked view's height then set from it.
TEST(ViewTracker, ANewViewMustAgreeWithItsOtherViewsTrackWhileThatOneIsUnreliable) {
  ViewTracker t(calibration(), agreeing(4.0));
  task::ViewFlags valid{true, true, false, true};  // b's camera-1 view not seen yet
  t.published(t.track(seen(100, 0, 500), valid));
  ASSERT_TRUE(valid[3]);
  // Now camera 1 answers for b, 120 px high, and camera 2's view of b is unreliable.
  std::array<Eigen::Vector3d, 4> m = seen(100, 0, 500);
  m[2][1] -= 120.0;
  valid = {true, true, true, false};
  task::StateX x = t.track(m, valid);
  EXPECT_FALSE(valid[2]);
  EXPECT_TRUE(std::isnan(x.u(1, 0)));  // still never accepted: unknown
  EXPECT_EQ(x.v(1, 1), 260.0 - 0.05 * 500);  // b's camera-2 track kept its height
  // The same first answer at b's height is taken.
  m = seen(100, 0, 500);
  valid = {true, true, true, false};
  t.track(m, valid);
  EXPECT_TRUE(valid[2]);
}

TEST(ViewTracker, AJumpBeyondTheGateIsRejectedUntilTheGateHasGrownToIt) {
  ViewTracker::Params p;
  p.gate_px = 15.0;
  p.gate_growth_px = 3.0;
  ViewTracker t(calibration(), p);
  task::ViewFlags valid{true, true, true, true};
  t.published(t.track(seen(100, 0, 500), valid));
  // b's camera-1 view jumps 40 px (another body's end taken for its end face): rejected while
  // 15 + 3·age < 40, i.e. for 8 steps, then taken.
  int rejected = 0;
  for (int step = 0; step < 12; ++step) {
    std::array<Eigen::Vector3d, 4> m = seen(100, 0, 500);
    m[2][0] += 40.0;
    valid = {true, true, true, true};
    t.published(t.track(m, valid));
    if (!valid[2]) ++rejected;
    else break;
  }
  EXPECT_EQ(rejected, 8);  // ages 1..8: gates 18 .. 39 px; taken at age 9 (42 px >= 40)
}

TEST(ViewTracker, BadParametersAreRefusedNamingTheKey) {
  ViewTracker::Params p;
  p.view_agreement_px = -1.0;
  try {
    ViewTracker t(calibration(), p);
    FAIL() << "accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("view_agreement_px"), std::string::npos) << e.what();
  }
  p = {};
  p.hidden_motion = "teleport";
  EXPECT_THROW(ViewTracker(calibration(), p), std::invalid_argument);
}

}  // namespace
