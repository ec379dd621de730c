#include <gtest/gtest.h>

#include <set>

#include "neuroservo/snn/network.hpp"
#include "snn_test_util.hpp"

using namespace neuroservo::snn;
using namespace snn_test;

namespace {
std::string error_of(const std::string& yaml) {
  try {
    desc_from_yaml(yaml);
  } catch (const neuroservo::io::ConfigError& e) {
    return e.what();
  }
  return "";
}

const char* kOneNeuron = R"(
T: 50
input: {size: 1}
layers:
  - {name: a, type: dense, size: 1, bias: false, from: [{layer: input, constant: WEIGHT}]}
output: {layer: a, coding: [{name: v, lo: 0, hi: 1, neurons: 1}]}
)";

std::string one_neuron(double w) {
  std::string s = kOneNeuron;
  s.replace(s.find("WEIGHT"), 6, std::to_string(w));
  return s;
}
}  // namespace

/// Key paths of a YAML document that hold values (lists of maps descended; a plain value in a
/// list belongs to the list's key).
static void leaf_keys(const YAML::Node& n, const std::string& path, std::set<std::string>& out) {
  if (n.IsMap()) {
    for (const auto& kv : n)
      leaf_keys(kv.second, neuroservo::io::join_key(path, kv.first.as<std::string>()), out);
  } else if (n.IsSequence()) {
    bool plain = n.size() == 0;
    for (std::size_t i = 0; i < n.size(); ++i) {
      if (n[i].IsMap()) leaf_keys(n[i], path + neuroservo::io::index_suffix(i), out);
      else plain = true;
    }
    if (plain) out.insert(path);
  } else {
    out.insert(path);
  }
}

TEST(SnnDescription, ShippedPresetsLoadAndUnknownKeysAreRejected) {
  for (const char* name : {"cerebellum_compact", "cerebellum_paper", "pfc_predict_compact",
                           "pfc_predict_paper"}) {
    const std::string path = presets_dir() + "/" + name + ".yaml";
    EXPECT_NO_THROW(load_description(path)) << path;
    // Every key of the preset is declared with a doc.
    auto cfg = neuroservo::io::ConfigReader::from_file(path);
    parse_description(cfg);
    std::set<std::string> keys;
    leaf_keys(cfg.node(), "", keys);
    for (const auto& k : keys) {
      const auto it = cfg.documented().find(k);
      ASSERT_NE(it, cfg.documented().end()) << path << ": key '" << k << "' is not declared";
      EXPECT_FALSE(it->second.doc.empty()) << path << ": " << k;
    }
  }
  const auto e = error_of("input: {size: 2}\nlayers: [{name: a, size: 2}]\n"
                          "output: {layer: a, coding: [{lo: 0, hi: 1, neurons: 2}]}\nlayer: x\n");
  EXPECT_NE(e.find("unknown key(s) 'layer'; allowed keys: name, module, preset, T, seed"),
            std::string::npos)
      << e;
  EXPECT_NE(error_of("input: {size: 2}\nlayers: [{name: a, size: 2, from: [{layer: input, sine: free}]}]\n"
                     "output: {layer: a, coding: [{lo: 0, hi: 1, neurons: 2}]}")
                .find("unknown key(s) 'layers[0].from[0].sine'"),
            std::string::npos);
}

// One declaration, two users: a layer's LIF keys are read with LifParams::table(), the range
// LifParams::validate (which Network applies) enforces.
TEST(SnnDescription, LifRangesAreTheClassChecks) {
  const auto& k_r = LifParams::table().spec<Scalar>("k_r");
  EXPECT_NE(error_of("input: {size: 2}\ndefaults: {k_r: 1}\nlayers: [{name: a, size: 2}]\n"
                     "output: {layer: a, coding: [{lo: 0, hi: 1, neurons: 2}]}")
                .find("key 'defaults.k_r' " + k_r.range.violation(1)),
            std::string::npos);
  LifParams p;
  p.k_r = 1;
  try {
    p.validate("layer 'a'");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()), "layer 'a': k_r " + k_r.range.violation(1));
  }
  EXPECT_NE(error_of("input: {size: 2}\nlayers: [{name: a, size: 2, surrogate: gauss}]\n"
                     "output: {layer: a, coding: [{lo: 0, hi: 1, neurons: 2}]}")
                .find("key 'layers[0].surrogate' must be one of [rectangular, sigmoid], got 'gauss'"),
            std::string::npos);
}

TEST(SnnDescription, ErrorsNameTheProblem) {
  EXPECT_NE(error_of("input: {size: 2}\nlayers: [{name: a, type: dense, size: 2, sise: 3}]\n"
                     "output: {layer: a, coding: [{lo: 0, hi: 1, neurons: 2}]}")
                .find("unknown key(s) 'layers[0].sise'"),
            std::string::npos);
  EXPECT_NE(error_of("input: {size: 2}\nlayers: [{name: a, type: dense, size: 2, from: b}]\n"
                     "output: {layer: a, coding: [{lo: 0, hi: 1, neurons: 2}]}")
                .find("source 'b' is not the input or an earlier layer"),
            std::string::npos);
  EXPECT_NE(error_of("input: {size: 2}\nlayers: [{name: a, type: dense, size: 2}]\n"
                     "output: {layer: a, coding: [{lo: 0, hi: 1, neurons: 3}]}")
                .find("key 'output.coding' uses 3 neurons but layer 'a' has 2"),
            std::string::npos);
  EXPECT_NE(error_of("input: {size: 2}\nlayers: [{name: a, type: densse, size: 2}]\n"
                     "output: {layer: a, coding: [{lo: 0, hi: 1, neurons: 2}]}")
                .find("key 'layers[0].type' must be one of [dense, conv2d, avgpool2d, lsm, gate], got 'densse'"),
            std::string::npos);
  EXPECT_NE(error_of("input: {size: 2}\nlayers: [{name: a, type: dense, size: 2, k_r: 1.5}]\n"
                     "output: {layer: a, coding: [{lo: 0, hi: 1, neurons: 2}]}")
                .find("key 'layers[0].k_r' must be in [0, 1), got 1.5"),
            std::string::npos);
  EXPECT_NE(error_of("input: {size: 2}\nlayers:\n - {name: a, type: dense, size: 2}\n"
                     " - {name: g, type: gate, size: 1, from: input, inhibits: [a]}\n"
                     "output: {layer: a, coding: [{lo: 0, hi: 1, neurons: 2}]}")
                .find("must be a later layer"),
            std::string::npos);
  EXPECT_NE(error_of("input: {size: 2}\nlayers: [{name: a, type: dense, size: 2, "
                     "from: [{layer: input, slice: [1, 5]}]}]\n"
                     "output: {layer: a, coding: [{lo: 0, hi: 1, neurons: 2}]}")
                .find("slice [1, 5) is outside"),
            std::string::npos);
  EXPECT_NE(error_of("input: {size: 2}\nlayers: [{name: a, type: dense, size: 2, "
                     "from: [{layer: input, sign: positive}]}]\n"
                     "output: {layer: a, coding: [{lo: 0, hi: 1, neurons: 2}]}")
                .find("key 'layers[0].from[0].sign' must be one of [free, excitatory, inhibitory]"),
            std::string::npos);
}

TEST(SnnDescription, PresetsAreData) {
  struct P {
    const char* file;
    long in, out;
    int T;
  };
  for (auto p : {P{"cerebellum_compact", 210, 96, 50}, P{"cerebellum_paper", 910, 540, 50},
                 P{"pfc_predict_compact", 192, 144, 20}, P{"pfc_predict_paper", 3240, 648, 50}}) {
    const auto d = load_description(presets_dir() + "/" + p.file + ".yaml");
    EXPECT_EQ(d.layers[0].neurons(), p.in) << p.file;
    EXPECT_EQ(d.output_layer().neurons(), p.out) << p.file;
    EXPECT_EQ(d.steps, p.T) << p.file;
  }
  const auto d = load_description(presets_dir() + "/cerebellum_paper.yaml");
  EXPECT_EQ(d.layers[d.index_of("gc")].neurons(), 1500);
  EXPECT_EQ(d.layers[d.index_of("dcn")].from[1].sign, Sign::inhibitory);
  const auto q = load_description(presets_dir() + "/pfc_predict_paper.yaml");
  EXPECT_EQ(q.layers[q.index_of("lsm")].neurons(), 343);
}

TEST(SnnLif, IterativeDynamics) {
  // w = 0.45, k_r = 0.2, V_th = 0.5, input spike every step: U = .45, .54 (spike), .45, .54 ...
  Network net(desc_from_yaml(one_neuron(0.45)));
  InferenceSession s(net);
  const Raster in = Raster::Ones(1, 50);
  EXPECT_EQ(s.run(in)[0], 25);
  auto ws = net.make_workspace();
  EXPECT_EQ(net.forward_counts({in}, 0, 1, *ws)(0, 0), 25);
  // w = 0.3: U -> 0.3 / (1 - 0.2) = 0.375 < V_th, never fires.
  Network quiet(desc_from_yaml(one_neuron(0.3)));
  EXPECT_EQ(InferenceSession(quiet).run(in)[0], 0);
  // w = 0.5 reaches V_th (H(0) = 1) at every step.
  Network every(desc_from_yaml(one_neuron(0.5)));
  EXPECT_EQ(InferenceSession(every).run(in)[0], 50);
}

TEST(SnnNetwork, SignConstraintsHoldForAnyParameters) {
  const auto d = load_description(presets_dir() + "/cerebellum_compact.yaml");
  Network net(d);
  Vector p = Vector::Random(net.parameters().size());  // arbitrary signs
  net.set_parameters(p);
  const int dcn = d.index_of("dcn");
  EXPECT_GE(net.weight(dcn, 0).minCoeff(), 0.0f);  // MF -> DCN excitatory
  EXPECT_LE(net.weight(dcn, 1).maxCoeff(), 0.0f);  // PC -> DCN inhibitory
  EXPECT_GT(net.weight(dcn, 0).maxCoeff(), 0.0f);
  EXPECT_LT(net.weight(dcn, 1).minCoeff(), 0.0f);
}

TEST(SnnNetwork, GateSilencesItsBlockWhenRIsLarge) {
  const auto d = load_description(presets_dir() + "/cerebellum_compact.yaml");
  Network net(d);
  InferenceSession s(net);
  auto in = [&](double r) {
    return net.encode_input({r, 0.3, 1.2, 400, 10, -20, 30});
  };
  s.run(in(1500));  // far: r > s_T
  auto st = s.stats();
  EXPECT_GT(st[d.index_of("gate")].spikes, 40);
  for (const char* blk : {"mf", "gc", "pc", "dcn"}) EXPECT_EQ(st[d.index_of(blk)].spikes, 0) << blk;
  s.run(in(200));  // intruding: the gate stays silent and the block runs
  st = s.stats();
  EXPECT_EQ(st[d.index_of("gate")].spikes, 0);
  EXPECT_GT(st[d.index_of("mf")].spikes, 0);
}

TEST(SnnLsm, ReservoirStructure) {
  const auto d = load_description(presets_dir() + "/pfc_predict_paper.yaml");
  Network a(d);
  const int k = d.index_of("lsm");
  const Matrix& W = a.recurrent(k);
  ASSERT_EQ(W.rows(), 343);
  int inhibitory = 0, excitatory = 0;
  for (long j = 0; j < W.cols(); ++j) {
    const bool neg = (W.col(j).array() < 0).any(), pos = (W.col(j).array() > 0).any();
    EXPECT_FALSE(neg && pos) << "presynaptic neuron " << j << " has mixed signs";
    inhibitory += neg;
    excitatory += pos;
  }
  EXPECT_NEAR(inhibitory / 343.0, 0.2, 0.03);  // 69 of 343 are inhibitory
  EXPECT_EQ(W.diagonal().cwiseAbs().sum(), 0.0f);
  // Connection probability falls with distance: neighbours connect far more often.
  int near = 0, near_n = 0, far = 0, far_n = 0;
  for (long i = 0; i < 343; ++i)
    for (long j = 0; j < 343; ++j) {
      if (i == j) continue;
      const long dx = i % 7 - j % 7, dy = (i / 7) % 7 - (j / 7) % 7, dz = i / 49 - j / 49;
      const long d2 = dx * dx + dy * dy + dz * dz;
      if (d2 == 1) near_n++, near += W(i, j) != 0;
      if (d2 >= 16) far_n++, far += W(i, j) != 0;
    }
  EXPECT_GT(double(near) / near_n, 0.15);
  EXPECT_LT(double(far) / far_n, 0.01);
  // Seeded: same seed, same reservoir; another seed, another one.
  Network b(d);
  EXPECT_EQ(a.fixed_weights(), b.fixed_weights());
  auto j = d.source;
  j["layers"][0]["seed"] = 7;
  Network c(parse_description(j));
  EXPECT_NE(a.fixed_weights(), c.fixed_weights());
  EXPECT_EQ(a.parameters(), c.parameters());  // trainable init depends on the network seed only
}

TEST(SnnConv, ShapesAndCost) {
  const auto d = desc_from_yaml(R"(
T: 10
input: {shape: [8, 20, 20]}
layers:
  - {name: c1, type: conv2d, channels: 16, kernel: 5, stride: 2, padding: 2}
  - {name: p1, type: avgpool2d, kernel: 2}
  - {name: c2, type: conv2d, channels: 4, kernel: 3, padding: 1}
  - {name: fc, type: dense, size: 6}
output: {layer: fc, coding: [{lo: 0, hi: 1, neurons: 6}]}
)");
  EXPECT_EQ(d.layers[1].shape, (std::vector<int>{16, 10, 10}));
  EXPECT_EQ(d.layers[2].shape, (std::vector<int>{16, 5, 5}));
  EXPECT_EQ(d.layers[3].shape, (std::vector<int>{4, 5, 5}));
  EXPECT_DOUBLE_EQ(cost_model(d, 1), 100.0 * 25 * 8 * 16 * 10);          // eq. 6
  EXPECT_DOUBLE_EQ(cost_model(d, 4), ((100.0 * 6 + 6) + 100) * 10);     // eq. 5
}

TEST(SnnConv, ConvolutionMatchesDirectSum) {
  // With T = 1 and a tiny V_th a neuron spikes iff its current (the convolution) is >= V_th, so
  // the spikes of both paths are checked against a direct convolution sum.
  const auto d = desc_from_yaml(R"(
T: 1
input: {shape: [2, 5, 6]}
layers:
  - {name: c, type: conv2d, channels: 3, kernel: 3, stride: 2, padding: 1, v_th: 0.001, bias: false}
output: {layer: c, coding: [{lo: 0, hi: 1, neurons: 27}]}
)");
  Network net(d);
  const Raster in = random_rasters(60, 1, 1, 0.5, 4)[0];
  InferenceSession s(net);
  const Vector counts = s.run(in);
  auto ws = net.make_workspace();
  const Matrix batch = net.forward_counts({in}, 0, 1, *ws);
  const Matrix& W = net.weight(1, 0);
  for (int o = 0; o < 3; ++o)
    for (int yo = 0; yo < 3; ++yo)
      for (int xo = 0; xo < 3; ++xo) {
        double acc = 0;
        for (int c = 0; c < 2; ++c)
          for (int ky = 0; ky < 3; ++ky)
            for (int kx = 0; kx < 3; ++kx) {
              const int y = yo * 2 - 1 + ky, x = xo * 2 - 1 + kx;
              if (y < 0 || y >= 5 || x < 0 || x >= 6) continue;
              acc += W(o, (c * 3 + ky) * 3 + kx) * in((c * 5 + y) * 6 + x, 0);
            }
        const long idx = (o * 3 + yo) * 3 + xo;
        EXPECT_EQ(counts[idx], acc >= 0.001 ? 1 : 0) << idx;
        EXPECT_EQ(batch(idx, 0), counts[idx]) << idx;
      }
}

TEST(SnnInference, SparsePathMatchesBatchPathAndCountsSynops) {
  const auto d = desc_from_yaml(R"(
T: 20
seed: 5
defaults: {init_gain: 2.0}
input: {shape: [2, 6, 6]}
layers:
  - {name: c1, type: conv2d, channels: 4, kernel: 3, padding: 1}
  - {name: p1, type: avgpool2d, kernel: 2}
  - {name: r, type: lsm, grid: [3, 3, 2], from: p1, input_gain: 3.0, seed: 3}
  - {name: g, type: gate, size: 1, from: r, inhibits: [h]}
  - {name: h, type: dense, size: 12, from: [r, {layer: input, slice: [10, 40], sign: excitatory}]}
  - {name: o, type: dense, size: 8, from: [{layer: h, sign: inhibitory}, r], bias_init: 0.4}
output: {layer: o, coding: [{lo: 0, hi: 1, neurons: 4}, {lo: -1, hi: 1, neurons: 4}]}
)");
  Network net(d);
  auto ws = net.make_workspace();
  const auto in = random_rasters(72, 20, 6, 0.3, 11);
  const Matrix batch = net.forward_counts(in, 0, in.size(), *ws);
  InferenceSession s(net);
  long total_spikes = 0;
  for (size_t i = 0; i < in.size(); ++i) {
    const Vector c = s.run(in[i]);
    EXPECT_EQ((c - batch.col(long(i))).cwiseAbs().maxCoeff(), 0.0f) << "sample " << i;
    const auto& st = s.stats();
    // Dense synops: every spike of a source neuron touches one weight per target neuron.
    const long expected_o = st[d.index_of("h")].spikes * 8 + st[d.index_of("r")].spikes * 8;
    EXPECT_EQ(st[d.index_of("o")].synops, expected_o);
    for (const auto& l : st) {
      EXPECT_GE(l.firing_rate, 0.0);
      EXPECT_LE(l.firing_rate, l.type == "avgpool2d" ? 1.0 : 1.0);
      total_spikes += l.spikes;
    }
  }
  EXPECT_GT(total_spikes, 0);
  EXPECT_THROW(s.run(Raster::Zero(5, 20)), std::invalid_argument);
}

TEST(SnnInference, SpikesOfTheLastRunAreTheCountsAndStatsEventByEvent) {
  // Fig. 13's rasters come from spikes(): per output neuron they must add up to run()'s counts,
  // per layer to stats()' spikes, each within the window and the layer.
  const auto d = desc_from_yaml(R"(
T: 16
seed: 3
defaults: {init_gain: 2.0}
input: {shape: [1, 4, 4]}
layers:
  - {name: c, type: conv2d, channels: 2, kernel: 3, padding: 1}
  - {name: p, type: avgpool2d, kernel: 2}
  - {name: o, type: dense, size: 6, bias_init: 0.3}
output: {layer: o, coding: [{lo: 0, hi: 1, neurons: 6}]}
)");
  Network net(d);
  InferenceSession s(net);
  const Vector counts = s.run(random_rasters(16, 16, 1, 0.4, 5)[0]);
  ASSERT_EQ(s.output_layer(), std::size_t(d.index_of("o")));
  Vector from_spikes = Vector::Zero(counts.size());
  for (const auto& sp : s.spikes(s.output_layer())) from_spikes[sp.neuron] += 1;
  EXPECT_EQ(from_spikes, counts);
  EXPECT_GT(counts.sum(), 0.0f);
  for (std::size_t k = 0; k < s.stats().size(); ++k) {
    const auto sp = s.spikes(k);
    EXPECT_EQ(long(sp.size()), s.stats()[k].spikes) << s.stats()[k].name;
    for (std::size_t i = 0; i < sp.size(); ++i) {
      EXPECT_GE(sp[i].t, 0);
      EXPECT_LT(sp[i].t, 16);
      EXPECT_LT(sp[i].neuron, s.stats()[k].neurons);
      if (i) EXPECT_LE(sp[i - 1].t, sp[i].t);  // step order
    }
  }
  EXPECT_THROW(s.spikes(s.stats().size()), std::out_of_range);
}

TEST(SnnInference, OneColumnRasterMeansEveryStep) {
  const auto d = desc_from_yaml(R"(
T: 12
input: {shape: [1, 4, 4]}
layers:
  - {name: c, type: conv2d, channels: 2, kernel: 3, padding: 1, init_gain: 2.0}
  - {name: o, type: dense, size: 3, init_gain: 2.0}
output: {layer: o, coding: [{lo: 0, hi: 1, neurons: 3}]}
)");
  Network net(d);
  const Raster one = random_rasters(16, 1, 1, 0.5, 9)[0];
  const Raster full = one.replicate(1, 12);
  InferenceSession s(net);
  const Vector a = s.run(one), b = s.run(full);
  EXPECT_EQ(a, b);
  EXPECT_EQ(s.stats()[0].spikes, long(one.sum()) * 12);
}
