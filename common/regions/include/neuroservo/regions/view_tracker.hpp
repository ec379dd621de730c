#pragma once
/// @file view_tracker.hpp
/// V1's tracking rule, shared by its backends (VisualCortexTeacher, VisualCortexSnn): a stateless
/// extractor or network answers each frame pair on its own, so a view it misreads or cannot see
/// would reach VH as whatever it answered. Per view (object o, camera c) the tracker keeps the last
/// accepted measurement (u, v, α) and
///  - views agree: both views of one object see its height z (the v rows of J_u both hold z), so
///    where they differ by more than view_agreement_px one of them is wrong: the one farther from
///    its track's prediction (both, without tracks) is not accepted; a new view (no track yet)
///    whose other view is unreliable but tracked must agree with that track's height;
///  - innovation gate: a measurement farther than gate_px + gate_growth_px · (steps unseen) from
///    its track's prediction is taken as a misidentification (an end face confused with the other
///    silhouette) and not accepted;
///  - a view not accepted is estimated: moved as the other camera saw the object move
///    (hidden_motion "other_view") or at its last image velocity ("velocity"), and its v from the
///    other view's height where that one is accepted.
/// Rule, not network: it is memory across frames and the camera geometry, which the per-frame
/// networks do not carry.
#include <Eigen/Core>
#include <array>
#include <optional>
#include <string>
#include <vector>

#include <neuroservo/io/param.hpp>
#include <neuroservo/regions/calibration.hpp>
#include <neuroservo/task/vectors.hpp>

namespace neuroservo::regions {

class ViewTracker {
 public:
  struct Params {
    /// The allowed values of hidden_motion (the check, the config readers and eval's option).
    inline static const std::vector<std::string> kHiddenMotionValues{"other_view", "velocity"};
    /// How a view not accepted moves:
    ///  - "other_view": with the motion the other camera sees. The view's last measurement plus
    ///    J_c·J_oc⁺ times the other view's (u, v) change since then (the least 3-D motion that
    ///    camera saw; motion along its view axis is unobservable and taken as none), α held. A
    ///    closed loop moves a hidden object only where the other camera sees it (pfc_plan's
    ///    blind_policy "observed"), so this is the motion that happens; without the other view,
    ///    the last estimate is held.
    ///  - "velocity": extrapolated at the last measured image velocity (smoothed) for at most
    ///    max_extrapolation_steps, then held. Right for an object that keeps moving unwatched;
    ///    wrong by that velocity times the steps for one the controller has stopped.
    std::string hidden_motion = "other_view";
    /// Steps a view is extrapolated at its last image velocity before it is held (hidden_motion
    /// "velocity"), in [0, 1000].
    int max_extrapolation_steps = 20;
    /// Innovation gate [px]; gate_px = 0 switches it off.
    double gate_px = 15.0;
    double gate_growth_px = 3.0;  ///< the gate's growth per unseen step [px]
    /// Largest height disagreement of one object's two views, in camera 1's px (0: not checked).
    double view_agreement_px = 0.0;
    /// The ranges, declared once (the backends' tables and config files take them from here).
    static const io::Table<Params>& table();
  };

  /// The calibration gives the cameras' transfer (J_c·J_oc⁺) and the heights' scale (v0, px/µm).
  /// Throws std::invalid_argument naming the field for bad parameters.
  ViewTracker(const Calibration& calibration, const Params& params);
  void set_params(const Params& params);
  const Params& params() const { return params_; }
  /// Forget every track (a new episode).
  void reset();

  /// One step. `meas` (u, v, α) per view (task::view order); `valid` in: which are reliable
  /// measurements, out: which were accepted. Returns x: accepted views as measured, the others
  /// estimated from their track (NaN for a view never accepted).
  task::StateX track(const std::array<Eigen::Vector3d, 4>& meas, task::ViewFlags& valid);
  /// Where view (o, c) is not accepted and the other view of o is: its v from that view's height.
  /// Returns whether it set v.
  bool height_from_other_view(task::StateX& x, const task::ViewFlags& valid, int o, int c) const;
  /// The step's published x (after the backend's own placement of unaccepted views): what an
  /// unaccepted view holds next.
  void published(const task::StateX& x);

 private:
  struct Track {  // per object and camera: last two accepted measurements (u, v, α)
    std::optional<Eigen::Vector3d> last, velocity;
    std::optional<Eigen::Vector2d> other_at_last;  // the other view's (u, v) when `last` was taken
    std::optional<Eigen::Vector3d> published;      // the last value published (measured or estimated)
    int age = 0;  // steps since `last`
  };
  std::optional<Eigen::Vector3d> moved_with_other_view(int idx, bool other_seen,
                                                       const std::array<Eigen::Vector3d, 4>& meas) const;
  /// Where view idx is expected now (none without a track).
  std::optional<Eigen::Vector3d> prediction(int idx, const std::array<Eigen::Vector3d, 4>& meas,
                                            const task::ViewFlags& reliable) const;

  Calibration cal_;
  Params params_;
  std::array<Track, 4> tracks_;
  std::array<Eigen::Matrix2d, 2> transfer_;  // camera c's (u, v) change per other-view change
};

}  // namespace neuroservo::regions
