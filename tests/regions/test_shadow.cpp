// Shadow mode (regions/shadow.hpp): a region with `backend: snn` and `shadow: teacher` answers
// with its network, runs its teacher on the same inputs, and counts their disagreement per
// feature, a re-published step once; the config refuses a teacher shadowing itself.
#include <gtest/gtest.h>

#include <cmath>

#include <neuroservo/io/config.hpp>
#include <neuroservo/regions/backends.hpp>
#include <neuroservo/regions/cerebellum.hpp>
#include <neuroservo/regions/shadow.hpp>

#include "../support/config_error.hpp"

using namespace neuroservo;

namespace {

const std::string kModel = std::string(NEUROSERVO_SOURCE_DIR) + "/models/cerebellum_compact.nsm";

regions::CerebellumConfig load(const std::string& text) {
  auto r = io::ConfigReader::from_string(text, "/tmp/ns_shadow_test/cerebellum.yaml");
  return regions::load_cerebellum_config(r);
}

TEST(Shadow, AngleDifferencesWrapAndAMissingValueIsNotADifference) {
  EXPECT_NEAR((regions::ShadowFeature{"theta", 3.1, -3.1, true}).difference(),
              6.2 - 2 * M_PI, 1e-12);
  EXPECT_NEAR((regions::ShadowFeature{"r", 3.1, -3.1, false}).difference(), 6.2, 1e-12);
  EXPECT_TRUE(std::isnan((regions::ShadowFeature{"r", NAN, 1.0}).difference()));
  regions::ShadowStats s;
  s.add({0, {{"r", 5.0, 2.0}, {"theta", NAN, 1.0, true}}});
  s.add({1, {{"r", 1.0, 2.0}, {"theta", 0.5, 0.25, true}}});
  ASSERT_EQ(s.features().size(), 2u);
  EXPECT_EQ(s.steps(), 2);
  EXPECT_EQ(s.features()[0].n, 2);
  EXPECT_DOUBLE_EQ(s.features()[0].mean(), 1.0);      // (3 − 1) / 2: the bias
  EXPECT_DOUBLE_EQ(s.features()[0].mean_abs(), 2.0);  // (3 + 1) / 2
  EXPECT_DOUBLE_EQ(s.features()[0].max_abs, 3.0);
  EXPECT_EQ(s.features()[1].missing, 1);
  regions::ShadowStats t;
  t.merge(s);
  t.merge(s);
  EXPECT_EQ(t.steps(), 4);
  EXPECT_DOUBLE_EQ(t.features()[0].rms(), std::sqrt(5.0));
  EXPECT_NE(t.text().find("shadow: 4 steps"), std::string::npos) << t.text();
}

TEST(Shadow, TheNetworkAnswersTheTeacherIsComparedAndARepublishedStepCountsOnce) {
  const auto shadowed =
      regions::make_cerebellum(load("backend: snn\nshadow: teacher\nmodel: " + kModel + "\n"));
  const auto plain = regions::make_cerebellum(load("backend: snn\nmodel: " + kModel + "\n"));
  const auto teacher = regions::make_cerebellum(load("backend: teacher\n"));
  const auto* sh = dynamic_cast<const regions::Shadowed*>(shadowed.get());
  ASSERT_NE(sh, nullptr);
  EXPECT_EQ(dynamic_cast<const regions::Shadowed*>(plain.get()), nullptr);
  const Eigen::Vector3d d = Eigen::Vector3d(1, -2, 2).normalized();
  const double r[] = {900, 380, 300, 300, 250};  // step 3 re-publishes step 2
  const std::uint64_t k[] = {0, 1, 2, 2, 3};
  for (int i = 0; i < 5; ++i) {
    const regions::CerebellumOut o = shadowed->step(k[i], r[i] * d, true);
    const regions::CerebellumOut p = plain->step(k[i], r[i] * d, true);
    const regions::CerebellumOut t = teacher->step(k[i], r[i] * d, true);
    EXPECT_TRUE(o.tau_tilde.isApprox(p.tau_tilde) || (o.tau_tilde.isZero() && p.tau_tilde.isZero()))
        << "step " << k[i] << ": the loop gets the network's answer";
    ASSERT_TRUE(sh->last_shadow());
    const auto& f = sh->last_shadow()->features;
    ASSERT_EQ(f.size(), 4u);
    EXPECT_EQ(f[0].name, "tau_tilde_x");
    EXPECT_DOUBLE_EQ(f[0].snn, p.tau_tilde.x());
    EXPECT_DOUBLE_EQ(f[0].teacher, t.tau_tilde.x());
    EXPECT_EQ(f[3].name, "active");
    EXPECT_EQ(f[3].teacher, t.active ? 1.0 : 0.0);
  }
  EXPECT_EQ(sh->shadow_stats().steps(), 4) << "steps 0..3, step 2 once";
  // Two different backends: the comparison is not of a value with itself.
  const auto& x = sh->shadow_stats().features()[0];
  EXPECT_EQ(x.n, 4);
  EXPECT_GT(x.max_abs, 0.0);
}

TEST(Shadow, ATeacherCannotShadowItselfAndOtherValuesAreRefused) {
  const std::string self = test::config_error([] { load("shadow: teacher\n"); });
  EXPECT_NE(self.find("key 'shadow'"), std::string::npos) << self;
  EXPECT_NE(self.find("needs backend: snn"), std::string::npos) << self;
  const std::string other =
      test::config_error([] { load("backend: snn\nshadow: snn\nmodel: " + kModel + "\n"); });
  EXPECT_NE(other.find("key 'shadow'"), std::string::npos) << other;
  EXPECT_NE(other.find("teacher"), std::string::npos) << other;
  EXPECT_EQ(test::config_error([] { load("backend: snn\nshadow: none\nmodel: " + kModel + "\n"); }),
            "");
}

}  // namespace
