// The shipped models (models/*.nsm): each loads as its module's network (checksum and layout
// verified by snn::load_model), carries the provenance of the one command that rebuilds it
// (scripts/train-models <module>), the whole folder stays within its size budget, and every
// shipped snn config (deploy/config/snn/*.yaml) starts its service's region on them
// (`--check-config` builds the region: a model of another module, preset, frame size or
// calibration is refused there).
#include <neuroservo/snn/model_file.hpp>

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "../support/process.hpp"

using neuroservo::testing::bin;
using neuroservo::testing::Process;
namespace fs = std::filesystem;
using namespace std::chrono_literals;

namespace {

const fs::path kSource = NEUROSERVO_SOURCE_DIR;

/// All shipped models together (issue 11's budget: the compact models of every region ≤ 20 MB).
constexpr std::uintmax_t kBudgetBytes = 20u * 1024u * 1024u;

std::string text_of(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST(ShippedModels, LoadCarryTheirRebuildCommandAndFitTheBudget) {
  const std::string script = text_of(kSource / "scripts/train-models");
  std::uintmax_t total = 0;
  std::set<std::string> modules;
  int n = 0;
  for (const auto& e : fs::directory_iterator(kSource / "models")) {
    if (e.path().extension() != ".nsm") continue;
    ++n;
    total += e.file_size();
    const auto m = neuroservo::snn::load_model(e.path().string());
    const std::string module = m.network.description().module;
    modules.insert(module);
    const std::string file = e.path().filename().string();
    EXPECT_EQ(file.rfind(module + "_", 0), 0u) << file << " holds a " << module << " network";
    ASSERT_TRUE(m.provenance.metrics.contains("rebuild")) << file << " has no rebuild command";
    EXPECT_EQ(m.provenance.metrics["rebuild"].get<std::string>(), "scripts/train-models " + module)
        << file;
    EXPECT_FALSE(m.provenance.dataset_hash.empty()) << file;
    EXPECT_GT(m.provenance.epochs, 0) << file;
    // The script writes this file (by name, or by its member / subnet pattern).
    const std::string stem = file.substr(0, file.find_last_of('_'));
    EXPECT_TRUE(script.find("models/" + file) != std::string::npos ||
                script.find("models/" + stem + "_") != std::string::npos)
        << "scripts/train-models does not write " << file;
  }
  EXPECT_EQ(modules, (std::set<std::string>{"cerebellum", "pfc_predict", "pfc_summary", "pfc_plan",
                                            "v1", "v1_fovea", "v1_axis", "vh"}))
      << "every region ships a compact model (v1 three: its global, foveal and axis stages)";
  EXPECT_LE(total, kBudgetBytes) << n << " models, " << total << " bytes";
  std::cout << n << " shipped models, " << total / 1024 << " KiB (budget " << kBudgetBytes / 1024
            << " KiB)\n";
}

TEST(ShippedModels, EveryShippedSnnConfigStartsItsRegion) {
  const std::map<std::string, std::string> service{
      {"v1", "neuroservo-v1"},
      {"vh", "neuroservo-vh"},
      {"cerebellum", "neuroservo-cerebellum"},
      {"pfc_predict", "neuroservo-pfc_predict"},
      {"pfc_summary", "neuroservo-pfc_summary"},
      {"pfc_plan", "neuroservo-pfc_plan"}};
  int checked = 0;
  for (const auto& e : fs::directory_iterator(kSource / "deploy/config/snn")) {
    const std::string region = e.path().stem().string();
    ASSERT_TRUE(service.count(region)) << "deploy/config/snn/" << region << ".yaml: no such region";
    // Members: each index picks its own model file ({member}).
    const std::vector<std::vector<std::string>> runs =
        region == "pfc_predict"
            ? std::vector<std::vector<std::string>>{{"--member", "0"}, {"--member", "1"}, {"--member", "2"}}
            : std::vector<std::vector<std::string>>{{}};
    for (const auto& extra : runs) {
      std::vector<std::string> argv{bin(service.at(region)), "--config", e.path().string(),
                                    "--check-config"};
      argv.insert(argv.end(), extra.begin(), extra.end());
      Process p(argv, {{"NEUROSERVO_DOMAIN_ID", "232"}, {"NEUROSERVO_DDS_PARTICIPANT", "loopback"}});
      const auto st = p.wait(60s);
      ASSERT_TRUE(st.has_value()) << region << " --check-config did not end\n" << p.output();
      EXPECT_TRUE(WIFEXITED(*st) && WEXITSTATUS(*st) == 0) << region << "\n" << p.output();
      ++checked;
    }
  }
  EXPECT_EQ(checked, 8);
}

}  // namespace
