#include "neuroservo/snn/network.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>
#include <stdexcept>

namespace neuroservo::snn {

using Array = Eigen::Array<Scalar, Eigen::Dynamic, Eigen::Dynamic>;

// Layer-major storage: every matrix is n x (T * B); column t * B + b is step t of sample b. All
// layers but the LSM are feed-forward within a step, so a layer's input currents for the whole
// window are one GEMM, and only the LIF recurrence runs step by step.
struct Network::Workspace {
  int B = 0;
  std::vector<Matrix> U, S, dS;
  std::vector<std::vector<Matrix>> dW;
  Matrix rows, drows;
};

namespace {

Scalar uniform_limit(double gain, long fan_in) {
  return Scalar(gain * std::sqrt(3.0 / double(std::max<long>(fan_in, 1))));
}

// im2row: R(p, (c K + ky) K + kx) = x[c, yo s - pad + ky, xo s - pad + kx] (0 outside).
void im2row(const Network::Node& n, const Scalar* x, Matrix& R) {
  const int K = n.k;
  R.setZero(long(n.ho) * n.wo, long(n.ci) * K * K);
  for (int c = 0; c < n.ci; ++c)
    for (int ky = 0; ky < K; ++ky)
      for (int kx = 0; kx < K; ++kx) {
        const long col = (long(c) * K + ky) * K + kx;
        for (int yo = 0; yo < n.ho; ++yo) {
          const int y = yo * n.stride - n.pad + ky;
          if (y < 0 || y >= n.hi) continue;
          for (int xo = 0; xo < n.wo; ++xo) {
            const int xx = xo * n.stride - n.pad + kx;
            if (xx < 0 || xx >= n.wi) continue;
            R(long(yo) * n.wo + xo, col) = x[(long(c) * n.hi + y) * n.wi + xx];
          }
        }
      }
}

void row2im_add(const Network::Node& n, const Matrix& dR, Scalar* dx) {
  const int K = n.k;
  for (int c = 0; c < n.ci; ++c)
    for (int ky = 0; ky < K; ++ky)
      for (int kx = 0; kx < K; ++kx) {
        const long col = (long(c) * K + ky) * K + kx;
        for (int yo = 0; yo < n.ho; ++yo) {
          const int y = yo * n.stride - n.pad + ky;
          if (y < 0 || y >= n.hi) continue;
          for (int xo = 0; xo < n.wo; ++xo) {
            const int xx = xo * n.stride - n.pad + kx;
            if (xx < 0 || xx >= n.wi) continue;
            dx[(long(c) * n.hi + y) * n.wi + xx] += dR(long(yo) * n.wo + xo, col);
          }
        }
      }
}

void pool_forward(const Network::Node& n, const Scalar* x, Scalar* out) {
  const Scalar inv = 1.0f / Scalar(n.k * n.k);
  for (int c = 0; c < n.co; ++c)
    for (int yo = 0; yo < n.ho; ++yo)
      for (int xo = 0; xo < n.wo; ++xo) {
        Scalar s = 0;
        for (int ky = 0; ky < n.k; ++ky)
          for (int kx = 0; kx < n.k; ++kx)
            s += x[(long(c) * n.hi + yo * n.stride + ky) * n.wi + xo * n.stride + kx];
        out[(long(c) * n.ho + yo) * n.wo + xo] = s * inv;
      }
}

void pool_backward(const Network::Node& n, const Scalar* dout, Scalar* dx) {
  const Scalar inv = 1.0f / Scalar(n.k * n.k);
  for (int c = 0; c < n.co; ++c)
    for (int yo = 0; yo < n.ho; ++yo)
      for (int xo = 0; xo < n.wo; ++xo) {
        const Scalar g = dout[(long(c) * n.ho + yo) * n.wo + xo] * inv;
        for (int ky = 0; ky < n.k; ++ky)
          for (int kx = 0; kx < n.k; ++kx)
            dx[(long(c) * n.hi + yo * n.stride + ky) * n.wi + xo * n.stride + kx] += g;
      }
}

Array surrogate_derivative(const LifParams& p, const Array& u, bool smooth) {
  const Array x = u - p.v_th;
  if (smooth || p.surrogate.kind == SurrogateKind::sigmoid) {
    const Array s = (1.0f + (-p.surrogate.slope * x).exp()).inverse();
    return p.surrogate.slope * s * (1.0f - s);
  }
  const Scalar a = p.surrogate.width;
  return (x.abs() < a / 2).select(Array::Constant(x.rows(), x.cols(), 1.0f / a),
                                  Array::Zero(x.rows(), x.cols()));
}

}  // namespace

Network::Network(NetworkDesc desc) : desc_(std::move(desc)) {
  const auto& L = desc_.layers;
  nodes_.resize(L.size());
  long np = 0, nf = 0;
  for (size_t k = 0; k < L.size(); ++k) {
    Node& n = nodes_[k];
    n.type = L[k].type;
    n.n = L[k].neurons();
    n.lif = L[k].lif;
    if (k == 0) continue;
    const auto& s0 = L[desc_.index_of(L[k].from[0].from)].shape;
    n.ci = s0[0];
    n.hi = s0[1];
    n.wi = s0[2];
    n.co = L[k].shape[0];
    n.ho = L[k].shape[1];
    n.wo = L[k].shape[2];
    n.k = L[k].kernel;
    n.stride = L[k].stride;
    n.pad = L[k].padding;
    if (n.type == LayerType::avgpool2d) continue;
    for (const auto& cd : L[k].from) {
      Conn c;
      c.src = desc_.index_of(cd.from);
      c.begin = cd.slice_begin;
      c.end = cd.slice_end;
      c.sign = cd.sign;
      c.trainable = cd.trainable && n.type != LayerType::lsm;
      if (n.type == LayerType::conv2d) {
        c.rows = n.co;
        c.cols = n.ci * n.k * n.k;
      } else {
        c.rows = int(n.n);
        c.cols = c.end - c.begin;
      }
      long& off = c.trainable ? np : nf;
      c.offset = off;
      off += long(c.rows) * c.cols;
      n.conns.push_back(c);
    }
    if (L[k].bias) {
      n.bias_offset = np;
      np += n.type == LayerType::conv2d ? n.co : n.n;
    }
    if (n.type == LayerType::lsm) {
      n.rec_offset = nf;
      nf += n.n * n.n;
    }
    for (const auto& t : L[k].inhibits)
      nodes_[desc_.index_of(t)].gated_by.push_back({int(k), Scalar(L[k].strength)});
  }
  params_ = Vector::Zero(np);
  fixed_ = Vector::Zero(nf);

  // Initialisation: uniform with variance gain^2 / fan_in (fan_in over all of a layer's inputs),
  // magnitudes for sign-constrained blocks, constants where the description fixes them.
  std::mt19937_64 rng(desc_.seed);
  for (size_t k = 1; k < L.size(); ++k) {
    Node& n = nodes_[k];
    if (n.type == LayerType::avgpool2d) continue;
    long fan_in = 0;
    for (const auto& c : n.conns) fan_in += c.cols;
    std::mt19937_64 lsm_rng(L[k].seed);
    for (size_t ci = 0; ci < n.conns.size(); ++ci) {
      const Conn& c = n.conns[ci];
      const auto& cd = L[k].from[ci];
      Scalar* w = (c.trainable ? params_.data() : fixed_.data()) + c.offset;
      const long cnt = long(c.rows) * c.cols;
      if (cd.has_constant) {
        std::fill(w, w + cnt, Scalar(cd.constant));
        continue;
      }
      const double gain = n.type == LayerType::lsm ? L[k].input_gain : cd.init_gain;
      const Scalar a = uniform_limit(gain, fan_in);
      std::uniform_real_distribution<Scalar> u(-a, a);
      auto& g = n.type == LayerType::lsm ? lsm_rng : rng;
      for (long i = 0; i < cnt; ++i) w[i] = c.sign == Sign::free ? u(g) : std::abs(u(g));
    }
    if (n.bias_offset >= 0) {
      const long nb = n.type == LayerType::conv2d ? n.co : n.n;
      params_.segment(n.bias_offset, nb).setConstant(Scalar(L[k].bias_init));
    }
    if (n.type == LayerType::lsm) {
      // Reservoir after Maass, Natschlaeger & Markram (2002): neurons on a 3-D grid, a random
      // inhibitory_fraction of them inhibitory, connection probability C exp(-(D / lambda)^2)
      // with C = 0.3 (EE), 0.2 (EI), 0.4 (IE), 0.1 (II); fixed weights, inhibition twice as strong.
      const auto& G = L[k].grid;
      const long N = n.n;
      std::vector<char> inh(N, 0);
      std::vector<long> idx(N);
      std::iota(idx.begin(), idx.end(), 0);
      std::shuffle(idx.begin(), idx.end(), lsm_rng);
      const long n_inh = std::lround(L[k].inhibitory_fraction * N);
      for (long i = 0; i < n_inh; ++i) inh[idx[i]] = 1;
      Eigen::Map<Matrix> W(fixed_.data() + n.rec_offset, N, N);
      W.setZero();
      std::uniform_real_distribution<double> u01(0.0, 1.0);
      const double lam = L[k].lambda, gain = L[k].recurrent_gain;
      auto pos = [&](long i, int d) {
        return d == 0 ? i % G[0] : d == 1 ? (i / G[0]) % G[1] : i / (long(G[0]) * G[1]);
      };
      for (long post = 0; post < N; ++post)
        for (long pre = 0; pre < N; ++pre) {
          if (pre == post) continue;
          double d2 = 0;
          for (int d = 0; d < 3; ++d) {
            const double dd = double(pos(pre, d) - pos(post, d));
            d2 += dd * dd;
          }
          const double C = inh[pre] ? (inh[post] ? 0.1 : 0.4) : (inh[post] ? 0.2 : 0.3);
          const double p = C * std::exp(-d2 / (lam * lam));
          const double r = u01(lsm_rng), mag = 0.5 + u01(lsm_rng);
          if (r < p) W(post, pre) = Scalar(inh[pre] ? -2.0 * 0.25 * gain * mag : 0.25 * gain * mag);
        }
    }
  }
  sync_weights();
}

Network::~Network() = default;
Network::Network(const Network&) = default;
Network& Network::operator=(const Network&) = default;

long Network::input_size() const { return nodes_[0].n; }
long Network::output_size() const { return nodes_[desc_.index_of(desc_.output)].n; }

void Network::set_parameters(const Vector& p) {
  if (p.size() != params_.size())
    throw std::invalid_argument("Network::set_parameters: expected " +
                                std::to_string(params_.size()) + " values, got " +
                                std::to_string(p.size()));
  params_ = p;
  sync_weights();
}

void Network::set_fixed_weights(const Vector& f) {
  if (f.size() != fixed_.size())
    throw std::invalid_argument("Network::set_fixed_weights: expected " +
                                std::to_string(fixed_.size()) + " values, got " +
                                std::to_string(f.size()));
  fixed_ = f;
  sync_weights();
}

void Network::sync_weights() {
  weff_.assign(nodes_.size(), {});
  wrec_.assign(nodes_.size(), Matrix());
  for (size_t k = 1; k < nodes_.size(); ++k) {
    const Node& n = nodes_[k];
    for (const auto& c : n.conns) {
      const Scalar* w = (c.trainable ? params_.data() : fixed_.data()) + c.offset;
      Eigen::Map<const Matrix> theta(w, c.rows, c.cols);
      if (c.sign == Sign::free)
        weff_[k].push_back(theta);
      else
        weff_[k].push_back((c.sign == Sign::excitatory ? 1.0f : -1.0f) * theta.cwiseAbs());
    }
    if (n.rec_offset >= 0)
      wrec_[k] = Eigen::Map<const Matrix>(fixed_.data() + n.rec_offset, n.n, n.n);
  }
}

Raster Network::encode_input(const std::vector<double>& values) const {
  const auto& cod = desc_.input_coding;
  if (cod.empty()) throw std::invalid_argument("encode_input: the description has no input coding");
  if (values.size() != cod.size())
    throw std::invalid_argument("encode_input: expected " + std::to_string(cod.size()) +
                                " values, got " + std::to_string(values.size()));
  Raster r = Raster::Zero(input_size(), steps());
  int row = 0;
  for (size_t j = 0; j < cod.size(); ++j) {
    PopulationCoder(cod[j].lo, cod[j].hi, cod[j].neurons, steps()).encode_into(values[j], r, row);
    row += cod[j].neurons;
  }
  return r;
}

std::vector<double> Network::decode_output(const Vector& counts) const {
  if (counts.size() != output_size())
    throw std::invalid_argument("decode_output: expected " + std::to_string(output_size()) +
                                " counts, got " + std::to_string(counts.size()));
  std::vector<double> v;
  int row = 0;
  for (const auto& c : desc_.output_coding) {
    PopulationCoder pc(c.lo, c.hi, c.neurons, steps());
    v.push_back(pc.decode_count(counts.segment(row, c.neurons).cast<double>().sum()));
    row += c.neurons;
  }
  return v;
}

Network::WorkspacePtr Network::make_workspace() const { return WorkspacePtr(new Workspace); }
void Network::WorkspaceDeleter::operator()(Workspace* w) const { delete w; }

void Network::forward_window(const std::vector<Raster>& inputs, size_t begin, size_t end,
                             Workspace& ws) const {
  const int T = steps();
  const int B = int(end - begin);
  if (begin >= end || end > inputs.size())
    throw std::invalid_argument("loss_and_gradient: bad sample range");
  const long TB = long(T) * B;
  const size_t K = nodes_.size();
  ws.B = B;
  ws.U.resize(K);
  ws.S.resize(K);
  ws.dS.resize(K);

  // Input spikes.
  Matrix& S0 = ws.S[0];
  S0.resize(nodes_[0].n, TB);
  for (int b = 0; b < B; ++b) {
    const Raster& r = inputs[begin + b];
    if (r.rows() != nodes_[0].n || (r.cols() != 1 && r.cols() != T))
      throw std::invalid_argument("loss_and_gradient: input " + std::to_string(begin + b) +
                                  " is " + std::to_string(r.rows()) + "x" +
                                  std::to_string(r.cols()) + ", expected " +
                                  std::to_string(nodes_[0].n) + "x" + std::to_string(T) +
                                  " (or one column)");
    for (int t = 0; t < T; ++t) S0.col(long(t) * B + b) = r.col(r.cols() == 1 ? 0 : t);
  }

  // ---- forward, layer by layer ----
  for (size_t k = 1; k < K; ++k) {
    const Node& n = nodes_[k];
    Matrix& S = ws.S[k];
    if (n.type == LayerType::avgpool2d) {
      const Matrix& X = ws.S[n.conns.empty() ? desc_.index_of(desc_.layers[k].from[0].from) : 0];
      S.resize(n.n, TB);
      for (long col = 0; col < TB; ++col) pool_forward(n, X.col(col).data(), S.col(col).data());
      continue;
    }
    Matrix& U = ws.U[k];
    U.resize(n.n, TB);
    if (n.type == LayerType::conv2d) {
      const Conn& c = n.conns[0];
      const Matrix& X = ws.S[c.src];
      for (long col = 0; col < TB; ++col) {
        im2row(n, X.col(col).data(), ws.rows);
        Eigen::Map<Matrix> I(U.col(col).data(), long(n.ho) * n.wo, n.co);
        I.noalias() = ws.rows * weff_[k][0].transpose();
        if (n.bias_offset >= 0)
          I.rowwise() += params_.segment(n.bias_offset, n.co).transpose();
      }
    } else {
      if (n.bias_offset >= 0)
        U.colwise() = params_.segment(n.bias_offset, n.n);
      else
        U.setZero();
      for (size_t ci = 0; ci < n.conns.size(); ++ci) {
        const Conn& c = n.conns[ci];
        U.noalias() += weff_[k][ci] * ws.S[c.src].middleRows(c.begin, c.cols);
      }
    }
    for (const auto& [g, str] : n.gated_by)
      U.rowwise() -= str * ws.S[g].colwise().sum();
    S.resize(n.n, TB);
    const Scalar kr = n.lif.k_r, vth = n.lif.v_th, slope = n.lif.surrogate.slope;
    for (int t = 0; t < T; ++t) {
      auto Ut = U.middleCols(long(t) * B, B);
      if (t > 0) {
        if (n.type == LayerType::lsm)
          Ut.noalias() += wrec_[k] * S.middleCols(long(t - 1) * B, B);
        Ut.array() += kr * U.middleCols(long(t - 1) * B, B).array() *
                      (1.0f - S.middleCols(long(t - 1) * B, B).array());
      }
      if (smooth_)
        S.middleCols(long(t) * B, B).array() =
            (1.0f + (-slope * (Ut.array() - vth)).exp()).inverse();
      else
        S.middleCols(long(t) * B, B).array() = (Ut.array() >= vth).template cast<Scalar>();
    }
  }
}

void Network::backward_window(const Matrix& G, Vector* grad, Workspace& ws) const {
  const int T = steps();
  const int B = ws.B;
  const long TB = long(T) * B;
  const size_t K = nodes_.size();
  const int out = desc_.index_of(desc_.output);

  // ---- backward (BPTT), layers in reverse ----
  for (size_t k = 1; k < K; ++k) ws.dS[k].setZero(nodes_[k].n, TB);
  for (int t = 0; t < T; ++t) ws.dS[out].middleCols(long(t) * B, B) += G;
  ws.dW.resize(K);
  for (size_t k = K - 1; k >= 1; --k) {
    const Node& n = nodes_[k];
    Matrix& dS = ws.dS[k];
    if (n.type == LayerType::avgpool2d) {
      const int src = desc_.index_of(desc_.layers[k].from[0].from);
      if (src != 0)
        for (long col = 0; col < TB; ++col)
          pool_backward(n, dS.col(col).data(), ws.dS[src].col(col).data());
      continue;
    }
    const Matrix& U = ws.U[k];
    const Matrix& S = ws.S[k];
    const Scalar kr = n.lif.k_r;
    // dU[t] = (dS[t] - k_r U[t] dU[t+1] + Wrec^T dU[t+1]) h'(U[t]) + k_r (1 - S[t]) dU[t+1];
    // dS is overwritten in place by dU (= dI).
    for (int t = T - 1; t >= 0; --t) {
      auto dSt = dS.middleCols(long(t) * B, B);
      const auto Ut = U.middleCols(long(t) * B, B);
      const auto St = S.middleCols(long(t) * B, B);
      Array carry;
      if (t < T - 1) {
        const auto dUn = dS.middleCols(long(t + 1) * B, B);
        if (n.type == LayerType::lsm) dSt.noalias() += wrec_[k].transpose() * dUn;
        dSt.array() -= kr * Ut.array() * dUn.array();
        carry = kr * (1.0f - St.array()) * dUn.array();
      }
      dSt.array() *= surrogate_derivative(n.lif, Ut.array(), smooth_);
      if (t < T - 1) dSt.array() += carry;
    }
    const Matrix& dI = dS;
    if (n.bias_offset >= 0) {
      if (n.type == LayerType::conv2d) {
        for (long col = 0; col < TB; ++col)
          grad->segment(n.bias_offset, n.co) +=
              Eigen::Map<const Matrix>(dI.col(col).data(), long(n.ho) * n.wo, n.co)
                  .colwise()
                  .sum()
                  .transpose();
      } else {
        grad->segment(n.bias_offset, n.n) += dI.rowwise().sum();
      }
    }
    ws.dW[k].resize(n.conns.size());
    for (size_t ci = 0; ci < n.conns.size(); ++ci) {
      const Conn& c = n.conns[ci];
      const Matrix& X = ws.S[c.src];
      Matrix& dW = ws.dW[k][ci];
      if (n.type == LayerType::conv2d) {
        if (c.trainable) dW.setZero(c.rows, c.cols);
        for (long col = 0; col < TB; ++col) {
          Eigen::Map<const Matrix> dIc(dI.col(col).data(), long(n.ho) * n.wo, n.co);
          im2row(n, X.col(col).data(), ws.rows);
          if (c.trainable) dW.noalias() += dIc.transpose() * ws.rows;
          if (c.src != 0) {
            ws.drows.noalias() = dIc * weff_[k][ci];
            row2im_add(n, ws.drows, ws.dS[c.src].col(col).data());
          }
        }
      } else {
        if (c.trainable) dW.noalias() = dI * X.middleRows(c.begin, c.cols).transpose();
        if (c.src != 0)
          ws.dS[c.src].middleRows(c.begin, c.cols).noalias() += weff_[k][ci].transpose() * dI;
      }
      if (!c.trainable) continue;
      Eigen::Map<Matrix> g(grad->data() + c.offset, c.rows, c.cols);
      if (c.sign == Sign::free) {
        g += dW;
      } else {
        Eigen::Map<const Matrix> theta(params_.data() + c.offset, c.rows, c.cols);
        const Scalar s = c.sign == Sign::excitatory ? 1.0f : -1.0f;
        g.array() += s * dW.array() * theta.array().sign();
      }
    }
    for (const auto& [g, str] : n.gated_by)
      ws.dS[g].rowwise() -= str * dI.colwise().sum();
  }
}


Matrix Network::window_counts(const Workspace& ws) const {
  const Matrix& So = ws.S[desc_.index_of(desc_.output)];
  Matrix counts = Matrix::Zero(So.rows(), ws.B);
  for (int t = 0; t < steps(); ++t) counts += So.middleCols(long(t) * ws.B, ws.B);
  return counts;
}

double Network::loss_and_gradient(const std::vector<Raster>& inputs,
                                  const std::vector<Vector>& targets, size_t begin, size_t end,
                                  double scale, Vector* grad, Workspace& ws) const {
  if (begin >= end || end > inputs.size())
    throw std::invalid_argument("loss_and_gradient: bad sample range");
  if (targets.size() < end) throw std::invalid_argument("loss_and_gradient: too few targets");
  if (grad && grad->size() != params_.size())
    throw std::invalid_argument("loss_and_gradient: grad has the wrong size");
  forward_window(inputs, begin, end, ws);
  const int T = steps();
  const int B = int(end - begin);
  // ---- loss on decoded outputs ----
  const Matrix counts = window_counts(ws);
  const Matrix& So = ws.S[desc_.index_of(desc_.output)];
  const auto& cod = desc_.output_coding;
  const double J = double(cod.size());
  Matrix G(So.rows(), B);  // d loss / d S_out, the same at every step
  double loss = 0;
  for (int b = 0; b < B; ++b) {
    const Vector& y = targets[begin + b];
    if (y.size() != long(cod.size()))
      throw std::invalid_argument("loss_and_gradient: target " + std::to_string(begin + b) +
                                  " has " + std::to_string(y.size()) + " values, expected " +
                                  std::to_string(cod.size()));
    int row = 0;
    for (size_t j = 0; j < cod.size(); ++j) {
      const double range = cod[j].hi - cod[j].lo, delta = range / (double(cod[j].neurons) * T);
      const double vhat = cod[j].lo + delta * counts.col(b).segment(row, cod[j].neurons).sum();
      const double e = (vhat - y[j]) / range;
      loss += e * e / J;
      G.col(b).segment(row, cod[j].neurons).setConstant(Scalar(scale * 2.0 / J * e / range * delta));
      row += cod[j].neurons;
    }
  }
  if (grad) backward_window(G, grad, ws);
  return loss;
}

double Network::decoded_loss_and_gradient(const std::vector<Raster>& inputs, size_t begin,
                                          size_t end, const DecodedLoss& loss, double scale,
                                          Vector* grad, Workspace& ws) const {
  if (grad && grad->size() != params_.size())
    throw std::invalid_argument("decoded_loss_and_gradient: grad has the wrong size");
  forward_window(inputs, begin, end, ws);
  const Matrix counts = window_counts(ws);
  const auto& cod = desc_.output_coding;
  const int B = ws.B;
  Eigen::MatrixXd decoded(long(cod.size()), B);
  for (int b = 0; b < B; ++b) {
    const std::vector<double> v = decode_output(counts.col(b));
    for (size_t j = 0; j < cod.size(); ++j) decoded(long(j), b) = v[j];
  }
  Eigen::MatrixXd d_decoded = Eigen::MatrixXd::Zero(decoded.rows(), B);
  const double value = loss(decoded, d_decoded);
  if (!grad) return value;
  if (d_decoded.rows() != decoded.rows() || d_decoded.cols() != B)
    throw std::invalid_argument("decoded_loss_and_gradient: the loss resized its gradient");
  // v^_j = lo_j + Δ_j Σ_t Σ_{i in j} S_i[t]: d loss / d S_i[t] = Δ_j d loss / d v^_j, every step.
  Matrix G(counts.rows(), B);
  for (int b = 0; b < B; ++b) {
    int row = 0;
    for (size_t j = 0; j < cod.size(); ++j) {
      const double dlt = (cod[j].hi - cod[j].lo) / (double(cod[j].neurons) * steps());
      G.col(b).segment(row, cod[j].neurons).setConstant(Scalar(scale * dlt * d_decoded(long(j), b)));
      row += cod[j].neurons;
    }
  }
  backward_window(G, grad, ws);
  return value;
}

Matrix Network::forward_counts(const std::vector<Raster>& inputs, size_t begin, size_t end,
                               Workspace& ws) const {
  forward_window(inputs, begin, end, ws);
  return window_counts(ws);
}

// ---------------------------------------------------------------- sparse batch-1 inference

InferenceSession::InferenceSession(const Network& net) : net_(net) {
  ev_.resize(net.nodes().size());
  counts_ = Vector::Zero(net.output_size());
}

void InferenceSession::Events::by_neuron(long n) {
  nrn_off.assign(n + 1, 0);
  for (int j : idx) ++nrn_off[j + 1];
  for (long j = 0; j < n; ++j) nrn_off[j + 1] += nrn_off[j];
  nrn_t.resize(idx.size());
  nrn_v.resize(idx.size());
  std::vector<int> fill(nrn_off.begin(), nrn_off.end() - 1);
  for (size_t t = 0; t + 1 < step_off.size(); ++t)
    for (int e = step_off[t]; e < step_off[t + 1]; ++e) {
      const int pos = fill[idx[e]]++;
      nrn_t[pos] = int(t);
      nrn_v[pos] = val[e];
    }
}

std::vector<InferenceSession::Spike> InferenceSession::spikes(std::size_t layer) const {
  if (layer >= ev_.size())
    throw std::out_of_range("InferenceSession::spikes: layer " + std::to_string(layer) +
                            " of a network of " + std::to_string(ev_.size()) + " layers");
  const Events& E = ev_[layer];
  std::vector<Spike> out;
  out.reserve(E.idx.size());
  for (std::size_t t = 0; t + 1 < E.step_off.size(); ++t)
    for (int e = E.step_off[t]; e < E.step_off[t + 1]; ++e) out.push_back({int(t), E.idx[e]});
  return out;
}

std::size_t InferenceSession::output_layer() const {
  const auto& desc = net_.description();
  return static_cast<std::size_t>(desc.index_of(desc.output));
}

const Vector& InferenceSession::run(const Raster& input) {
  const auto& nodes = net_.nodes();
  const auto& desc = net_.description();
  const int T = net_.steps();
  const size_t K = nodes.size();
  if (input.rows() != nodes[0].n || (input.cols() != 1 && input.cols() != T))
    throw std::invalid_argument("InferenceSession::run: input is " + std::to_string(input.rows()) +
                                "x" + std::to_string(input.cols()) + ", expected " +
                                std::to_string(nodes[0].n) + "x" + std::to_string(T) +
                                " (or one column)");
  stats_.assign(K, {});
  for (size_t k = 0; k < K; ++k) {
    stats_[k].name = desc.layers[k].name;
    stats_[k].type = to_string(desc.layers[k].type);
    stats_[k].neurons = nodes[k].n;
    stats_[k].cost_model = cost_model(desc, int(k));
  }
  const int out = desc.index_of(desc.output);
  counts_.setZero();

  // Input events (values: the raster entries, normally 1; a one-column raster repeats).
  {
    Events& E = ev_[0];
    E.clear();
    for (int t = 0; t < T; ++t) {
      const auto col = input.col(input.cols() == 1 ? 0 : t);
      for (long j = 0; j < col.size(); ++j)
        if (col[j] != 0) {
          E.idx.push_back(int(j));
          E.val.push_back(col[j]);
        }
      E.step_off.push_back(int(E.idx.size()));
    }
    E.by_neuron(nodes[0].n);
    stats_[0].spikes = long(E.idx.size());
  }

  for (size_t k = 1; k < K; ++k) {
    const auto& n = nodes[k];
    LayerStats& st = stats_[k];
    Events& E = ev_[k];
    E.clear();
    if (n.type == LayerType::avgpool2d) {
      // Scatter each input event into the pooling windows that cover it, step by step.
      const Events& S = ev_[desc.index_of(desc.layers[k].from[0].from)];
      tmp_.setZero(n.n);
      const Scalar inv = 1.0f / Scalar(n.k * n.k);
      for (int t = 0; t < T; ++t) {
        const size_t first = E.idx.size();
        for (int e = S.step_off[t]; e < S.step_off[t + 1]; ++e) {
          const int j = S.idx[e];
          const int c = j / (n.hi * n.wi), y = (j / n.wi) % n.hi, x = j % n.wi;
          for (int yo = std::max(0, (y - n.k + n.stride) / n.stride); yo < n.ho; ++yo) {
            if (yo * n.stride > y) break;
            if (yo * n.stride + n.k <= y) continue;
            for (int xo = std::max(0, (x - n.k + n.stride) / n.stride); xo < n.wo; ++xo) {
              if (xo * n.stride > x) break;
              if (xo * n.stride + n.k <= x) continue;
              const int o = int((long(c) * n.ho + yo) * n.wo + xo);
              if (tmp_[o] == 0) E.idx.push_back(o);
              tmp_[o] += S.val[e] * inv;
              ++st.synops;
            }
          }
        }
        for (size_t e = first; e < E.idx.size(); ++e) {
          E.val.push_back(tmp_[E.idx[e]]);
          tmp_[E.idx[e]] = 0;
        }
        E.step_off.push_back(int(E.idx.size()));
      }
      E.by_neuron(n.n);
      st.spikes = long(E.idx.size());
      continue;
    }
    // Input currents of the whole window, n x T.
    cur_.resize(n.n, T);
    if (n.bias_offset < 0) {
      cur_.setZero();
    } else if (n.type == LayerType::conv2d) {
      const long hw = long(n.ho) * n.wo;
      for (int c = 0; c < n.co; ++c) cur_.middleRows(c * hw, hw).setConstant(net_.bias(int(k), c));
    } else {
      cur_.colwise() = Eigen::Map<const Vector>(net_.parameters().data() + n.bias_offset, n.n);
    }
    for (size_t ci = 0; ci < n.conns.size(); ++ci) {
      const auto& c = n.conns[ci];
      const Matrix& W = net_.weight(int(k), int(ci));
      const Events& S = ev_[c.src];
      if (n.type == LayerType::conv2d) {
        const long hw = long(n.ho) * n.wo;
        for (int t = 0; t < T; ++t) {
          Scalar* I = cur_.col(t).data();
          for (int e = S.step_off[t]; e < S.step_off[t + 1]; ++e) {
            const int j = S.idx[e];
            const Scalar v = S.val[e];
            const int ch = j / (n.hi * n.wi), y = (j / n.wi) % n.hi, x = j % n.wi;
            for (int ky = 0; ky < n.k; ++ky) {
              const int yy = y + n.pad - ky;
              if (yy < 0 || yy % n.stride) continue;
              const int yo = yy / n.stride;
              if (yo >= n.ho) continue;
              for (int kx = 0; kx < n.k; ++kx) {
                const int xx = x + n.pad - kx;
                if (xx < 0 || xx % n.stride) continue;
                const int xo = xx / n.stride;
                if (xo >= n.wo) continue;
                const long col = (long(ch) * n.k + ky) * n.k + kx, p = long(yo) * n.wo + xo;
                for (int o = 0; o < n.co; ++o) I[o * hw + p] += v * W(o, col);
                st.synops += n.co;
              }
            }
          }
        }
      } else {
        for (int j = c.begin; j < c.end; ++j) {
          const int e0 = S.nrn_off[j], e1 = S.nrn_off[j + 1];
          if (e0 == e1) continue;
          const auto w = W.col(j - c.begin);
          for (int e = e0; e < e1; ++e) {
            if (S.nrn_v[e] == 1.0f)
              cur_.col(S.nrn_t[e]).noalias() += w;
            else
              cur_.col(S.nrn_t[e]).noalias() += S.nrn_v[e] * w;
          }
          st.synops += long(e1 - e0) * c.rows;
        }
      }
    }
    for (const auto& [g, str] : n.gated_by) {
      const Events& G = ev_[g];
      for (int t = 0; t < T; ++t)
        if (G.step_off[t + 1] > G.step_off[t])
          cur_.col(t).array() -= str * Scalar(G.step_off[t + 1] - G.step_off[t]);
    }
    // LIF recurrence: U[t] = k_r U[t-1] (1 - S[t-1]) + I[t] (+ W_rec S[t-1] in an LSM).
    u_.setZero(n.n);
    prev_.clear();
    const Matrix* Wr = n.type == LayerType::lsm ? &net_.recurrent(int(k)) : nullptr;
    for (int t = 0; t < T; ++t) {
      for (int j : prev_) u_[j] = 0;
      u_ = n.lif.k_r * u_ + cur_.col(t);
      if (Wr) {
        for (int j : prev_) u_.noalias() += Wr->col(j);
        st.synops += long(prev_.size()) * n.n;
      }
      prev_.clear();
      for (long j = 0; j < n.n; ++j)
        if (u_[j] >= n.lif.v_th) prev_.push_back(int(j));
      E.idx.insert(E.idx.end(), prev_.begin(), prev_.end());
      E.step_off.push_back(int(E.idx.size()));
      if (int(k) == out)
        for (int j : prev_) counts_[j] += 1;
    }
    E.val.assign(E.idx.size(), 1.0f);
    E.by_neuron(n.n);
    st.spikes = long(E.idx.size());
  }
  for (auto& s : stats_) s.firing_rate = double(s.spikes) / (double(s.neurons) * T);
  return counts_;
}

}  // namespace neuroservo::snn
