#include <gtest/gtest.h>

#include "neuroservo/snn/model_file.hpp"
#include "neuroservo/snn/trainer.hpp"
#include "snn_test_util.hpp"

#include <filesystem>
#include <fstream>

using namespace neuroservo::snn;
using namespace snn_test;

namespace {
std::string tmp_path(const std::string& name) {
  return (std::filesystem::temp_directory_path() /
          ("snn_test_" + std::to_string(::getpid()) + "_" + name))
      .string();
}
std::string read_all(const std::string& p) {
  std::ifstream f(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(f), {}};
}
void write_all(const std::string& p, const std::string& s) {
  std::ofstream f(p, std::ios::binary);
  f.write(s.data(), std::streamsize(s.size()));
}
std::string load_error(const std::string& p, const std::string& module) {
  try {
    load_model(p, module);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST(SnnModelFile, RoundTripKeepsWeightsCodingAndProvenance) {
  const auto d = load_description(presets_dir() + "/pfc_predict_compact.yaml");
  Network net(d);
  Vector p = net.parameters();
  p.array() += 0.01f;  // "trained"
  net.set_parameters(p);
  Dataset data;
  data.inputs = random_rasters(net.input_size(), net.steps(), 3, 0.2, 1);
  data.targets = random_targets(d, 3, 2);
  const std::string path = tmp_path("rt.nsnn");
  Provenance prov;
  prov.preset = "compact";
  prov.seed = 42;
  prov.dataset_hash = dataset_hash(data);
  prov.epochs = 7;
  prov.notes = "unit test";
  save_model(path, net, prov);
  const Model m = load_model(path, "pfc_predict");
  EXPECT_EQ(m.network.parameters(), net.parameters());
  EXPECT_EQ(m.network.fixed_weights(), net.fixed_weights());
  EXPECT_EQ(m.provenance.preset, "compact");
  EXPECT_EQ(m.provenance.seed, 42u);
  EXPECT_EQ(m.provenance.dataset_hash, dataset_hash(data));
  EXPECT_EQ(m.provenance.dataset_hash.size(), 16u);
  EXPECT_EQ(m.provenance.epochs, 7);
  EXPECT_FALSE(m.provenance.created_utc.empty());
  EXPECT_EQ(m.network.description().output_coding.back().hi, d.output_coding.back().hi);
  InferenceSession a(net), b(m.network);
  EXPECT_EQ(a.run(data.inputs[0]), b.run(data.inputs[0]));
  std::filesystem::remove(path);
}

TEST(SnnModelFile, ClearErrors) {
  const auto d = load_description(presets_dir() + "/cerebellum_compact.yaml");
  Network net(d);
  const std::string path = tmp_path("err.nsnn");
  save_model(path, net, {});
  EXPECT_NE(load_error(path, "vh").find("is for module 'cerebellum', expected 'vh'"),
            std::string::npos);
  const std::string good = read_all(path);

  std::string bad = good;
  bad[8] = 2;  // format version 2
  write_all(path, bad);
  EXPECT_NE(load_error(path, "cerebellum").find("format version 2 is not supported"),
            std::string::npos);

  bad = good;
  bad[bad.size() / 2] ^= 0x40;
  write_all(path, bad);
  EXPECT_NE(load_error(path, "cerebellum").find("checksum mismatch"), std::string::npos);

  write_all(path, good.substr(0, good.size() - 100));
  EXPECT_NE(load_error(path, "").find("checksum mismatch"), std::string::npos);

  write_all(path, "hello, world, this is not a model");
  EXPECT_NE(load_error(path, "").find("not a NeuroServo SNN model file"), std::string::npos);
  EXPECT_NE(load_error(tmp_path("missing.nsnn"), "").find("cannot open"), std::string::npos);
  std::filesystem::remove(path);
}

TEST(SnnModelFile, DatasetHashSeesChanges) {
  Dataset a;
  a.inputs = random_rasters(4, 5, 2, 0.5, 1);
  a.targets = {Vector::Zero(1), Vector::Ones(1)};
  Dataset b = a;
  EXPECT_EQ(dataset_hash(a), dataset_hash(b));
  b.targets[1][0] = 0.5f;
  EXPECT_NE(dataset_hash(a), dataset_hash(b));
}
