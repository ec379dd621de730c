#pragma once
/// @file visual_cortex_fovea.hpp
/// V1's foveal stage: a second, small spiking CNN that looks at one view's end face through a
/// P × P crop of the frame at its full (downscale) resolution, centred on the global stage's
/// estimate, and answers where in the crop the end face is and its axis angle.
/// Why: the global stage (visual_cortex_snn.hpp) sees each frame binned 4 × 4, so a binned pixel
/// is 16 full-resolution px and its position error was ≈ 50 px (docs/snn.md, "V1"); a crop at
/// bin 1 puts the input's resolution where the end face is, at a quarter of the global input's
/// size. One network serves all four views: object a's crops are mirrored left–right, so in
/// every crop the wanted body runs from the end face towards +u (a's axis points near ±π, b's
/// near 0), and the other object's body, when it is in the crop, runs the other way.
/// What is network and what is rule:
///  - network: the end face's offset from the crop's centre (du, dv, px of the frame), its axis
///    angle (rad, in the mirrored crop's frame); the radius stays the global stage's (its error
///    there is 0.013 px already);
///  - rule: the crop (centred on the rounded estimate, mirrored for a, 0 outside the frame), the
///    binarisation (V1Coding's rule at bin 1 with the same 32-px background field), and the
///    mapping back (u = centre + s·du, s = −1 for a; α_a = π − α).
#include <array>
#include <string>
#include <string_view>
#include <vector>

#include <neuroservo/snn/description.hpp>

namespace neuroservo::regions {

struct V1FoveaCoding {
  /// Outputs, any order: offset of the end-face centre from the crop's centre (px of the frame,
  /// +u to the body's side in the mirrored crop) and axis angle (rad, mirrored crop).
  static constexpr std::array<std::string_view, 3> kOutputs{"du", "dv", "alpha"};
  /// The background field of the binarisation in px of the frame (each side of a block): the
  /// global stage's 8 binned px at bin 4, so both stages see the same silhouettes.
  static constexpr int kBackgroundPx = 32;

  /// Where a crop sits: its centre (px of the frame; the crop spans [c − S/2, c + S/2 − 1]
  /// around the integer c, S = P · bin, so its mirror axis is at c − ½), whether it is mirrored,
  /// and its binning: a crop pixel is bin × bin px of the frame, 1 where at least half of them
  /// are (a wide stage, bin 2, reaches twice as far at the same input size).
  struct Crop {
    int cu = 0, cv = 0;
    bool mirrored = false;
    int size = 0;  ///< P, crop pixels each way
    int bin = 1;
    double mid_u() const { return cu - 0.5; }
    double mid_v() const { return cv - 0.5; }
  };
  /// View v (0..3: a1, a2, b1, b2, the order of VisualState::valid) is mirrored for object a.
  static bool mirrored(int view) { return view < 2; }
  /// The crop around an estimate (u, v) of view `view`'s end face (non-finite: the frame centre).
  static Crop crop_at(const snn::NetworkDesc& d, int view, double u, double v, int rows, int cols,
                      int bin = 1);

  /// One frame (row-major uint8, rows × cols) → its binary image at bin 1 (1 = object).
  static snn::BinaryImage binarise(const std::uint8_t* frame, int rows, int cols);
  /// The input raster of a crop of a binary frame (one column, [1, P, P], 0 outside the frame;
  /// a binned pixel is 1 where at least half of its frame px inside the frame are).
  static snn::Raster input(const snn::BinaryImage& binary, const Crop& c);

  /// Targets in `d`'s output order for a view whose end face is at (u, v) with axis angle α
  /// (rad, the image's), seen through crop c.
  static std::vector<double> targets(const snn::NetworkDesc& d, const Crop& c, double u, double v,
                                     double alpha);
  struct View {
    double u = 0, v = 0, alpha = 0;  ///< px of the frame, rad (wrapped to (−π, π])
  };
  /// Whether view `view`'s end face is covered by the other object, from the truth (for eval
  /// perception's validity figures, docs/snn.md): its centre lies within the other object's
  /// projected radius of that object's projected axis segment (from its end face along its α, of
  /// length `other_length_px`, an upper bound of the projected length). x: the 12 values of the
  /// state (SPEC §1), radius_px: the 4 views'.
  static bool end_face_covered(const double* x, const double* radius_px, int view,
                               double other_length_px);
  /// Decoded outputs of crop c → the view's end face in the frame.
  static View decode(const snn::NetworkDesc& d, const Crop& c, const std::vector<double>& outputs);
  /// Throws std::runtime_error (naming `where`) unless `d` is a v1_fovea network with a square
  /// image input [1, P, P] (P even) and exactly the outputs kOutputs.
  static void check(const snn::NetworkDesc& d, const std::string& where);
};

/// V1's axis stage: a small spiking CNN that looks at a view's body, not its end face, through a
/// P × P crop centred on a point of the estimated axis (the foveal stages' end face plus D along
/// their α), and answers how far above or below the crop's centre the true axis crosses the
/// crop's middle column.
/// Why: the foveal stages find α from the body they see in a 96 px crop, about 48 px of it, so a
/// px of edge error is 0.02 rad; their α std was 0.025 rad against the teacher's 7·10⁻⁵, and VH's
/// eqs. 9–10 turn 0.02–0.07 rad into hundreds of µm of r (docs/snn.md, "The closed loop with V1
/// on its SNNs"). Two points of the axis 100 px apart found to a fraction of a px fix α to a few
/// mrad, independently of the end face (which may be hidden).
/// What is network and what is rule:
///  - network: the axis's vertical offset at the crop's middle column (px of the frame);
///  - rule: the crops (V1FoveaCoding's, mirrored for a), their centres along the estimate, the
///    angle through the points found, and the gate that keeps the foveal α when the two disagree
///    by more than VisualCortexSnn::Params::axis_gate_rad (another object across the crop).
struct V1AxisCoding {
  static constexpr std::array<std::string_view, 1> kOutputs{"dv"};
  /// The axis's offset from a crop's centre, vertically at its middle column (px; the crop's
  /// mirroring leaves it unchanged), for a view whose end face is at (u, v) with axis angle α;
  /// NaN for an axis within 0.2 rad of vertical (the training sets' lie within 0.5 rad of
  /// horizontal).
  static double offset(const V1FoveaCoding::Crop& c, double u, double v, double alpha);
  static std::vector<double> targets(const snn::NetworkDesc& d, const V1FoveaCoding::Crop& c,
                                     double u, double v, double alpha);
  /// Decoded outputs → the point of the axis on the crop's middle column (u, v px of the frame).
  static std::array<double, 2> decode(const snn::NetworkDesc& d, const V1FoveaCoding::Crop& c,
                                      const std::vector<double>& outputs);
  /// Whether an axis point (u, v) found in a binary frame lies on a body: the frame is 1 at it
  /// and at half a radius either side of it across the axis α (a body band is R/|cos α| ≥ R
  /// tall at its axis). A rule, not the network: crops off every body still get an answer.
  static bool on_body(const snn::BinaryImage& binary, double u, double v, double alpha,
                      double radius_px);
  /// How far (px) the body reaches from its end face (u, v) along α: the first point, in 1 px
  /// steps from half a radius on, after which on_body fails for 3 px in a row (the holder's rod
  /// beyond the body is thinner than a radius), at most `max_px`. The axis points stay within
  /// it, and a body much shorter than any pose gives says α is far off.
  static double body_length(const snn::BinaryImage& binary, double u, double v, double alpha,
                            double radius_px, double max_px);
  /// Throws std::runtime_error (naming `where`) unless `d` is a v1_axis network with a square
  /// image input [1, P, P] (P even) and exactly the outputs kOutputs.
  static void check(const snn::NetworkDesc& d, const std::string& where);
};

}  // namespace neuroservo::regions
