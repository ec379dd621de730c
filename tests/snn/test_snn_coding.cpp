#include <gtest/gtest.h>

#include "neuroservo/snn/coding.hpp"

#include <random>

using namespace neuroservo::snn;

TEST(SnnPopulationCoder, PaperResolutionAndRule) {
  PopulationCoder pc(-500, 500, 200, 50);
  EXPECT_NEAR(pc.resolution(), 0.1, 1e-12);  // SPEC §2 example
  EXPECT_EQ(PopulationCoder::neurons_for_resolution(-500, 500, 0.1, 50), 200);
  EXPECT_EQ(PopulationCoder::neurons_for_resolution(-500, 500, 0.099, 50), 203);
  PopulationCoder fewer(-500, 500, 199, 50);
  EXPECT_GT(fewer.resolution(), 0.1);  // one neuron fewer misses the resolution
}

TEST(SnnPopulationCoder, RoundTripWithinHalfResolution) {
  std::mt19937 rng(3);
  for (auto [lo, hi, n, t] : {std::tuple{-500.0, 500.0, 200, 50}, std::tuple{0.0, 1.0, 7, 13},
                              std::tuple{-3.14159, 3.14159, 60, 50}}) {
    PopulationCoder pc(lo, hi, n, t);
    std::uniform_real_distribution<double> u(lo, hi);
    for (int i = 0; i < 500; ++i) {
      const double v = i == 0 ? lo : i == 1 ? hi : u(rng);
      const Raster r = pc.encode(v);
      ASSERT_EQ(r.rows(), n);
      ASSERT_EQ(r.cols(), t);
      EXPECT_LE(std::abs(pc.decode(r) - v), pc.resolution() / 2 + 1e-9) << v;
      EXPECT_EQ(r.sum(), pc.spike_count(v));
    }
  }
}

TEST(SnnPopulationCoder, SpikesSpreadEvenly) {
  PopulationCoder pc(0, 1, 10, 50);
  const Raster r = pc.encode(0.37);  // 185 spikes: 18 or 19 per neuron
  for (int i = 0; i < 10; ++i) {
    EXPECT_GE(r.row(i).sum(), 18);
    EXPECT_LE(r.row(i).sum(), 19);
  }
  // Per step the population fires within one spike of the mean rate (3.7 per step).
  for (int t = 0; t < 50; ++t) {
    EXPECT_GE(r.col(t).sum(), 2);
    EXPECT_LE(r.col(t).sum(), 6);
  }
  EXPECT_EQ(pc.encode(0).sum(), 0);
  EXPECT_EQ(pc.encode(1).sum(), 500);
  EXPECT_EQ(pc.encode(7.0).sum(), 500);  // clamped
}

TEST(SnnPopulationCoder, RejectsBadParameters) {
  EXPECT_THROW(PopulationCoder(1, 1, 10, 50), std::invalid_argument);
  EXPECT_THROW(PopulationCoder(0, 1, 0, 50), std::invalid_argument);
  EXPECT_THROW(PopulationCoder(0, 1, 10, 0), std::invalid_argument);
  try {
    PopulationCoder(0, 1, 0, 50);
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("neurons"), std::string::npos);
  }
  EXPECT_THROW(PopulationCoder(0, 1, 10, 5).spike_count(std::nan("")), std::invalid_argument);
}

TEST(SnnLif, ParametersValidated) {
  LifParams p;
  EXPECT_NO_THROW(p.validate("x"));
  p.k_r = 1.0f;
  try {
    p.validate("layer 'gc'");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("layer 'gc': k_r"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("[0, 1)"), std::string::npos);
  }
  p.k_r = 0.2f;
  p.v_th = 0;
  EXPECT_THROW(p.validate("x"), std::invalid_argument);
}

TEST(SnnSurrogate, RectangularAndSigmoid) {
  Surrogate s;  // rectangular, a = 1
  EXPECT_FLOAT_EQ(s.derivative(0.0f), 1.0f);
  EXPECT_FLOAT_EQ(s.derivative(0.49f), 1.0f);
  EXPECT_FLOAT_EQ(s.derivative(0.51f), 0.0f);
  s.width = 0.5f;
  EXPECT_FLOAT_EQ(s.derivative(0.2f), 2.0f);  // integrates to 1
  s.kind = SurrogateKind::sigmoid;
  s.slope = 4;
  EXPECT_FLOAT_EQ(s.derivative(0.0f), 1.0f);  // slope / 4 at the threshold
  EXPECT_LT(s.derivative(1.0f), s.derivative(0.1f));
  EXPECT_EQ(Surrogate::parse_kind("sigmoid"), SurrogateKind::sigmoid);
  EXPECT_THROW(Surrogate::parse_kind("gauss"), std::invalid_argument);
}

TEST(SnnImageToSpikes, StitchAndWindow) {
  BinaryImage a = BinaryImage::Zero(4, 4), b = BinaryImage::Zero(4, 4);
  a(0, 0) = 1;  // window (0,0), channel 0
  a(1, 3) = 1;  // window (0,0), channel 4 + 3 = 7
  b(2, 1) = 255;  // stitched column 5: window (1,1), channel 1
  const Raster r = image_to_spikes(a, b);
  const auto shp = image_spike_shape(4, 4);
  ASSERT_EQ(shp, (std::vector<int>{8, 2, 2}));
  ASSERT_EQ(r.rows(), 8 * 2 * 2);
  ASSERT_EQ(r.cols(), 1);  // constant over the window: fires at every step
  EXPECT_EQ(r.sum(), 3);
  auto at = [&](int c, int y, int x) { return r((c * 2 + y) * 2 + x, 0); };
  EXPECT_EQ(at(0, 0, 0), 1);
  EXPECT_EQ(at(7, 0, 0), 1);
  EXPECT_EQ(at(1, 1, 1), 1);
  EXPECT_THROW(image_to_spikes(BinaryImage::Zero(3, 4), BinaryImage::Zero(3, 4)),
               std::invalid_argument);
  EXPECT_THROW(image_to_spikes(a, BinaryImage::Zero(4, 6)), std::invalid_argument);
}
