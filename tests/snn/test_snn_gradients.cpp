// STBP gradients against central finite differences. A spiking loss is piecewise constant, so the
// checks run the network in its smooth verification mode (spikes = sigmoid(slope (U - V_th))), in
// which BPTT with the sigmoid surrogate is the exact gradient: this verifies every term of the
// backward pass (leak, reset, recurrence, gates, sign constraints, conv, pooling) for each block.
#include <gtest/gtest.h>

#include "neuroservo/snn/network.hpp"
#include "neuroservo/snn/trainer.hpp"
#include "snn_test_util.hpp"

using namespace neuroservo::snn;
using namespace snn_test;

namespace {

const char* kHead = R"(
T: 6
seed: 3
defaults: {k_r: 0.5, v_th: 0.5, surrogate: sigmoid, surrogate_slope: 3.0, init_gain: 1.5}
)";

struct Block {
  std::string what;
  long offset, size;
};

std::vector<Block> blocks(const Network& net) {
  std::vector<Block> out;
  const auto& d = net.description();
  for (size_t k = 1; k < net.nodes().size(); ++k) {
    const auto& n = net.nodes()[k];
    for (size_t c = 0; c < n.conns.size(); ++c)
      if (n.conns[c].trainable)
        out.push_back({d.layers[k].name + " <- " + d.layers[n.conns[c].src].name,
                       n.conns[c].offset, long(n.conns[c].rows) * n.conns[c].cols});
    if (n.bias_offset >= 0)
      out.push_back({d.layers[k].name + " bias", n.bias_offset,
                     n.type == LayerType::conv2d ? n.co : n.n});
  }
  return out;
}

void check_gradients(const std::string& yaml, long n_in, int samples = 3) {
  Network net(desc_from_yaml(std::string(kHead) + yaml));
  net.set_smooth_forward(true);
  const auto in = random_rasters(n_in, net.steps(), samples, 0.4, 21);
  const auto tg = random_targets(net.description(), samples, 22);
  auto ws = net.make_workspace();
  Vector g = Vector::Zero(net.parameters().size());
  net.loss_and_gradient(in, tg, 0, in.size(), 1.0, &g, *ws);
  ASSERT_TRUE(g.allFinite());
  const Vector p0 = net.parameters();
  std::mt19937 rng(5);
  std::normal_distribution<float> nd;
  for (const auto& b : blocks(net)) {
    Vector dir = Vector::Zero(p0.size());
    for (long i = 0; i < b.size; ++i) dir[b.offset + i] = nd(rng);
    dir /= dir.norm();
    const double eps = 1e-2;
    net.set_parameters(p0 + Scalar(eps) * dir);
    const double lp = net.loss_and_gradient(in, tg, 0, in.size(), 1.0, nullptr, *ws);
    net.set_parameters(p0 - Scalar(eps) * dir);
    const double lm = net.loss_and_gradient(in, tg, 0, in.size(), 1.0, nullptr, *ws);
    net.set_parameters(p0);
    const double fd = (lp - lm) / (2 * eps), an = g.cast<double>().dot(dir.cast<double>());
    EXPECT_NEAR(an, fd, 0.03 * std::abs(fd) + 2e-5) << b.what;
    EXPECT_GT(std::abs(fd), 1e-5) << b.what << ": this block does not affect the loss";
  }
}

}  // namespace

TEST(SnnGradients, Dense) {
  check_gradients(R"(
input: {size: 6}
layers:
  - {name: a, type: dense, size: 5}
  - {name: b, type: dense, size: 4}
output: {layer: b, coding: [{lo: 0, hi: 1, neurons: 2}, {lo: -2, hi: 2, neurons: 2}]}
)",
                  6);
}

TEST(SnnGradients, MultipleSourcesAndSlices) {
  check_gradients(R"(
input: {size: 6}
layers:
  - {name: a, type: dense, size: 5, from: [{layer: input, slice: [0, 4]}]}
  - {name: b, type: dense, size: 4, from: [a, {layer: input, slice: [2, 6]}]}
output: {layer: b, coding: [{lo: 0, hi: 1, neurons: 4}]}
)",
                  6);
}

TEST(SnnGradients, SignConstrained) {
  check_gradients(R"(
input: {size: 6}
layers:
  - {name: a, type: dense, size: 5, from: [{layer: input, sign: excitatory}]}
  - {name: b, type: dense, size: 4, from: [{layer: a, sign: inhibitory}, {layer: input, sign: excitatory}], bias_init: 0.6}
output: {layer: b, coding: [{lo: 0, hi: 1, neurons: 4}]}
)",
                  6);
}

TEST(SnnGradients, ConvAndPool) {
  check_gradients(R"(
input: {shape: [2, 6, 6]}
layers:
  - {name: c1, type: conv2d, channels: 3, kernel: 3, padding: 1}
  - {name: p1, type: avgpool2d, kernel: 2}
  - {name: c2, type: conv2d, channels: 2, kernel: 3, stride: 2, padding: 1, init_gain: 3.0}
  - {name: fc, type: dense, size: 4}
output: {layer: fc, coding: [{lo: 0, hi: 1, neurons: 4}]}
)",
                  72);
}

TEST(SnnGradients, LsmPassesGradientThroughItsRecurrence) {
  check_gradients(R"(
input: {size: 6}
layers:
  - {name: a, type: dense, size: 8}
  - {name: r, type: lsm, grid: [2, 2, 2], lambda: 3.0, recurrent_gain: 3.0, input_gain: 2.0, seed: 4}
  - {name: b, type: dense, size: 4}
output: {layer: b, coding: [{lo: 0, hi: 1, neurons: 4}]}
)",
                  6);
}

TEST(SnnGradients, Gate) {
  check_gradients(R"(
input: {size: 6}
layers:
  - {name: g, type: gate, size: 1, inhibits: [h], strength: 1.0, bias_init: 0.3}
  - {name: h, type: dense, size: 5, bias_init: 0.5}
  - {name: o, type: dense, size: 4}
output: {layer: o, coding: [{lo: 0, hi: 1, neurons: 4}]}
)",
                  6);
}

TEST(SnnGradients, LsmRecurrenceMatters) {
  // Sanity of the check itself: the LSM's recurrent weights change the output.
  const auto d = desc_from_yaml(std::string(kHead) + R"(
input: {size: 6}
layers:
  - {name: r, type: lsm, grid: [2, 2, 2], lambda: 3.0, recurrent_gain: 3.0, input_gain: 2.0}
  - {name: b, type: dense, size: 4}
output: {layer: b, coding: [{lo: 0, hi: 1, neurons: 4}]}
)");
  Network a(d), b(d);
  Vector f = b.fixed_weights();
  f.tail(64).setZero();
  b.set_fixed_weights(f);
  a.set_smooth_forward(true);
  b.set_smooth_forward(true);
  const auto in = random_rasters(6, 6, 2, 0.4, 1);
  const auto tg = random_targets(d, 2, 2);
  auto ws = a.make_workspace();
  EXPECT_NE(a.loss_and_gradient(in, tg, 0, 2, 1, nullptr, *ws),
            b.loss_and_gradient(in, tg, 0, 2, 1, nullptr, *ws));
}

TEST(SnnTraining, DeterministicForASeedWhateverTheThreads) {
  const auto d = desc_from_yaml(R"(
T: 10
input: {size: 8}
layers:
  - {name: a, type: dense, size: 16}
  - {name: b, type: dense, size: 4}
output: {layer: b, coding: [{lo: 0, hi: 1, neurons: 4}]}
)");
  Dataset data;
  data.inputs = random_rasters(8, 10, 40, 0.3, 1);
  data.targets = random_targets(d, 40, 2);
  auto train = [&](int threads, std::uint64_t seed) {
    Network net(d);
    TrainOptions o;
    o.batch_size = 8;
    o.threads = threads;
    o.seed = seed;
    o.learning_rate = 1e-2;
    Trainer tr(net, o);
    for (int e = 0; e < 3; ++e) tr.train_epoch(data);
    return net.parameters();
  };
  const Vector a = train(2, 1), b = train(2, 1), c = train(1, 1), e = train(2, 9);
  EXPECT_EQ(a, b);
  EXPECT_EQ(a, c);
  EXPECT_NE(a, e);
}

TEST(SnnTraining, OptionsValidated) {
  TrainOptions o;
  o.batch_size = 0;
  try {
    o.validate();
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("batch_size"), std::string::npos);
  }
  o = {};
  o.threads = 0;
  EXPECT_THROW(o.validate(), std::invalid_argument);
}

// Network::decoded_loss_and_gradient (the entry point PPO uses): a loss given on the decoded
// values reaches the parameters through the rate decoding and BPTT. Checked against finite
// differences, and against loss_and_gradient for that loss's own squared error.
namespace {
const char* kDecodedNet = R"(
input: {size: 6}
layers:
  - {name: a, type: dense, size: 5}
  - {name: b, type: dense, size: 4}
output: {layer: b, coding: [{lo: 0, hi: 1, neurons: 2}, {lo: -2, hi: 2, neurons: 2}]}
)";
}  // namespace

TEST(SnnGradients, DecodedLossMatchesFiniteDifferences) {
  Network net(desc_from_yaml(std::string(kHead) + kDecodedNet));
  net.set_smooth_forward(true);
  const auto in = random_rasters(6, net.steps(), 3, 0.4, 21);
  // A loss that is not a squared error: sum_b w . v^_b + 0.5 (v^_0b)^3.
  const Network::DecodedLoss loss = [](const Eigen::MatrixXd& v, Eigen::MatrixXd& dv) {
    double l = 0;
    for (long b = 0; b < v.cols(); ++b) {
      l += 0.7 * v(0, b) - 1.3 * v(1, b) + 0.5 * std::pow(v(0, b), 3);
      dv(0, b) = 0.7 + 1.5 * v(0, b) * v(0, b);
      dv(1, b) = -1.3;
    }
    return l;
  };
  auto ws = net.make_workspace();
  Vector g = Vector::Zero(net.parameters().size());
  net.decoded_loss_and_gradient(in, 0, in.size(), loss, 1.0, &g, *ws);
  const Vector p0 = net.parameters();
  std::mt19937 rng(7);
  std::normal_distribution<float> nd;
  for (const auto& b : blocks(net)) {
    Vector dir = Vector::Zero(p0.size());
    for (long i = 0; i < b.size; ++i) dir[b.offset + i] = nd(rng);
    dir /= dir.norm();
    const double eps = 1e-2;
    net.set_parameters(p0 + Scalar(eps) * dir);
    const double lp = net.decoded_loss_and_gradient(in, 0, in.size(), loss, 1.0, nullptr, *ws);
    net.set_parameters(p0 - Scalar(eps) * dir);
    const double lm = net.decoded_loss_and_gradient(in, 0, in.size(), loss, 1.0, nullptr, *ws);
    net.set_parameters(p0);
    const double fd = (lp - lm) / (2 * eps), an = g.cast<double>().dot(dir.cast<double>());
    EXPECT_NEAR(an, fd, 0.03 * std::abs(fd) + 2e-5) << b.what;
    EXPECT_GT(std::abs(fd), 1e-5) << b.what;
  }
}

TEST(SnnGradients, DecodedLossOfTheSquaredErrorIsLossAndGradient) {
  Network net(desc_from_yaml(std::string(kHead) + kDecodedNet));
  const auto in = random_rasters(6, net.steps(), 4, 0.4, 23);
  const auto tg = random_targets(net.description(), 4, 24);
  const auto& cod = net.description().output_coding;
  const Network::DecodedLoss mse = [&](const Eigen::MatrixXd& v, Eigen::MatrixXd& dv) {
    double l = 0;
    const double J = double(cod.size());
    for (long b = 0; b < v.cols(); ++b)
      for (long j = 0; j < v.rows(); ++j) {
        const double range = cod[size_t(j)].hi - cod[size_t(j)].lo;
        const double e = (v(j, b) - tg[size_t(b)][j]) / range;
        l += e * e / J;
        dv(j, b) = 2.0 / J * e / range;
      }
    return l;
  };
  auto ws = net.make_workspace();
  Vector g1 = Vector::Zero(net.parameters().size()), g2 = g1;
  const double l1 = net.loss_and_gradient(in, tg, 0, in.size(), 0.25, &g1, *ws);
  const double l2 = net.decoded_loss_and_gradient(in, 0, in.size(), mse, 0.25, &g2, *ws);
  EXPECT_NEAR(l1, l2, 1e-9 * std::max(1.0, std::abs(l1)));
  ASSERT_GT(g1.norm(), 0.0f);
  EXPECT_LT((g1 - g2).norm(), 1e-5 * g1.norm());
}
