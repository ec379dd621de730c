// Learning checks (small and quick): STBP with the rectangular surrogate, Adam, 2 threads.
#include <gtest/gtest.h>

#include "neuroservo/snn/network.hpp"
#include "neuroservo/snn/trainer.hpp"
#include "snn_test_util.hpp"

#include <cmath>
#include <cstdio>

using namespace neuroservo::snn;
using namespace snn_test;

TEST(SnnLearning, MlpLearnsAPopulationCoded2DFunction) {
  // f(x, y) = x y on [0, 1]^2, both inputs and the output population-coded (20 neurons, T = 50).
  const auto d = desc_from_yaml(R"(
T: 50
seed: 2
input: {size: 40, coding: [{name: x, lo: 0, hi: 1, neurons: 20}, {name: y, lo: 0, hi: 1, neurons: 20}]}
layers:
  - {name: h1, type: dense, size: 64}
  - {name: h2, type: dense, size: 64}
  - {name: out, type: dense, size: 20}
output: {layer: out, coding: [{name: f, lo: 0, hi: 1, neurons: 20}]}
)");
  Network net(d);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0, 1);
  auto make = [&](int n) {
    Dataset s;
    for (int i = 0; i < n; ++i) {
      const double x = u(rng), y = u(rng);
      s.inputs.push_back(net.encode_input({x, y}));
      s.targets.push_back(Vector::Constant(1, Scalar(x * y)));
    }
    return s;
  };
  const Dataset train = make(512), test = make(200);
  TrainOptions o;
  o.batch_size = 32;
  o.learning_rate = 3e-3;
  o.seed = 1;
  Trainer tr(net, o);
  for (int e = 0; e < 25; ++e) tr.train_epoch(train);
  InferenceSession s(net);
  double mae = 0, mae_mean = 0;
  for (size_t i = 0; i < test.size(); ++i) {
    s.run(test.inputs[i]);
    mae += std::abs(s.decoded()[0] - test.targets[i][0]);
    mae_mean += std::abs(0.25 - test.targets[i][0]);
  }
  mae /= double(test.size());
  mae_mean /= double(test.size());
  std::printf("[learning] MLP x*y: test MAE %.4f (predicting the mean: %.4f)\n", mae, mae_mean);
  EXPECT_LT(mae, 0.05);  // stated accuracy: decoded MAE below 5 % of the output range
  EXPECT_LT(mae, 0.3 * mae_mean);
}

TEST(SnnLearning, LsmEnsemblePredictsTrajectoryBetterThanHoldingLastValue) {
  // Synthetic distance trajectories r_t = c + A sin(w t + p), 5 past values -> next q = 3 values.
  const int q = 3, members = 3;
  std::string y = R"(
T: 50
seed: 3
input:
  size: 100
  coding:
)";
  for (int k = 0; k < 5; ++k) y += "    - {lo: 0, hi: 1000, neurons: 20}\n";
  y += R"(layers:
  - {name: lsm, type: lsm, grid: [4, 4, 4], input_gain: 3.0, recurrent_gain: 1.0, seed: SEED}
  - {name: fc, type: dense, size: 128}
  - {name: out, type: dense, size: 60}
output:
  layer: out
  coding:
)";
  for (int j = 0; j < q; ++j) y += "    - {lo: 0, hi: 1000, neurons: 20}\n";
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<std::vector<double>> seq;
  for (int i = 0; i < 800; ++i) {
    const double c = 350 + 300 * u(rng), A = 80 + 170 * u(rng), w = 0.15 + 0.3 * u(rng),
                 p = 6.283 * u(rng);
    std::vector<double> s;
    for (int t = 0; t < 5 + q; ++t) s.push_back(c + A * std::sin(w * t + p));
    seq.push_back(s);
  }
  const size_t n_train = 600;
  std::vector<Network> nets;
  std::vector<Raster> inputs;
  std::vector<Vector> targets;
  for (int m = 0; m < members; ++m) {
    std::string ym = y;
    ym.replace(ym.find("SEED"), 4, std::to_string(100 + m));
    nets.emplace_back(desc_from_yaml(ym));
  }
  for (const auto& s : seq) {
    inputs.push_back(nets[0].encode_input({s[0], s[1], s[2], s[3], s[4]}));
    Vector t(q);
    for (int j = 0; j < q; ++j) t[j] = Scalar(s[5 + j]);
    targets.push_back(t);
  }
  Dataset train{{inputs.begin(), inputs.begin() + n_train}, {targets.begin(), targets.begin() + n_train}};
  for (int m = 0; m < members; ++m) {
    TrainOptions o;
    o.batch_size = 32;
    o.learning_rate = 3e-3;
    o.seed = 1 + m;
    Trainer tr(nets[m], o);
    for (int e = 0; e < 10; ++e) tr.train_epoch(train);
  }
  double se = 0, se_hold = 0;
  std::vector<InferenceSession> sessions;
  for (auto& n : nets) sessions.emplace_back(n);
  for (size_t i = n_train; i < seq.size(); ++i) {
    std::vector<double> mean(q, 0.0);
    for (auto& s : sessions) {
      s.run(inputs[i]);
      const auto v = s.decoded();
      for (int j = 0; j < q; ++j) mean[j] += v[j] / members;
    }
    for (int j = 0; j < q; ++j) {
      se += std::pow(mean[j] - seq[i][5 + j], 2);
      se_hold += std::pow(seq[i][4] - seq[i][5 + j], 2);
    }
  }
  const double n = double(seq.size() - n_train) * q;
  std::printf("[learning] LSM ensemble (%d members): RMSE %.1f um, hold-last RMSE %.1f um\n",
              members, std::sqrt(se / n), std::sqrt(se_hold / n));
  EXPECT_LT(se, 0.7 * se_hold);
}
