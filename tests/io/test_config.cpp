// Strict config reading: errors name the key, the allowed values, unknown keys.
#include <neuroservo/io/config.hpp>

#include <gtest/gtest.h>

using neuroservo::io::ConfigError;
using neuroservo::io::ConfigReader;

namespace {
std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST(ConfigReader, ReadsValuesAndDefaults) {
  auto c = ConfigReader::from_string("a: 2.5\nmode: realtime\nv: [1, 2, 3]\nsub: {k: 4}\n", "t.yaml");
  EXPECT_DOUBLE_EQ(c.get_positive("a", 1.0), 2.5);
  EXPECT_DOUBLE_EQ(c.get_positive("missing", 1.0), 1.0);
  EXPECT_EQ(c.get_choice("mode", "lockstep", {"lockstep", "realtime"}), "realtime");
  EXPECT_EQ(c.get_vector("v", {}, 3).size(), 3u);
  auto sub = c.section("sub");
  EXPECT_EQ(sub.get<int>("k", 0), 4);
  sub.finish();
  c.finish();
}

TEST(ConfigReader, UnknownKeysAreNamedWithTheKeysRead) {
  auto c = ConfigReader::from_string("tau_max: 1\ntau_maxx: 2\n", "g.yaml");
  c.get<double>("tau_max", 0);
  c.get<double>("deadline_s", 0);
  const auto msg = error_of([&] { c.finish(); });
  EXPECT_NE(msg.find("g.yaml"), std::string::npos) << msg;
  EXPECT_NE(msg.find("unknown key(s) 'tau_maxx'; allowed keys: tau_max, deadline_s"),
            std::string::npos)
      << msg;
}

TEST(ConfigReader, ChoiceErrorListsAllowedValues) {
  auto c = ConfigReader::from_string("mode: fast\n", "r.yaml");
  const auto msg = error_of([&] { c.get_choice("mode", "lockstep", {"lockstep", "realtime"}); });
  EXPECT_NE(msg.find("'mode'"), std::string::npos) << msg;
  EXPECT_NE(msg.find("[lockstep, realtime]"), std::string::npos) << msg;
  EXPECT_NE(msg.find("'fast'"), std::string::npos) << msg;
}

TEST(ConfigReader, RangeTypeAndLengthErrorsNameTheFullKey) {
  auto c = ConfigReader::from_string("s: {x: -1, y: abc, v: [1, 2]}\n", "f.yaml");
  auto s = c.section("s");
  EXPECT_NE(error_of([&] { s.get_positive("x", 1); }).find("'s.x' must be > 0 and finite, got -1"),
            std::string::npos);
  EXPECT_NE(error_of([&] { s.get<double>("y", 0); }).find("'s.y' has the wrong type"),
            std::string::npos);
  EXPECT_NE(error_of([&] { s.get_vector("v", {}, 3); }).find("list of 3 numbers, got 2"),
            std::string::npos);
  EXPECT_NE(error_of([&] { s.require<int>("z"); }).find("'s.z' is required"), std::string::npos);
}

TEST(ConfigReader, SyntaxErrorsAndMissingFilesAreReported) {
  const auto syntax = error_of([] { ConfigReader::from_string("a: b: c\n", "bad.yaml"); });
  EXPECT_NE(syntax.find("bad.yaml"), std::string::npos) << syntax;
  EXPECT_NE(error_of([] { ConfigReader::from_file("/nonexistent/x.yaml"); }).find("cannot open"),
            std::string::npos);
  EXPECT_NE(error_of([] { ConfigReader::from_string("- 1\n- 2\n", "list.yaml"); }).find("map"),
            std::string::npos);
}

TEST(ConfigReader, IntegersWithRanges) {
  auto c = ConfigReader::from_string("n: 3\nx: 2.5\nbig: 1e12\nneg: -4\n", "i.yaml");
  EXPECT_EQ(c.get<int>("n", 0, neuroservo::io::in(1, 10)), 3);
  EXPECT_NE(error_of([&] { c.get<int>("x", 0, neuroservo::io::in(1, 10)); })
                .find("'x' must be an integer, got '2.5'"),
            std::string::npos);
  EXPECT_NE(error_of([&] { c.get<int>("big", 0, neuroservo::io::at_least(1)); })
                .find("'big' must be >= 1, got 1e+12"),
            std::string::npos);
  EXPECT_NE(error_of([&] { c.get<std::uint64_t>("neg", 0, neuroservo::io::non_negative()); })
                .find("'neg' must be >= 0, got -4"),
            std::string::npos);
}

TEST(ConfigReader, ListsOfSectionsHaveIndexedKeyPaths) {
  auto c = ConfigReader::from_string("layers: [{k: 1}, {k: 2, typo: 3}]\none: [{}]\n", "n.yaml");
  auto layers = c.list("layers");
  ASSERT_EQ(layers.size(), 2u);
  EXPECT_EQ(layers[1].get<int>("k", 0), 2);
  EXPECT_NE(error_of([&] { layers[1].get<int>("k", 0, neuroservo::io::in(5, 6)); })
                .find("n.yaml: key 'layers[1].k' must be in [5, 6], got 2"),
            std::string::npos);
  EXPECT_NE(error_of([&] { layers[1].finish(); }).find("unknown key(s) 'layers[1].typo'"),
            std::string::npos);
  EXPECT_NE(error_of([&] { c.list("one", true, 2); }).find("'one' must be a list of exactly 2 maps"),
            std::string::npos);
  EXPECT_NE(error_of([&] { c.list("none", false); }).find("'none' is required"), std::string::npos);
}
