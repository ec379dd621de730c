#include "neuroservo/snn/trainer.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <numeric>
#include <random>
#include <stdexcept>
#include <thread>

namespace neuroservo::snn {

std::string dataset_hash(const Dataset& d) {
  std::uint64_t h = 1469598103934665603ull;
  auto mix = [&](const void* p, size_t n) {
    const auto* b = static_cast<const unsigned char*>(p);
    for (size_t i = 0; i < n; ++i) {
      h ^= b[i];
      h *= 1099511628211ull;
    }
  };
  const std::uint64_t n = d.size();
  mix(&n, sizeof n);
  for (size_t i = 0; i < d.size(); ++i) {
    const std::int64_t shp[3] = {d.inputs[i].rows(), d.inputs[i].cols(), d.targets[i].size()};
    mix(shp, sizeof shp);
    mix(d.inputs[i].data(), sizeof(Scalar) * d.inputs[i].size());
    mix(d.targets[i].data(), sizeof(Scalar) * d.targets[i].size());
  }
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

void TrainOptions::validate() const {
  auto bad = [](const std::string& m) { throw std::invalid_argument("TrainOptions: " + m); };
  if (epochs < 0) bad("epochs must be >= 0");
  if (batch_size < 1) bad("batch_size must be >= 1");
  if (!(learning_rate > 0)) bad("learning_rate must be > 0");
  if (std::find(kLrSchedules.begin(), kLrSchedules.end(), lr_schedule) == kLrSchedules.end())
    bad("lr_schedule must be constant or cosine, not '" + lr_schedule + "'");
  if (!(lr_final_share >= 0 && lr_final_share <= 1)) bad("lr_final_share must be in [0, 1]");
  if (!(beta1 >= 0 && beta1 < 1)) bad("beta1 must be in [0, 1)");
  if (!(beta2 >= 0 && beta2 < 1)) bad("beta2 must be in [0, 1)");
  if (!(epsilon > 0)) bad("epsilon must be > 0");
  if (threads < 1 || threads > 64) bad("threads must be in [1, 64]");
  if (chunks < 1 || chunks > 64) bad("chunks must be in [1, 64]");
}

Adam::Adam(long n, double lr, double b1, double b2, double eps)
    : m_(Eigen::VectorXd::Zero(n)), v_(Eigen::VectorXd::Zero(n)), lr_(lr), b1_(b1), b2_(b2),
      eps_(eps) {}

void Adam::step(Vector& p, const Vector& g) {
  if (g.size() != m_.size() || p.size() != m_.size())
    throw std::invalid_argument("Adam::step: size mismatch");
  ++t_;
  const Eigen::VectorXd gd = g.cast<double>();
  m_ = b1_ * m_ + (1 - b1_) * gd;
  v_ = b2_ * v_ + (1 - b2_) * gd.cwiseProduct(gd);
  const double c1 = 1 - std::pow(b1_, double(t_)), c2 = 1 - std::pow(b2_, double(t_));
  p.array() -= (lr_ * (m_.array() / c1) / ((v_.array() / c2).sqrt() + eps_)).cast<Scalar>();
}

void Adam::set_state(const Eigen::VectorXd& m, const Eigen::VectorXd& v, long steps) {
  if (m.size() != m_.size() || v.size() != v_.size() || steps < 0)
    throw std::invalid_argument("Adam::set_state: state does not fit the optimiser (" +
                                std::to_string(m.size()) + " moments for " +
                                std::to_string(m_.size()) + " parameters)");
  m_ = m;
  v_ = v;
  t_ = steps;
}

Trainer::Trainer(Network& net, TrainOptions opt)
    : net_(net),
      opt_((opt.validate(), opt)),
      adam_(net.parameters().size(), opt.learning_rate, opt.beta1, opt.beta2, opt.epsilon),
      shuffle_state_(opt.seed) {
  for (int c = 0; c < opt_.chunks; ++c) ws_.push_back(net_.make_workspace());
}

Trainer::~Trainer() = default;

Trainer::State Trainer::state() const {
  return {adam_.first_moment(), adam_.second_moment(), adam_.steps(), shuffle_state_, epochs_};
}

void Trainer::set_state(const State& s) {
  adam_.set_state(s.adam_m, s.adam_v, s.adam_steps);
  shuffle_state_ = s.shuffle_state;
  epochs_ = s.epochs;
}

double Trainer::train_batch(const Dataset& data, const std::vector<size_t>& idx) {
  if (idx.empty()) throw std::invalid_argument("train_batch: empty batch");
  // Gather the batch contiguously (loss_and_gradient takes ranges).
  std::vector<Raster> in;
  std::vector<Vector> tg;
  in.reserve(idx.size());
  tg.reserve(idx.size());
  for (size_t i : idx) {
    if (i >= data.size()) throw std::invalid_argument("train_batch: sample index out of range");
    in.push_back(data.inputs[i]);
    tg.push_back(data.targets[i]);
  }
  const int chunks = std::min<int>(opt_.chunks, int(idx.size()));
  std::vector<Vector> grads(chunks, Vector::Zero(net_.parameters().size()));
  std::vector<double> losses(chunks, 0.0);
  const double scale = 1.0 / double(idx.size());
  auto work = [&](int c) {
    const size_t b = idx.size() * c / chunks, e = idx.size() * (c + 1) / chunks;
    losses[c] = net_.loss_and_gradient(in, tg, b, e, scale, &grads[c], *ws_[c]);
  };
  const int threads = std::min(opt_.threads, chunks);
  if (threads <= 1) {
    for (int c = 0; c < chunks; ++c) work(c);
  } else {
    std::vector<std::thread> pool;
    for (int w = 0; w < threads; ++w)
      pool.emplace_back([&, w] {
        for (int c = w; c < chunks; c += threads) work(c);
      });
    for (auto& th : pool) th.join();
  }
  Vector g = grads[0];
  double loss = losses[0];
  for (int c = 1; c < chunks; ++c) {
    g += grads[c];
    loss += losses[c];
  }
  Vector p = net_.parameters();
  adam_.step(p, g);
  net_.set_parameters(p);
  return loss / double(idx.size());
}

double TrainOptions::learning_rate_at(long epoch) const {
  if (lr_schedule != "cosine" || epochs <= 0) return learning_rate;
  const double lr_final = lr_final_share * learning_rate;
  const double x = std::clamp(double(epoch) / double(epochs), 0.0, 1.0);
  return lr_final + (learning_rate - lr_final) * 0.5 * (1.0 + std::cos(std::acos(-1.0) * x));
}

double Trainer::train_epoch(const Dataset& data) {
  if (data.size() == 0) throw std::invalid_argument("train_epoch: empty data set");
  adam_.set_learning_rate(opt_.learning_rate_at(epochs_));
  std::vector<size_t> order(data.size());
  std::iota(order.begin(), order.end(), 0);
  std::mt19937_64 rng(shuffle_state_);
  std::shuffle(order.begin(), order.end(), rng);
  shuffle_state_ = rng();
  double total = 0;
  for (size_t b = 0; b < order.size(); b += opt_.batch_size) {
    std::vector<size_t> idx(order.begin() + b,
                            order.begin() + std::min(order.size(), b + opt_.batch_size));
    total += train_batch(data, idx) * double(idx.size());
  }
  ++epochs_;
  return total / double(data.size());
}

double Trainer::evaluate(const Dataset& data) {
  double total = 0;
  for (size_t b = 0; b < data.size(); b += opt_.batch_size) {
    const size_t e = std::min(data.size(), b + opt_.batch_size);
    total += net_.loss_and_gradient(data.inputs, data.targets, b, e, 1.0, nullptr, *ws_[0]);
  }
  return total / double(data.size());
}

}  // namespace neuroservo::snn
