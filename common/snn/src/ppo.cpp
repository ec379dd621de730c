#include "neuroservo/snn/ppo.hpp"

#include "checkpoint_file.hpp"


#include <algorithm>
#include <cstring>
#include <cmath>
#include <numeric>
#include <random>
#include <stdexcept>
#include <thread>

namespace neuroservo::snn {

const io::Table<PpoParams>& PpoParams::table() {
  using P = PpoParams;
  static const io::Table<P> t{
      "ppo",
      {{&P::gamma, {"gamma", io::in(0, 1), "", "discount per control step"}},
       {&P::lambda, {"lambda", io::in(0, 1), "", "GAE lambda"}},
       {&P::clip, {"clip", io::in(0, 1, true, true), "", "epsilon of the clipped ratio"}},
       {&P::epochs, {"epochs", io::in(1, 100), "", "passes over an iteration's samples"}},
       {&P::minibatch, {"minibatch", io::in(1, 65536), "", "samples per Adam step"}},
       {&P::actor_lr, {"actor_lr", io::positive(), "", "Adam rate of the actor and its log-std"}},
       {&P::critic_lr, {"critic_lr", io::positive(), "", "Adam rate of the critic"}},
       {&P::init_std, {"init_std", io::positive(), "action units", "initial sigma of an action"}},
       {&P::min_std, {"min_std", io::positive(), "action units", "smallest sigma"}},
       {&P::entropy, {"entropy", io::non_negative(), "", "entropy bonus weight"}},
       {&P::critic_hidden, {"critic_hidden", io::in(1, 4096), "", "critic hidden width"}},
       {&P::chunks, {"chunks", io::in(1, 64), "", "fixed pieces of a minibatch"}},
       {&P::threads, {"threads", io::in(1, 64), "", "worker threads"}}}};
  return t;
}

void PpoParams::validate(const std::string& where) const { table().check(*this, where); }

// ---- Mlp ------------------------------------------------------------------------------------

Mlp::Mlp(int in, std::vector<int> hidden, std::uint64_t seed) : in_(in) {
  if (in < 1) throw std::invalid_argument("Mlp: inputs must be >= 1");
  sizes_.push_back(in);
  for (int h : hidden) {
    if (h < 1) throw std::invalid_argument("Mlp: hidden widths must be >= 1");
    sizes_.push_back(h);
  }
  sizes_.push_back(1);
  long n = 0;
  for (size_t l = 0; l + 1 < sizes_.size(); ++l) n += long(sizes_[l + 1]) * (sizes_[l] + 1);
  p_ = Vector::Zero(n);
  std::mt19937_64 rng(seed);
  long off = 0;
  for (size_t l = 0; l + 1 < sizes_.size(); ++l) {
    const int a = sizes_[l], b = sizes_[l + 1];
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    const double lim = std::sqrt(6.0 / double(a + b)) * (l + 2 == sizes_.size() ? 0.1 : 1.0);
    for (long i = 0; i < long(a) * b; ++i) p_[off + i] = Scalar(lim * u(rng));
    off += long(a) * b + b;  // weights (b x a, column-major), then b biases (0)
  }
}

void Mlp::set_parameters(const Vector& p) {
  if (p.size() != p_.size())
    throw std::invalid_argument("Mlp::set_parameters: expected " + std::to_string(p_.size()) +
                                " values, got " + std::to_string(p.size()));
  p_ = p;
}

namespace {

/// Activations of every layer (a[0] = X); hidden layers tanh, the last linear.
std::vector<Eigen::MatrixXd> mlp_forward(const std::vector<int>& sizes, const Vector& p,
                                         const Eigen::MatrixXd& X) {
  std::vector<Eigen::MatrixXd> a{X};
  long off = 0;
  for (size_t l = 0; l + 1 < sizes.size(); ++l) {
    const int in = sizes[l], out = sizes[l + 1];
    const Eigen::MatrixXd W =
        Eigen::Map<const Matrix>(p.data() + off, out, in).cast<double>();
    const Eigen::VectorXd bias = p.segment(off + long(in) * out, out).cast<double>();
    Eigen::MatrixXd z = (W * a.back()).colwise() + bias;
    if (l + 2 < sizes.size()) z = z.array().tanh().matrix();
    a.push_back(std::move(z));
    off += long(in) * out + out;
  }
  return a;
}

}  // namespace

Eigen::VectorXd Mlp::forward(const Eigen::MatrixXd& X) const {
  if (X.rows() != in_) throw std::invalid_argument("Mlp::forward: wrong input size");
  return mlp_forward(sizes_, p_, X).back().row(0).transpose();
}

double Mlp::squared_error(const Eigen::MatrixXd& X, const Eigen::VectorXd& y, double scale,
                          Vector* grad) const {
  if (X.rows() != in_ || y.size() != X.cols())
    throw std::invalid_argument("Mlp::squared_error: wrong input or target size");
  const auto a = mlp_forward(sizes_, p_, X);
  const Eigen::RowVectorXd e = a.back().row(0) - y.transpose();
  const double loss = 0.5 * e.squaredNorm();
  if (!grad) return loss;
  Eigen::MatrixXd delta = scale * e;  // d loss / d z of the last layer (1 x N)
  std::vector<long> offs;
  long off = 0;
  for (size_t l = 0; l + 1 < sizes_.size(); ++l) {
    offs.push_back(off);
    off += long(sizes_[l]) * sizes_[l + 1] + sizes_[l + 1];
  }
  for (size_t l = sizes_.size() - 1; l-- > 0;) {
    const int in = sizes_[l], out = sizes_[l + 1];
    Eigen::Map<Matrix> gW(grad->data() + offs[l], out, in);
    gW += (delta * a[l].transpose()).cast<Scalar>();
    grad->segment(offs[l] + long(in) * out, out) += delta.rowwise().sum().cast<Scalar>();
    if (l == 0) break;
    const Eigen::MatrixXd W = Eigen::Map<const Matrix>(p_.data() + offs[l], out, in).cast<double>();
    delta = ((W.transpose() * delta).array() * (1.0 - a[l].array().square())).matrix();
  }
  return loss;
}

// ---- GAE, Gaussian ----------------------------------------------------------------------------

std::pair<Eigen::VectorXd, Eigen::VectorXd> gae(const Eigen::VectorXd& r,
                                                const Eigen::VectorXd& v, double last_value,
                                                double gamma, double lambda) {
  if (r.size() != v.size()) throw std::invalid_argument("gae: rewards and values differ in size");
  const long n = r.size();
  Eigen::VectorXd adv(n);
  double next_v = last_value, run = 0.0;
  for (long t = n - 1; t >= 0; --t) {
    const double delta = r[t] + gamma * next_v - v[t];
    run = delta + gamma * lambda * run;
    adv[t] = run;
    next_v = v[t];
  }
  return {adv, adv + v};
}

double gaussian_log_prob(const Eigen::VectorXd& a, const Eigen::VectorXd& mu,
                         const Eigen::VectorXd& log_std) {
  const double half_log_2pi = 0.5 * std::log(2.0 * std::acos(-1.0));
  double lp = 0.0;
  for (long i = 0; i < a.size(); ++i) {
    const double z = (a[i] - mu[i]) / std::exp(log_std[i]);
    lp += -0.5 * z * z - log_std[i] - half_log_2pi;
  }
  return lp;
}

// ---- PpoLearner -----------------------------------------------------------------------------

PpoLearner::PpoLearner(Network& actor, Eigen::MatrixXd mean_map, Eigen::VectorXd aux_weight,
                       Mlp& critic, PpoParams params)
    : actor_(actor),
      mean_map_(std::move(mean_map)),
      aux_weight_(std::move(aux_weight)),
      critic_(critic),
      p_((params.validate(), params)),
      log_std_(Vector::Constant(mean_map_.rows(), Scalar(std::log(params.init_std)))),
      actor_adam_(actor.parameters().size(), params.actor_lr, 0.9, 0.999, 1e-8),
      std_adam_(mean_map_.rows(), params.actor_lr, 0.9, 0.999, 1e-8),
      critic_adam_(critic.parameters().size(), params.critic_lr, 0.9, 0.999, 1e-8) {
  const long J = long(actor.description().output_coding.size());
  if (mean_map_.cols() != J || aux_weight_.size() != J)
    throw std::invalid_argument("PpoLearner: mean_map has " + std::to_string(mean_map_.cols()) +
                                " columns and aux_weight " + std::to_string(aux_weight_.size()) +
                                " entries; the actor has " + std::to_string(J) + " outputs");
  for (int c = 0; c < p_.chunks; ++c) ws_.push_back(actor_.make_workspace());
}

PpoLearner::~PpoLearner() = default;

Eigen::VectorXd PpoLearner::mean(const std::vector<double>& decoded) const {
  return mean_map_ * Eigen::Map<const Eigen::VectorXd>(decoded.data(), long(decoded.size()));
}

PpoLearner::State PpoLearner::state() const {
  return {log_std(),
          actor_adam_.first_moment(), actor_adam_.second_moment(),
          std_adam_.first_moment(), std_adam_.second_moment(),
          critic_adam_.first_moment(), critic_adam_.second_moment(),
          actor_adam_.steps(), std_adam_.steps(), critic_adam_.steps()};
}

void PpoLearner::set_state(const State& s) {
  if (s.log_std.size() != log_std_.size())
    throw std::invalid_argument("PpoLearner::set_state: " + std::to_string(s.log_std.size()) +
                                " log-stds for " + std::to_string(log_std_.size()) + " actions");
  log_std_ = s.log_std.cast<Scalar>();
  actor_adam_.set_state(s.actor_m, s.actor_v, s.actor_steps);
  std_adam_.set_state(s.std_m, s.std_v, s.std_steps);
  critic_adam_.set_state(s.critic_m, s.critic_v, s.critic_steps);
}

namespace {

/// f(c, begin, end) on the chunks of [0, n), on up to `threads` threads; chunk c always covers
/// the same samples, so sums in chunk order do not depend on the thread count.
template <class F>
void for_chunks(size_t n, int chunks, int threads, F&& f) {
  chunks = std::max(1, std::min<int>(chunks, int(n)));
  auto work = [&](int c) { f(c, n * c / chunks, n * (c + 1) / chunks); };
  threads = std::min(threads, chunks);
  if (threads <= 1) {
    for (int c = 0; c < chunks; ++c) work(c);
    return;
  }
  std::vector<std::thread> pool;
  for (int w = 0; w < threads; ++w)
    pool.emplace_back([&, w] {
      for (int c = w; c < chunks; c += threads) work(c);
    });
  for (auto& t : pool) t.join();
}

}  // namespace

Eigen::MatrixXd PpoLearner::batched_means(const PpoBatch& b) {
  Eigen::MatrixXd mu(mean_map_.rows(), long(b.size()));
  const size_t B = 256;
  for (size_t s = 0; s < b.size(); s += B) {
    const size_t e = std::min(b.size(), s + B);
    const Matrix counts = actor_.forward_counts(b.inputs, s, e, *ws_[0]);
    for (size_t i = s; i < e; ++i)
      mu.col(long(i)) = mean(actor_.decode_output(counts.col(long(i - s))));
  }
  return mu;
}

void PpoLearner::actor_step(const PpoBatch& b, const std::vector<size_t>& idx,
                              const Eigen::VectorXd& logp_old, const Eigen::VectorXd& adv,
                              PpoStats& acc) {
  std::vector<Raster> in;
  for (size_t i : idx) in.push_back(b.inputs[i]);
  const int chunks = std::max(1, std::min<int>(p_.chunks, int(idx.size())));
  std::vector<Vector> grads(chunks, Vector::Zero(actor_.parameters().size()));
  std::vector<Eigen::VectorXd> dstd(chunks, Eigen::VectorXd::Zero(log_std_.size()));
  std::vector<PpoStats> st(chunks);
  const Eigen::VectorXd ls = log_std(), var = (2.0 * ls).array().exp();
  const double n = double(idx.size()), eps = p_.clip;
  const auto& cod = actor_.description().output_coding;
  for_chunks(idx.size(), p_.chunks, p_.threads, [&](int c, size_t s, size_t e) {
    const Network::DecodedLoss loss = [&](const Eigen::MatrixXd& v, Eigen::MatrixXd& dv) {
      double total = 0;
      for (long k = 0; k < v.cols(); ++k) {
        const size_t i = idx[s + size_t(k)];
        const Eigen::VectorXd mu = mean_map_ * v.col(k), a = b.actions.col(long(i));
        const double lp = gaussian_log_prob(a, mu, ls), ratio = std::exp(lp - logp_old[long(i)]);
        const double A = adv[long(i)];
        const bool clipped = (A >= 0 && ratio > 1 + eps) || (A < 0 && ratio < 1 - eps);
        const double surrogate = std::min(ratio * A, std::clamp(ratio, 1 - eps, 1 + eps) * A);
        total += -surrogate / n;
        st[c].policy_loss += -surrogate / n;
        st[c].approx_kl += (logp_old[long(i)] - lp) / n;
        st[c].clip_fraction += clipped ? 1.0 / n : 0.0;
        // d(−surrogate)/d log π = −ratio A where the ratio is not clipped, else 0.
        const double g = clipped ? 0.0 : -ratio * A / n;
        const Eigen::VectorXd z = (a - mu).cwiseQuotient(var);
        dv.col(k) = mean_map_.transpose() * (g * z);  // d log π / d μ = (a − μ)/σ²
        dstd[c] += g * ((a - mu).array().square() / var.array() - 1.0).matrix();
        for (long j = 0; j < v.rows(); ++j) {
          if (aux_weight_[j] <= 0) continue;
          const double range = cod[size_t(j)].hi - cod[size_t(j)].lo;
          const double err = (v(j, k) - b.aux_targets(j, long(i))) / range;
          total += aux_weight_[j] * err * err / n;
          st[c].aux_loss += aux_weight_[j] * err * err / n;
          dv(j, k) += 2.0 * aux_weight_[j] * err / range / n;
        }
      }
      return total;
    };
    actor_.decoded_loss_and_gradient(in, s, e, loss, 1.0, &grads[c], *ws_[c]);
  });
  Vector g = grads[0];
  Eigen::VectorXd gs = dstd[0];
  for (int c = 1; c < chunks; ++c) {
    g += grads[c];
    gs += dstd[c];
  }
  for (const PpoStats& s : st) {
    acc.policy_loss += s.policy_loss * n;
    acc.aux_loss += s.aux_loss * n;
    acc.approx_kl += s.approx_kl * n;
    acc.clip_fraction += s.clip_fraction * n;
  }
  gs.array() -= p_.entropy;  // d(−entropy)/d log σ_i = −1 per action
  Vector p = actor_.parameters();
  actor_adam_.step(p, g);
  actor_.set_parameters(p);
  std_adam_.step(log_std_, gs.cast<Scalar>());
  log_std_ = log_std_.cwiseMax(Scalar(std::log(p_.min_std)));
}

PpoStats PpoLearner::update(const PpoBatch& b, std::uint64_t seed) {
  const long N = long(b.size());
  if (N == 0) throw std::invalid_argument("PpoLearner::update: no samples");
  if (b.actions.cols() != N || b.critic_inputs.cols() != N || b.advantages.size() != N ||
      b.returns.size() != N || b.aux_targets.cols() != N)
    throw std::invalid_argument("PpoLearner::update: the batch's columns disagree in number");
  // π_old: the batched path's means before this update (the rollout's own decoded values).
  const Eigen::MatrixXd mu_old = batched_means(b);
  Eigen::VectorXd logp_old(N);
  for (long i = 0; i < N; ++i)
    logp_old[i] = gaussian_log_prob(b.actions.col(i), mu_old.col(i), log_std());
  Eigen::VectorXd adv = b.advantages;
  const double mean = adv.mean();
  const double sd = std::sqrt((adv.array() - mean).square().mean());
  adv = (adv.array() - mean) / (sd + 1e-8);

  std::mt19937_64 rng(seed);
  std::vector<size_t> order(static_cast<size_t>(N));
  std::iota(order.begin(), order.end(), 0);
  PpoStats last;
  for (int ep = 0; ep < p_.epochs; ++ep) {
    std::shuffle(order.begin(), order.end(), rng);
    PpoStats acc;
    for (size_t s = 0; s < order.size(); s += size_t(p_.minibatch)) {
      const std::vector<size_t> idx(order.begin() + long(s),
                                    order.begin() + long(std::min(order.size(), s + size_t(p_.minibatch))));
      actor_step(b, idx, logp_old, adv, acc);
      Eigen::MatrixXd X(b.critic_inputs.rows(), long(idx.size()));
      Eigen::VectorXd y(long(idx.size()));
      for (size_t k = 0; k < idx.size(); ++k) {
        X.col(long(k)) = b.critic_inputs.col(long(idx[k]));
        y[long(k)] = b.returns[long(idx[k])];
      }
      Vector gc = Vector::Zero(critic_.parameters().size());
      acc.value_loss += critic_.squared_error(X, y, 1.0 / double(idx.size()), &gc);
      Vector pc = critic_.parameters();
      critic_adam_.step(pc, gc);
      critic_.set_parameters(pc);
    }
    const double n = double(N);
    last = {acc.policy_loss / n, acc.value_loss / n, acc.aux_loss / n, acc.approx_kl / n,
            acc.clip_fraction / n};
  }
  return last;
}

// ---- checkpoints ------------------------------------------------------------------------------

namespace {

constexpr char kPpoMagic[8] = {'N', 'S', 'P', 'P', 'O', 'C', 'K', 'P'};
constexpr std::uint32_t kPpoVersion = 1;

template <class V>
void put_vec(std::string& s, const V& v) {
  s.append(reinterpret_cast<const char*>(v.data()), sizeof(typename V::Scalar) * size_t(v.size()));
}

}  // namespace

void save_ppo_checkpoint(const std::string& path, const PpoCheckpoint& c) {
  const auto& st = c.state;
  nlohmann::json h = c.header;
  h["sizes"] = {{"actor", c.actor.size()},       {"critic", c.critic.size()},
                {"actions", st.log_std.size()},  {"actor_steps", st.actor_steps},
                {"std_steps", st.std_steps},     {"critic_steps", st.critic_steps}};
  std::string payload;
  put_vec(payload, c.actor);
  put_vec(payload, c.critic);
  for (const Eigen::VectorXd* v : {&st.log_std, &st.actor_m, &st.actor_v, &st.std_m, &st.std_v,
                                   &st.critic_m, &st.critic_v})
    put_vec(payload, *v);
  detail::write_checkpoint_file(path, kPpoMagic, kPpoVersion, h, payload, "PPO checkpoint");
}

PpoCheckpoint load_ppo_checkpoint(const std::string& path) {
  const detail::CheckpointFile file =
      detail::read_checkpoint_file(path, kPpoMagic, kPpoVersion, "PPO checkpoint", "PPO checkpoint");
  PpoCheckpoint c;
  c.header = file.header;
  const auto& z = c.header.at("sizes");
  const long na = z.at("actor"), nc = z.at("critic"), nact = z.at("actions");
  const size_t need =
      sizeof(Scalar) * size_t(na + nc) + sizeof(double) * size_t(nact * 3 + 2 * na + 2 * nc);
  if (file.payload_size != need)
    throw std::runtime_error("PPO checkpoint '" + path + "': size does not fit its header");
  const char* p = file.payload();
  auto take = [&](auto& v, long n) {
    v.resize(n);
    std::memcpy(v.data(), p, sizeof(v[0]) * size_t(n));
    p += sizeof(v[0]) * size_t(n);
  };
  auto& st = c.state;
  take(c.actor, na);
  take(c.critic, nc);
  take(st.log_std, nact);
  take(st.actor_m, na);
  take(st.actor_v, na);
  take(st.std_m, nact);
  take(st.std_v, nact);
  take(st.critic_m, nc);
  take(st.critic_v, nc);
  st.actor_steps = z.at("actor_steps");
  st.std_steps = z.at("std_steps");
  st.critic_steps = z.at("critic_steps");
  return c;
}

}  // namespace neuroservo::snn
