// The neuroservo home (io/home.hpp): $NEUROSERVO_HOME, else the source tree for an executable of
// the build tree, else share/neuroservo beside an install's bin/; and the data paths in it.
#include <neuroservo/io/home.hpp>

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>

namespace io = neuroservo::io;
namespace fs = std::filesystem;
using Kind = io::Home::Kind;

namespace {
const fs::path kSource = NEUROSERVO_SOURCE_DIR;
const fs::path kBuildExe = fs::path(NEUROSERVO_BINARY_DIR) / "bin" / "neuroservo";
}  // namespace

TEST(Home, TheEnvironmentComesFirst) {
  const io::Home h = io::find_home("/srv/neuroservo-home", kBuildExe);
  EXPECT_EQ(h.kind, Kind::environment);
  EXPECT_EQ(h.dir, fs::path("/srv/neuroservo-home"));
  // Laid out like share/neuroservo: presets/ is at its top, whatever the source tree does.
  EXPECT_EQ(io::resolve_data("presets/cerebellum_compact.yaml", h),
            "/srv/neuroservo-home/presets/cerebellum_compact.yaml");
  EXPECT_NE(h.describe().find("$NEUROSERVO_HOME"), std::string::npos) << h.describe();
}

TEST(Home, ARelativeEnvironmentIsTakenFromTheWorkingDirectory) {
  const io::Home h = io::find_home("some/home", kBuildExe);
  EXPECT_EQ(h.dir, (fs::current_path() / "some/home").lexically_normal());
}

TEST(Home, AnExecutableOfTheBuildTreeUsesItsSourceTree) {
  for (const char* env : {static_cast<const char*>(nullptr), ""}) {
    const io::Home h = io::find_home(env, kBuildExe);
    EXPECT_EQ(h.kind, Kind::source_tree);
    EXPECT_TRUE(fs::equivalent(h.dir, kSource)) << h.dir;
    // presets/ and plot/ live elsewhere in the source tree; the rest as in the home.
    for (const char* rel : {"deploy/local.yaml", "deploy/fastdds/profiles.xml",
                            "config/control/gains.yaml", "presets/cerebellum_compact.yaml",
                            "plot/fig11.py"})
      EXPECT_TRUE(fs::exists(io::resolve_data(rel, h))) << rel << ": " << io::resolve_data(rel, h);
    EXPECT_EQ(io::resolve_data("presets", h), (h.dir / "common/snn/presets").string());
    EXPECT_EQ(io::resolve_data("plot/fig11.py", h), (h.dir / "tools/plot/fig11.py").string());
  }
}

TEST(Home, AnInstalledExecutableUsesShareBesideItsBin) {
  const io::Home h = io::find_home(nullptr, "/opt/ns/bin/neuroservo-rig");
  EXPECT_EQ(h.kind, Kind::install);
  EXPECT_EQ(h.dir, fs::path("/opt/ns/share/neuroservo"));
  EXPECT_EQ(io::resolve_data("presets/a.yaml", h), "/opt/ns/share/neuroservo/presets/a.yaml");
  EXPECT_EQ(io::resolve_data("deploy/local.yaml", h), "/opt/ns/share/neuroservo/deploy/local.yaml");
}

TEST(Home, AbsolutePathsAreTakenAsGiven) {
  const io::Home h = io::find_home(nullptr, "/opt/ns/bin/neuroservo");
  EXPECT_EQ(io::resolve_data("/etc/rig.yaml", h), "/etc/rig.yaml");
}

// This test runs from the build tree, so home() is the source tree unless NEUROSERVO_HOME says
// otherwise; the hint of a missing default names both and the caller's own way out.
TEST(Home, HomeOfThisProcess) {
  EXPECT_EQ(io::executable_path().filename(), "test_io");
  unsetenv("NEUROSERVO_HOME");
  EXPECT_EQ(io::home().kind, Kind::source_tree);
  EXPECT_EQ(io::resolve_data("config/control/gains.yaml"),
            (io::home().dir / "config/control/gains.yaml").string());
  setenv("NEUROSERVO_HOME", "/srv/h", 1);
  EXPECT_EQ(io::home().dir, fs::path("/srv/h"));
  EXPECT_EQ(io::default_hint("pass --rig FILE"),
            "the default, from the neuroservo home /srv/h ($NEUROSERVO_HOME); pass --rig FILE, or "
            "set NEUROSERVO_HOME to a folder laid out like share/neuroservo");
  unsetenv("NEUROSERVO_HOME");
}
