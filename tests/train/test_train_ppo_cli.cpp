// `neuroservo train cerebellum --ppo` as a user runs it, on a tiny network and the axis model's
// intrusions (seconds): progress per iteration, a checkpoint, the held-out table, a model the snn
// backend loads, determinism, --resume giving the uninterrupted model, and the errors for a
// --from of another module and for options of the wrong stage.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <unistd.h>

#include <neuroservo/regions/cerebellum_snn.hpp>
#include <neuroservo/snn/description.hpp>
#include <neuroservo/snn/model_file.hpp>

#include "../support/cli.hpp"
#include "../support/tiny_nets.hpp"

namespace fs = std::filesystem;
using namespace neuroservo;

namespace {

using Result = neuroservo::testing::CliResult;
Result run(const std::string& args) { return neuroservo::testing::run_neuroservo(args); }

const char* const kTiny = neuroservo::testing::kTinyCerebellum.c_str();

const char* kTinyPredict = R"(
name: pfc_predict_ppo_cli_tiny
module: pfc_predict
preset: custom
T: 8
seed: 5
input:
  size: 24
  coding:
    - {name: d1_x_plus, lo: 0, hi: 100, neurons: 4}
    - {name: d1_x_minus, lo: 0, hi: 100, neurons: 4}
    - {name: d1_y_plus, lo: 0, hi: 100, neurons: 4}
    - {name: d1_y_minus, lo: 0, hi: 100, neurons: 4}
    - {name: d1_z_plus, lo: 0, hi: 100, neurons: 4}
    - {name: d1_z_minus, lo: 0, hi: 100, neurons: 4}
layers:
  - {name: out, type: dense, size: 18, from: input}
output:
  layer: out
  coding:
    - {name: p1_x, lo: -100, hi: 100, neurons: 2}
    - {name: p1_y, lo: -100, hi: 100, neurons: 2}
    - {name: p1_z, lo: -100, hi: 100, neurons: 2}
    - {name: p2_x, lo: -200, hi: 200, neurons: 2}
    - {name: p2_y, lo: -200, hi: 200, neurons: 2}
    - {name: p2_z, lo: -200, hi: 200, neurons: 2}
    - {name: p3_x, lo: -300, hi: 300, neurons: 2}
    - {name: p3_y, lo: -300, hi: 300, neurons: 2}
    - {name: p3_z, lo: -300, hi: 300, neurons: 2}
)";

class TrainPpoCli : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new fs::path(fs::temp_directory_path() /
                        ("neuroservo_test_train_ppo_" + std::to_string(::getpid())));
    fs::create_directories(*dir_);
    write_model(kTiny, "tiny.nsm", "cerebellum");
    write_model(kTinyPredict, "predict.nsm", "pfc_predict");
    write_model(kTiny, "tiny_300.nsm", "cerebellum", 300.0);
  }
  static void TearDownTestSuite() {
    fs::remove_all(*dir_);
    delete dir_;
  }
  /// A model file of an untrained network (PPO needs no STBP stage to run).
  static void write_model(const char* yaml, const std::string& name, const std::string& module,
                          double s_T = 400.0) {
    const std::string desc = p(name + ".yaml");
    std::ofstream(desc) << yaml;
    snn::Network net(snn::load_description(desc));
    snn::Provenance prov;
    prov.preset = "custom";
    if (module == "cerebellum") prov.metrics["s_T_um"] = s_T;
    snn::save_model(p(name), net, prov);
  }
  static std::string p(const std::string& name) { return (*dir_ / name).string(); }
  static std::string ppo(const std::string& out, int episodes) {
    return "train cerebellum --ppo --from " + p("tiny.nsm") + " --env axis --episodes " +
           std::to_string(episodes) + " --episodes-per-iter 4 --eval-episodes 6 --minibatch 16 "
           "--max-steps 12 --out " + p(out);
  }
  static fs::path* dir_;
};
fs::path* TrainPpoCli::dir_ = nullptr;

std::string bytes(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(f), {});
}

}  // namespace

TEST_F(TrainPpoCli, FineTunesPrintsTheHeldOutTableAndWritesAModelTheBackendLoads) {
  const Result r = run(ppo("a.nsm", 8));
  ASSERT_EQ(r.rc, 0) << r.output;
  EXPECT_NE(r.output.find("iteration   1/2"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("iteration   2/2"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("held-out episodes: env axis, --eval-seed 2"), std::string::npos)
      << r.output;
  for (const char* row : {"| before (", "| after (", "| teacher (eqs. 13-15) |"})
    EXPECT_NE(r.output.find(row), std::string::npos) << row << "\n" << r.output;
  EXPECT_NE(r.output.find("gamma_c = 0.01 s^2 (the repulsion tuner"), std::string::npos)
      << r.output;
  EXPECT_TRUE(fs::exists(p("a.nsm.ckpt")));
  const snn::Model m = snn::load_model(p("a.nsm"), "cerebellum");
  EXPECT_EQ(m.provenance.metrics.at("s_T_um").get<double>(), 400.0);
  const auto& ppo_facts = m.provenance.metrics.at("ppo");
  EXPECT_EQ(ppo_facts.at("iterations").get<long>(), 2);
  EXPECT_EQ(ppo_facts.at("held_out").size(), 3u);
  regions::CerebellumSnn backend(p("a.nsm"));
  EXPECT_EQ(backend.s_T(), 400.0);

  // The same command again: the same model, bit for bit.
  const Result again = run(ppo("b.nsm", 8));
  ASSERT_EQ(again.rc, 0) << again.output;
  EXPECT_EQ(snn::load_model(p("b.nsm")).network.parameters(), m.network.parameters());
}

TEST_F(TrainPpoCli, ResumeGivesTheModelOfAnUninterruptedRun) {
  const Result whole = run(ppo("whole.nsm", 12));
  ASSERT_EQ(whole.rc, 0) << whole.output;
  const Result first = run(ppo("part.nsm", 4));  // "killed" after its first iteration
  ASSERT_EQ(first.rc, 0) << first.output;
  const Result rest = run(ppo("part.nsm", 12) + " --resume");
  ASSERT_EQ(rest.rc, 0) << rest.output;
  EXPECT_NE(rest.output.find("(from the checkpoint)"), std::string::npos) << rest.output;
  EXPECT_NE(rest.output.find("iteration   3/3"), std::string::npos) << rest.output;
  EXPECT_EQ(snn::load_model(p("part.nsm")).network.parameters(),
            snn::load_model(p("whole.nsm")).network.parameters());
  EXPECT_EQ(bytes(p("part.nsm.ckpt")).size(), bytes(p("whole.nsm.ckpt")).size());

  // Another run's options: refused, naming the option.
  const Result other = run(ppo("part.nsm", 12) + " --resume --clip 0.3");
  EXPECT_EQ(other.rc, 2) << other.output;
  EXPECT_NE(other.output.find("its clip is 0.2"), std::string::npos) << other.output;
}

TEST_F(TrainPpoCli, AFromOfAnotherModuleIsRefusedNamingIt) {
  const Result r = run("train cerebellum --ppo --from " + p("predict.nsm") +
                       " --env axis --episodes 4 --out " + p("bad.nsm"));
  EXPECT_EQ(r.rc, 2) << r.output;
  EXPECT_NE(r.output.find("--from: "), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("'pfc_predict', expected 'cerebellum'"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(p("bad.nsm")));

  // A cerebellum trained for another s_T (its gate encodes it): refused naming both values.
  const Result t = run("train cerebellum --ppo --from " + p("tiny_300.nsm") +
                       " --env axis --episodes 4 --out " + p("bad.nsm"));
  EXPECT_EQ(t.rc, 2) << t.output;
  EXPECT_NE(t.output.find("was trained for s_T = 300"), std::string::npos) << t.output;
  EXPECT_NE(t.output.find("task.s_T = 400"), std::string::npos) << t.output;
  // Not a model file at all.
  const Result n = run("train cerebellum --ppo --from " + p("tiny.nsm.yaml") +
                       " --env axis --episodes 4 --out " + p("bad.nsm"));
  EXPECT_EQ(n.rc, 2) << n.output;
  EXPECT_NE(n.output.find("--from: "), std::string::npos) << n.output;
  EXPECT_FALSE(fs::exists(p("bad.nsm")));
}

TEST_F(TrainPpoCli, OptionsOfTheOtherStageAreRefused) {
  const Result a = run("train cerebellum --ppo --from " + p("tiny.nsm") + " --epochs 3 --out " +
                       p("c.nsm"));
  EXPECT_EQ(a.rc, 2) << a.output;
  EXPECT_NE(a.output.find("--epochs is for STBP training, not --ppo"), std::string::npos)
      << a.output;
  const Result b = run("train cerebellum --episodes 3 --out " + p("c.nsm"));
  EXPECT_EQ(b.rc, 2) << b.output;
  EXPECT_NE(b.output.find("--episodes is for --ppo"), std::string::npos) << b.output;
  const Result c = run("train cerebellum --out " + p("c.nsm"));
  EXPECT_EQ(c.rc, 2) << c.output;
  EXPECT_NE(c.output.find("--data is required (or --ppo --from MODEL)"), std::string::npos)
      << c.output;
  const Result d = run("train vh --ppo --from " + p("tiny.nsm") + " --out " + p("c.nsm"));
  EXPECT_EQ(d.rc, 2) << d.output;
  EXPECT_NE(d.output.find("only the cerebellum has a PPO stage, not vh"), std::string::npos)
      << d.output;
}
