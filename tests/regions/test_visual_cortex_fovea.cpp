// V1's foveal stage coding (regions/visual_cortex_fovea.hpp): object a's crops are mirrored so
// that the body runs towards +u in every crop; targets and decode are inverse; a crop beyond the
// frame reads 0; descriptions of another module or shape are refused naming what is wrong.
#include <gtest/gtest.h>

#include <cmath>

#include <neuroservo/regions/visual_cortex_fovea.hpp>

using namespace neuroservo;
using regions::V1FoveaCoding;

namespace {

snn::NetworkDesc tiny(int P = 16) {
  return snn::parse_description(nlohmann::json::parse(R"({
    "name": "fovea_tiny", "module": "v1_fovea", "preset": "custom", "T": 2,
    "input": {"shape": [1, )" + std::to_string(P) + ", " + std::to_string(P) + R"(]},
    "layers": [{"name": "out", "type": "dense", "size": 12, "from": "input"}],
    "output": {"layer": "out", "coding": [
      {"name": "dv", "lo": -8, "hi": 8, "neurons": 4},
      {"name": "du", "lo": -8, "hi": 8, "neurons": 4},
      {"name": "alpha", "lo": -0.7, "hi": 0.7, "neurons": 4}]}})"));
}

/// A binary frame with a horizontal bar of rows [v0, v0 + 3) from column u0 to u1 (inclusive).
snn::BinaryImage bar(int rows, int cols, int v0, int u0, int u1) {
  snn::BinaryImage b = snn::BinaryImage::Zero(rows, cols);
  for (int y = v0; y < v0 + 3; ++y)
    for (int x = u0; x <= u1; ++x) b(y, x) = 1;
  return b;
}

/// Crop columns (0..P-1) holding a 1 in any row.
std::vector<int> lit_columns(const snn::Raster& r, int P) {
  std::vector<int> cols;
  for (int j = 0; j < P; ++j)
    for (int i = 0; i < P; ++i)
      if (r(long(i) * P + j, 0) != 0) {
        cols.push_back(j);
        break;
      }
  return cols;
}

}  // namespace

// Object a's body runs from its end face towards −u (α ≈ π): mirrored, it lies at +u of the
// crop's centre, as b's body (towards +u, α ≈ 0) does unmirrored. One network then sees one kind
// of view.
TEST(V1Fovea, ObjectAsCropIsMirroredSoItsBodyRunsTowardsPlusU) {
  const snn::NetworkDesc d = tiny(16);
  // a's end face at u = 29, body to the left (columns 9..29); the crop at c = 30 mirrors about
  // u = 29.5, so column 29 lands where b's column 30 does unmirrored.
  const snn::BinaryImage a = bar(40, 60, 20, 9, 29);
  const V1FoveaCoding::Crop ca = V1FoveaCoding::crop_at(d, /*view a1*/ 0, 30, 21, 40, 60);
  ASSERT_TRUE(ca.mirrored);
  const std::vector<int> la = lit_columns(V1FoveaCoding::input(a, ca), 16);
  ASSERT_FALSE(la.empty());
  EXPECT_EQ(la.front(), 8);  // the end face just right of the centre, the body to its right
  EXPECT_EQ(la.back(), 15);
  // b's end face at u = 30, body to the right: unmirrored, the same picture.
  const snn::BinaryImage b = bar(40, 60, 20, 30, 50);
  const V1FoveaCoding::Crop cb = V1FoveaCoding::crop_at(d, /*view b1*/ 2, 30, 21, 40, 60);
  ASSERT_FALSE(cb.mirrored);
  EXPECT_EQ(lit_columns(V1FoveaCoding::input(b, cb), 16), la);
}

// decode(targets(x)) = x for both mirrorings, with a's angle near ±π coded near 0.
TEST(V1Fovea, TargetsAndDecodeAreInverseAndAsAngleIsCodedNearZero) {
  const snn::NetworkDesc d = tiny(16);
  for (int view = 0; view < 4; ++view) {
    const double u = 101.3, v = 57.8, alpha = view < 2 ? 3.05 : 0.21;
    const V1FoveaCoding::Crop c = V1FoveaCoding::crop_at(d, view, u + 3.4, v - 2.2, 200, 300);
    const std::vector<double> t = V1FoveaCoding::targets(d, c, u, v, alpha);
    ASSERT_EQ(t.size(), 3u);
    // Order of the description: dv, du, alpha.
    EXPECT_NEAR(t[0], 57.8 - 55.5, 1e-9);  // v − (c_v − ½), c_v = round(v − 2.2) = 56
    EXPECT_LT(std::abs(t[2]), 0.7) << "view " << view;  // inside the coded range
    const V1FoveaCoding::View w = V1FoveaCoding::decode(d, c, t);
    EXPECT_NEAR(w.u, u, 1e-9) << "view " << view;
    EXPECT_NEAR(w.v, v, 1e-9);
    EXPECT_NEAR(std::remainder(w.alpha - alpha, 2 * M_PI), 0.0, 1e-9);
  }
  // Mirrored: an end face right of the crop's centre is at −du.
  const V1FoveaCoding::Crop c = V1FoveaCoding::crop_at(d, 0, 100, 50, 200, 300);
  EXPECT_LT(V1FoveaCoding::targets(d, c, 104.0, 50, 3.1)[1], 0.0);
  EXPECT_GT(V1FoveaCoding::targets(d, V1FoveaCoding::crop_at(d, 2, 100, 50, 200, 300), 104.0, 50,
                                   0.1)[1],
            0.0);
}

// A crop centred beyond the frame (or on NaN) is put back on it; pixels outside read 0.
TEST(V1Fovea, ACropAtTheFramesEdgeReadsZeroOutside) {
  const snn::NetworkDesc d = tiny(16);
  snn::BinaryImage all = snn::BinaryImage::Ones(40, 60);
  const V1FoveaCoding::Crop c = V1FoveaCoding::crop_at(d, 2, -50, 1e9, 40, 60);
  EXPECT_EQ(c.cu, 0);
  EXPECT_EQ(c.cv, 39);
  const snn::Raster r = V1FoveaCoding::input(all, c);
  EXPECT_EQ(r.sum(), 8.0f * 9.0f);  // columns 0..7, rows 31..39 of the crop's 16 x 16
  const V1FoveaCoding::Crop n = V1FoveaCoding::crop_at(d, 2, NAN, NAN, 40, 60);
  EXPECT_EQ(n.cu, 30);
  EXPECT_EQ(n.cv, 20);
}

TEST(V1Fovea, ADescriptionOfAnotherModuleOrShapeIsRefused) {
  snn::NetworkDesc d = tiny(16);
  d.module = "v1";
  try {
    V1FoveaCoding::check(d, "f.yaml");
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("not 'v1_fovea'"), std::string::npos) << e.what();
  }
  d = tiny(16);
  d.input_shape = {1, 16, 18};
  EXPECT_THROW(V1FoveaCoding::check(d, "f.yaml"), std::runtime_error);
  d = tiny(16);
  d.output_coding.pop_back();
  try {
    V1FoveaCoding::check(d, "f.yaml");
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("lacks the output 'alpha'"), std::string::npos) << e.what();
  }
}

// The covered-view rule (eval perception's validity figures): a's end face is covered when its centre lies within b's projected radius of
// b's projected axis segment (from b's end face along α_b, of b's projected length), not beyond it.
TEST(V1Fovea, AnEndFaceInsideTheOtherBodysSilhouetteIsLabelledCovered) {
  // x: u, v of a1, a2, b1, b2 then α a1, a2, b1, b2. b's end face at (100, 50), body towards +u.
  double x[12] = {0, 0, 0, 0, 100, 50, 100, 50, M_PI, M_PI, 0.0, 0.0};
  const double radius[4] = {10, 10, 10, 10};
  x[0] = 150;  // a1's end face on b's body, 0 px off its axis
  x[1] = 50;
  EXPECT_TRUE(V1FoveaCoding::end_face_covered(x, radius, 0, 200));
  x[1] = 59;  // 9 px off the axis: inside b's radius of 10
  EXPECT_TRUE(V1FoveaCoding::end_face_covered(x, radius, 0, 200));
  x[1] = 61;  // beside the body
  EXPECT_FALSE(V1FoveaCoding::end_face_covered(x, radius, 0, 200));
  x[0] = 320;  // beyond b's far end (100 + 200) on its axis line
  x[1] = 50;
  EXPECT_FALSE(V1FoveaCoding::end_face_covered(x, radius, 0, 200));
  x[0] = 95;  // just before b's end face, within its radius: the tips touch
  EXPECT_TRUE(V1FoveaCoding::end_face_covered(x, radius, 0, 200));
  // The other camera's views are their own: a2 at (0, 0) is far from b2.
  EXPECT_FALSE(V1FoveaCoding::end_face_covered(x, radius, 1, 200));
  // A view without a feature is not labelled covered.
  x[4] = NAN;
  EXPECT_FALSE(V1FoveaCoding::end_face_covered(x, radius, 0, 200));
}

// V1's axis stage coding (V1AxisCoding): the target is the axis's vertical offset at the crop's
// middle column, the same for a mirrored crop; decode gives back a point of the axis; an axis
// near vertical has no target; descriptions of another module or outputs are refused.
namespace {

snn::NetworkDesc tiny_axis(const std::string& module = "v1_axis", const std::string& out = "dv") {
  return snn::parse_description(nlohmann::json::parse(R"({
    "name": "axis_tiny", "module": ")" + module + R"(", "preset": "custom", "T": 2,
    "input": {"shape": [1, 16, 16]},
    "layers": [{"name": "out", "type": "dense", "size": 4, "from": "input"}],
    "output": {"layer": "out", "coding": [{"name": ")" + out + R"(", "lo": -8, "hi": 8, "neurons": 4}]}})"));
}

}  // namespace

TEST(V1Axis, TheOffsetIsTheAxisHeightAtTheCropsMiddleColumnAndDecodeLandsOnTheAxis) {
  const snn::NetworkDesc d = tiny_axis();
  regions::V1AxisCoding::check(d, "tiny");
  // An end face at (100, 50), its axis at 0.1 rad: v = 50 + (u - 100) tan 0.1.
  const double u = 100, v = 50, alpha = 0.1;
  for (const int view : {0, 2}) {  // mirrored (a) or not (b): the same offset
    const V1FoveaCoding::Crop c = V1FoveaCoding::crop_at(d, view, 140, 52, 200, 300);
    EXPECT_EQ(c.mirrored, view == 0);
    const double dv = regions::V1AxisCoding::offset(c, u, v, alpha);
    EXPECT_NEAR(dv, 50 + (139.5 - 100) * std::tan(0.1) - 51.5, 1e-12);
    const auto t = regions::V1AxisCoding::targets(d, c, u, v, alpha);
    ASSERT_EQ(t.size(), 1u);
    const auto q = regions::V1AxisCoding::decode(d, c, t);
    // The decoded point lies on the axis line through (u, v) along alpha.
    EXPECT_NEAR((q[1] - v) * std::cos(alpha) - (q[0] - u) * std::sin(alpha), 0.0, 1e-12);
  }
  // a's axis points near π: the same line read from the other side gives the same offset.
  const V1FoveaCoding::Crop c = V1FoveaCoding::crop_at(d, 0, 60, 45, 200, 300);
  EXPECT_NEAR(regions::V1AxisCoding::offset(c, u, v, M_PI + alpha),
              regions::V1AxisCoding::offset(c, u, v, alpha), 1e-9);
  // Within 0.2 rad of vertical: no target (the range's centre instead).
  EXPECT_TRUE(std::isnan(regions::V1AxisCoding::offset(c, u, v, M_PI / 2 - 0.1)));
  EXPECT_EQ(regions::V1AxisCoding::targets(d, c, u, v, M_PI / 2 - 0.1)[0], 0.0);
}

TEST(V1Axis, ADescriptionOfAnotherModuleOrOutputIsRefused) {
  auto what = [](const snn::NetworkDesc& d) {
    try {
      regions::V1AxisCoding::check(d, "a.yaml");
    } catch (const std::runtime_error& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_EQ(what(tiny_axis("v1_fovea")), "a.yaml: describes module 'v1_fovea', not 'v1_axis'");
  EXPECT_NE(what(tiny_axis("v1_axis", "du")).find("du"), std::string::npos);
  // And a foveal description is not an axis one, nor the other way round.
  EXPECT_NE(what(tiny()).find("not 'v1_axis'"), std::string::npos);
}

// The axis check: a point inside a body band (and half a radius either side of it across the
// axis) is on the body; one beside it, or at the frame's edge, is not.
TEST(V1Axis, APointIsOnABodyOnlyWhereTheBandIsAroundIt) {
  // A horizontal band of rows 20..29 (R = 5) from column 10 to 50.
  snn::BinaryImage b = snn::BinaryImage::Zero(60, 80);
  for (int y = 20; y < 30; ++y)
    for (int x = 10; x <= 50; ++x) b(y, x) = 1;
  EXPECT_TRUE(regions::V1AxisCoding::on_body(b, 30, 24.5, 0.0, 5));
  EXPECT_TRUE(regions::V1AxisCoding::on_body(b, 30, 24.5, M_PI, 5));  // a's axis, the same band
  EXPECT_FALSE(regions::V1AxisCoding::on_body(b, 30, 28.5, 0.0, 5));  // 2.5 px below: off
  EXPECT_FALSE(regions::V1AxisCoding::on_body(b, 60, 24.5, 0.0, 5));  // beyond the band's end
  EXPECT_FALSE(regions::V1AxisCoding::on_body(b, 30, 59.8, 0.0, 5));  // past the frame's edge
  EXPECT_FALSE(regions::V1AxisCoding::on_body(b, NAN, 24.5, 0.0, 5));
}

// The body seen along α ends where the band does: a thin holder rod beyond it (narrower than a
// radius) does not extend it, and a direction off the band leaves it within a few px.
TEST(V1Axis, TheBodyAlongAlphaEndsWhereTheBandDoesNotAtTheHoldersRod) {
  snn::BinaryImage b = snn::BinaryImage::Zero(60, 120);
  for (int y = 20; y < 30; ++y)  // the body: rows 20..29 (R = 5), columns 10..50
    for (int x = 10; x <= 50; ++x) b(y, x) = 1;
  for (int y = 24; y < 26; ++y)  // the holder's rod: 2 px tall, columns 51..110
    for (int x = 51; x <= 110; ++x) b(y, x) = 1;
  const double L = regions::V1AxisCoding::body_length(b, 10, 24.5, 0.0, 5, 200);
  EXPECT_NEAR(L, 40.0, 1.0);
  EXPECT_LT(regions::V1AxisCoding::body_length(b, 10, 24.5, 0.5, 5, 200), 15.0);  // α far off
  EXPECT_NEAR(regions::V1AxisCoding::body_length(b, 10, 24.5, 0.0, 5, 20), 20.0, 1.0);  // at most max
}
