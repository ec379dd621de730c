#pragma once
/// @file render.hpp
/// Backlit-microscope frames of the simulated rig.
///
/// Model. Intensity = background(u, v) · Π_objects transmission(u, v) + Gaussian noise, rounded
/// and saturated to 8 bits. The background is a smooth bright field (quadratic vignetting and a
/// linear gradient). Each object is an opaque silhouette (body_transmission) whose visible end
/// faces can take their own grey (end_face_transmission). The silhouette of a finite cylinder is
/// the convex hull of its two projected end discs (ellipses); a semi-infinite one is extended until
/// it leaves the image. Defocus: the silhouette's opacity is blurred with a Gaussian whose σ follows
/// the depth of the body along its axis (Camera::defocus_sigma_px, plus the in-focus PSF in
/// quadrature): opacity is blurred at up to max_blur_levels σ levels spanning the body's depth
/// range and each pixel interpolates between the two levels that bracket the σ of the body point
/// it projects onto (a blur stack; seamless, unlike per-slice blurs). σ is capped at 48 px.
///
/// Holders (SPEC §1: each object is held at one end, by default its far end p + L·d). A real rig
/// sees the manipulator's holder in both views, and it is what tells a cylinder's free end from
/// its held end (the silhouette of a bare cylinder looks the same from both ends). Each finite
/// object gets a holder: a coaxial opaque rod of radius radius_rel · R from the held end outwards,
/// drawn like a body (same transmission and depth-dependent blur) until it leaves the image. It
/// sits behind the held end, so it never hides a free end face of its own object; it can pass in
/// front of or behind the other object like any body.
///
/// Anti-aliasing. OpenCV 4.6's anti-aliased fillPoly inflates shapes by ~0.7 px a side, and its
/// plain fill rounds span ends to the nearest sample (a +½-sample dilation, measured here). So the
/// silhouette is sampled exactly — a sample is set iff its centre lies inside the convex polygon —
/// at `supersample`× resolution, with per-row spans from the polygon's half-planes (hand-written
/// for that exactness), and reduced with cv::resize(INTER_AREA). Only 16×16-pixel tiles that cross
/// an edge are supersampled; tiles wholly inside or outside are set directly, and only the objects'
/// bounding boxes (plus the blur margin) are processed, so a full-resolution frame costs little
/// more than the background copy and the noise.
#include <opencv2/core.hpp>

#include <cstdint>
#include <vector>

#include "neuroservo/sim/rig.hpp"

namespace neuroservo::sim {

/// Renders frames with cached backgrounds. Not thread-safe: one Renderer per thread.
class Renderer {
 public:
  explicit Renderer(const RenderConfig& cfg = {});
  const RenderConfig& config() const { return cfg_; }

  /// The objects' holders (see file comment). Default: drawn, radius 0.5 R.
  struct Holders {
    bool draw = true;
    double radius_rel = 0.5;  ///< holder radius / object radius, in (0, 1]
  };
  /// Throws std::invalid_argument for radius_rel outside (0, 1].
  void set_holders(const Holders& h);
  const Holders& holders() const { return holders_; }

  /// Frame of camera `camera` (0 = camera "1", 1 = camera "2"), CV_8UC1 of the camera's size.
  /// The noise is drawn from std::mt19937_64 seeded with (seed, camera): the same rig state, seed
  /// and camera give the same frame on every run.
  cv::Mat render(const Rig& rig, int camera, std::uint64_t seed);
  /// Same, into `out` (reallocated only when its size or type differs: no fresh pages per frame).
  void render(const Rig& rig, int camera, std::uint64_t seed, cv::Mat& out);

  /// Noise-free background in DN (CV_32FC1) for an image of size w×h.
  cv::Mat background(int width, int height) const;

 private:
  /// Per image size: the background and a float work frame that differs from it only inside
  /// `dirty` (the object boxes of the last frame), restored at the start of the next.
  struct Frame {
    int width = 0, height = 0;
    cv::Mat bg, work;
    std::vector<cv::Rect> dirty;
  };
  Frame& frame_for(int width, int height);

  RenderConfig cfg_;
  Holders holders_;
  std::vector<Frame> cache_;
  cv::Mat A_buf_, O_buf_, T_buf_, tmp_;  // reused work buffers (float)
  std::vector<cv::Mat> B_buf_;  // one per blur level
};

/// Convenience: renders with rig.config().render, through a per-thread cached Renderer.
cv::Mat render(const Rig& rig, int camera, std::uint64_t seed);

}  // namespace neuroservo::sim
