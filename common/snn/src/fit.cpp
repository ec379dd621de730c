#include "neuroservo/snn/fit.hpp"

#include "checkpoint_file.hpp"


#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <nlohmann/json.hpp>
#include <stdexcept>

namespace neuroservo::snn {

using nlohmann::json;

void FitOptions::validate() const {
  if (patience < 0) throw std::invalid_argument("FitOptions: patience must be >= 0");
  if (resume && checkpoint.empty())
    throw std::invalid_argument("FitOptions: resume needs a checkpoint file");
}

std::set<long> held_out_episodes(std::vector<long> eps, double share, const std::string& pick) {
  if (!(share > 0 && share < 1))
    throw std::invalid_argument("held_out_episodes: share " + std::to_string(share) +
                                " not in (0, 1)");
  std::sort(eps.begin(), eps.end());
  eps.erase(std::unique(eps.begin(), eps.end()), eps.end());
  std::set<long> out;
  if (pick == "stride") {
    const double stride = 1.0 / share;
    for (double x = stride - 1.0; x < double(eps.size()); x += stride) out.insert(eps[size_t(x)]);
  } else if (pick == "spread") {
    const double inv_phi = 0.6180339887498949;  // 1/φ: the most evenly spread Weyl sequence
    for (size_t i = 0; i < eps.size(); ++i) {
      const double w = double(i + 1) * inv_phi;
      if (w - std::floor(w) < share) out.insert(eps[i]);
    }
  } else {
    throw std::invalid_argument("held_out_episodes: unknown pick '" + pick +
                                "' (spread or stride)");
  }
  if (out.empty() || out.size() >= eps.size())
    throw std::invalid_argument("validation share " + std::to_string(share) + " leaves no " +
                                (out.empty() ? "validation" : "training") + " episodes (" +
                                std::to_string(eps.size()) + " episodes in the data)");
  return out;
}

namespace {

constexpr char kMagic[8] = {'N', 'S', 'N', 'N', 'C', 'K', 'P', 'T'};
constexpr std::uint32_t kVersion = 1;

/// What a checkpoint must share with the run that resumes it.
json run_identity(const Network& net, const Dataset& train, const Dataset& val,
                  const TrainOptions& o) {
  json id = {{"module", net.description().module},
          {"parameters", net.parameters().size()},
          {"fixed", net.fixed_weights().size()},
          {"train_hash", dataset_hash(train)},
          {"val_hash", dataset_hash(val)},
          {"batch_size", o.batch_size},
          {"learning_rate", o.learning_rate},
          {"beta1", o.beta1},
          {"beta2", o.beta2},
          {"epsilon", o.epsilon},
          {"seed", o.seed},
          {"chunks", o.chunks}};
  // A schedule's rates depend on the planned epochs too; a constant rate's run may be resumed
  // with more epochs (and checkpoints from before schedules existed stay resumable).
  if (o.lr_schedule != "constant") {
    id["lr_schedule"] = o.lr_schedule;
    id["lr_final_share"] = o.lr_final_share;
    id["epochs"] = o.epochs;
  }
  return id;
}

struct Checkpoint {
  json identity;
  long best_epoch = 0, bad_epochs = 0;
  double best_val = 0;
  std::vector<EpochReport> history;
  Trainer::State state;
  Vector params, best_params;
};

template <class T>
void put_raw(std::string& s, const T* p, size_t n) {
  s.append(reinterpret_cast<const char*>(p), sizeof(T) * n);
}

void save(const std::string& path, const Checkpoint& c) {
  json h;
  h["identity"] = c.identity;
  h["best_epoch"] = c.best_epoch;
  h["bad_epochs"] = c.bad_epochs;
  h["best_val"] = c.best_val;
  // 64-bit state as a string: JSON numbers are doubles for many readers.
  h["shuffle_state"] = std::to_string(c.state.shuffle_state);
  h["adam_steps"] = c.state.adam_steps;
  h["epochs"] = c.state.epochs;
  json hist = json::array();
  for (const EpochReport& e : c.history)
    hist.push_back({e.epoch, e.train_loss, e.val_loss, e.best, e.seconds});
  h["history"] = hist;
  std::string payload;
  put_raw(payload, c.params.data(), size_t(c.params.size()));
  put_raw(payload, c.best_params.data(), size_t(c.best_params.size()));
  put_raw(payload, c.state.adam_m.data(), size_t(c.state.adam_m.size()));
  put_raw(payload, c.state.adam_v.data(), size_t(c.state.adam_v.size()));
  detail::write_checkpoint_file(path, kMagic, kVersion, h, payload, "checkpoint");
}

Checkpoint load(const std::string& path, long n_params) {
  const detail::CheckpointFile file =
      detail::read_checkpoint_file(path, kMagic, kVersion, "checkpoint", "training checkpoint");
  const size_t n = size_t(n_params);
  if (file.payload_size != 2 * n * sizeof(Scalar) + 2 * n * sizeof(double))
    throw std::runtime_error("checkpoint '" + path + "': size does not fit the network being trained");
  Checkpoint c;
  const json& h = file.header;
  c.identity = h.at("identity");
  c.best_epoch = h.at("best_epoch");
  c.bad_epochs = h.at("bad_epochs");
  c.best_val = h.at("best_val");
  c.state.shuffle_state = std::stoull(h.at("shuffle_state").get<std::string>());
  c.state.adam_steps = h.at("adam_steps");
  c.state.epochs = h.at("epochs");
  for (const json& e : h.at("history"))
    c.history.push_back({e.at(0).get<long>(), e.at(1).get<double>(), e.at(2).get<double>(),
                         e.at(3).get<bool>(), e.at(4).get<double>()});
  const char* p = file.payload();
  auto take = [&](auto& v, size_t count, auto tag) {
    using T = decltype(tag);
    v.resize(long(count));
    std::memcpy(v.data(), p, sizeof(T) * count);
    p += sizeof(T) * count;
  };
  take(c.params, n, Scalar{});
  take(c.best_params, n, Scalar{});
  take(c.state.adam_m, n, double{});
  take(c.state.adam_v, n, double{});
  return c;
}

}  // namespace

FitResult fit(Network& net, const Dataset& train, const Dataset& val, const TrainOptions& opt,
              const FitOptions& fo, const std::function<void(const EpochReport&)>& on_epoch) {
  fo.validate();
  if (train.size() == 0) throw std::invalid_argument("fit: empty training split");
  if (val.size() == 0) throw std::invalid_argument("fit: empty validation split");
  Trainer trainer(net, opt);
  Checkpoint ck;
  ck.identity = run_identity(net, train, val, opt);
  if (fo.resume) {
    Checkpoint old = load(fo.checkpoint, net.parameters().size());
    for (auto it = ck.identity.begin(); it != ck.identity.end(); ++it) {
      if (old.identity.value(it.key(), json()) != it.value())
        throw std::runtime_error("checkpoint '" + fo.checkpoint + "' was made by another run: its " +
                                 it.key() + " is " + old.identity.value(it.key(), json()).dump() +
                                 ", this run's is " + it.value().dump());
    }
    ck = std::move(old);
    net.set_parameters(ck.params);
    trainer.set_state(ck.state);
    for (const EpochReport& e : ck.history)
      if (on_epoch) on_epoch(e);
  } else {
    ck.best_val = trainer.evaluate(val);
    ck.best_params = net.parameters();
  }
  FitResult res;
  bool stop = fo.patience > 0 && ck.bad_epochs >= fo.patience;
  while (!stop && trainer.epochs_done() < opt.epochs) {
    const auto t0 = std::chrono::steady_clock::now();
    EpochReport e;
    e.train_loss = trainer.train_epoch(train);
    e.val_loss = trainer.evaluate(val);
    e.epoch = trainer.epochs_done();
    e.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (e.val_loss < ck.best_val) {
      ck.best_val = e.val_loss;
      ck.best_epoch = e.epoch;
      ck.best_params = net.parameters();
      ck.bad_epochs = 0;
      e.best = true;
    } else {
      ++ck.bad_epochs;
    }
    ck.history.push_back(e);
    if (on_epoch) on_epoch(e);
    stop = fo.patience > 0 && ck.bad_epochs >= fo.patience;
    if (!fo.checkpoint.empty()) {
      ck.state = trainer.state();
      ck.params = net.parameters();
      save(fo.checkpoint, ck);
    }
  }
  net.set_parameters(ck.best_params);
  res.epochs_run = trainer.epochs_done();
  res.best_epoch = ck.best_epoch;
  res.best_val_loss = ck.best_val;
  res.stopped_early = stop && trainer.epochs_done() < opt.epochs;
  res.history = ck.history;
  return res;
}

}  // namespace neuroservo::snn
