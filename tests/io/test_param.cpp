// One declaration, three users: the class's check, the config reader and the key docs agree.
#include <neuroservo/io/param.hpp>

#include "../support/config_error.hpp"

#include <gtest/gtest.h>

#include <functional>

namespace io = neuroservo::io;

namespace {

enum class Mode { slow, fast };

struct Params {
  double gain = 2.0;
  int steps = 10;
  std::string policy = "observed";
  Mode mode = Mode::slow;
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();
  Eigen::Matrix2d K = Eigen::Matrix2d::Identity();
  std::optional<Eigen::Vector2d> centre;
  double inner_tol = 0.5;  // read from the section `inner`
  double internal = 1.0;   // checked, but no file sets it

  static const io::Table<Params>& table() {
    static const io::Table<Params> t{
        "Params",
        {{&Params::gain, {"gain", io::positive(), "1/s", "spring"}},
         {&Params::steps, {"steps", io::in(1, 100), "", "steps per window"}},
         {&Params::policy, {"policy", {"observed", "suspend"}, "blind policy"}},
         {&Params::mode, {"mode", {"slow", "fast"}, "speed"}},
         {&Params::offset, {"offset", io::in(-10, 10), "µm", "offset [x, y, z]"}},
         {&Params::K, {"K", io::finite(), "1/s", "gain matrix",
                       {"be symmetric", [](const Eigen::Matrix2d& m) { return m.isApprox(m.transpose()); }},
                       true}},
         {&Params::centre, {"centre", io::finite(), "px", "centre (unset: image centre)"}},
         {&Params::inner_tol, {"tol", io::in(0, 1, false, true), "", "tolerance"}, "inner"},
         {io::check_only, &Params::internal, {"internal", io::non_negative(), "", "not a key"}}}};
    return t;
  }
};

std::string error_of(const std::function<void()>& f) {
  return neuroservo::test::error_message<std::exception>(f);
}

Params read(const std::string& yaml, const std::string& origin = "p.yaml") {
  auto cfg = io::ConfigReader::from_string(yaml, origin);
  Params p;
  Params::table().read(cfg, p);
  cfg.finish();
  return p;
}

}  // namespace

TEST(Param, ReadsEveryKindOfValue) {
  const Params p = read(
      "gain: 3\nsteps: 7\npolicy: suspend\nmode: fast\noffset: [1, 2, 3]\nK: [4, 5]\n"
      "centre: [10, 20]\ninner: {tol: 0.25}\n");
  EXPECT_EQ(p.gain, 3.0);
  EXPECT_EQ(p.steps, 7);
  EXPECT_EQ(p.policy, "suspend");
  EXPECT_EQ(p.mode, Mode::fast);
  EXPECT_EQ(p.offset, Eigen::Vector3d(1, 2, 3));
  EXPECT_EQ(p.K, Eigen::Vector2d(4, 5).asDiagonal().toDenseMatrix());  // diagonal shorthand
  ASSERT_TRUE(p.centre);
  EXPECT_EQ(p.centre->y(), 20.0);
  EXPECT_EQ(p.inner_tol, 0.25);
  const Params d = read("");
  EXPECT_EQ(d.gain, 2.0);  // absent keys keep the defaults
  EXPECT_FALSE(d.centre);
  EXPECT_EQ(read("K: [[1, 2], [2, 1]]\n").K(0, 1), 2.0);
}

TEST(Param, ReaderErrorsNameTheFileTheFullKeyAndTheRange) {
  EXPECT_NE(error_of([] { read("gain: -1\n"); }).find("p.yaml: key 'gain' must be > 0 and finite, got -1"),
            std::string::npos);
  EXPECT_NE(error_of([] { read("steps: 0\n"); }).find("key 'steps' must be in [1, 100], got 0"),
            std::string::npos);
  EXPECT_NE(error_of([] { read("steps: 2.5\n"); }).find("key 'steps' must be an integer, got '2.5'"),
            std::string::npos);
  EXPECT_NE(error_of([] { read("policy: always\n"); })
                .find("key 'policy' must be one of [observed, suspend], got 'always'"),
            std::string::npos);
  EXPECT_NE(error_of([] { read("mode: medium\n"); }).find("key 'mode' must be one of [slow, fast]"),
            std::string::npos);
  EXPECT_NE(error_of([] { read("offset: [1, 20, 3]\n"); })
                .find("key 'offset[1]' must be in [-10, 10], got 20"),
            std::string::npos);
  EXPECT_NE(error_of([] { read("offset: [1, 2]\n"); }).find("key 'offset' must be a list of 3 numbers"),
            std::string::npos);
  EXPECT_NE(error_of([] { read("K: [[1, 2], [3, 1]]\n"); }).find("key 'K' must be symmetric"),
            std::string::npos);
  EXPECT_NE(error_of([] { read("K: [[1, 2]]\n"); })
                .find("key 'K' must be 2 numbers (diagonal) or 2 rows of 2 numbers"),
            std::string::npos);
  EXPECT_NE(error_of([] { read("inner: {tol: 1}\n"); }).find("key 'inner.tol' must be in [0, 1), got 1"),
            std::string::npos);
  EXPECT_NE(error_of([] { read("inner: {tool: 1}\n"); }).find("unknown key(s) 'inner.tool'; allowed keys: tol"),
            std::string::npos);
  // A check-only parameter is no config key.
  EXPECT_NE(error_of([] { read("internal: 2\n"); }).find("unknown key(s) 'internal'"),
            std::string::npos);
}

TEST(Param, TheClassCheckUsesTheSameDeclaration) {
  Params p;
  EXPECT_NO_THROW(Params::table().check(p));
  p.gain = -1;
  EXPECT_EQ(error_of([&] { Params::table().check(p); }), "Params.gain must be > 0 and finite, got -1");
  p = Params{};
  p.offset.z() = 11;
  EXPECT_EQ(error_of([&] { Params::table().check(p); }), "Params.offset[2] must be in [-10, 10], got 11");
  p = Params{};
  p.inner_tol = 2;
  EXPECT_EQ(error_of([&] { Params::table().check(p, "cams[1]"); }),
            "cams[1].inner.tol must be in [0, 1), got 2");
  p = Params{};
  p.internal = -3;
  EXPECT_THROW(Params::table().check(p), io::ParamError);
  p = Params{};
  p.policy = "sometimes";
  EXPECT_EQ(error_of([&] { Params::table().check(p); }),
            "Params.policy must be one of [observed, suspend], got 'sometimes'");
  // The same range text in both messages: one declaration.
  const auto& spec = Params::table().spec<int>("steps");
  EXPECT_EQ(spec.range.text(true), "in [1, 100]");
  EXPECT_THROW(Params::table().spec<double>("steps"), std::logic_error);
}

TEST(Param, ConfigReaderCheckNamesTheKeyOfAClassCheck) {
  auto cfg = io::ConfigReader::from_string("sec: {gain: 1}\n", "c.yaml");
  auto sec = cfg.section("sec");
  Params p;
  Params::table().read(sec, p);
  p.steps = 0;  // say a cross-field check refuses it
  const auto msg = error_of([&] { sec.check([&](const std::string& owner) { Params::table().check(p, owner); }); });
  EXPECT_EQ(msg, "c.yaml: key 'sec.steps' must be in [1, 100], got 0");
  const auto other = error_of([&] { sec.check([](const std::string&) { throw std::invalid_argument("odd"); }); });
  EXPECT_EQ(other, "c.yaml: key 'sec': odd");
}

TEST(Param, KeysAreDocumentedWithDefaultRangeUnitAndDoc) {
  const auto docs = Params::table().docs();
  ASSERT_EQ(docs.size(), 8u);  // `internal` is not a config key
  EXPECT_EQ(docs[0].key, "gain");
  EXPECT_EQ(docs[0].fallback, "2");
  EXPECT_EQ(docs[0].allowed, "> 0 and finite");
  EXPECT_EQ(docs[0].unit, "1/s");
  EXPECT_EQ(docs[7].key, "inner.tol");
  EXPECT_EQ(docs[6].fallback, "unset");
  EXPECT_NE(io::format_docs(docs).find("policy: text, default observed, one of [observed, suspend]: blind policy"),
            std::string::npos)
      << io::format_docs(docs);
  // What a reader read through a declaration is recorded under its full key.
  auto cfg = io::ConfigReader::from_string("list: [{gain: 4}]\n", "d.yaml");
  auto list = cfg.list("list");
  Params p;
  Params::table().read(list[0], p);
  ASSERT_TRUE(cfg.documented().count("list[0].gain"));
  EXPECT_EQ(cfg.documented().at("list[0].inner.tol").doc, "tolerance");
}

TEST(Param, RequiredKeys) {
  auto cfg = io::ConfigReader::from_string("gain: 1\n", "r.yaml");
  Params p;
  EXPECT_NE(error_of([&] { Params::table().read(cfg, p, /*required=*/true); }).find("key 'steps' is required"),
            std::string::npos);
}
