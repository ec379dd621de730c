#include "neuroservo/regions/shadow.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace neuroservo::regions {

double ShadowFeature::difference() const {
  if (!std::isfinite(snn) || !std::isfinite(teacher)) return NAN;
  double d = snn - teacher;
  if (angle) {
    d = std::remainder(d, 2.0 * M_PI);  // [−π, π]
    if (d == -M_PI) d = M_PI;
  }
  return d;
}

double ShadowStats::Feature::rms() const { return n ? std::sqrt(sum_sq / double(n)) : 0.0; }

ShadowStats::Feature& ShadowStats::feature(const std::string& name) {
  for (Feature& f : features_)
    if (f.name == name) return f;
  features_.push_back(Feature{name});
  return features_.back();
}

void ShadowStats::add(const ShadowRecord& r) {
  ++steps_;
  for (const ShadowFeature& x : r.features) {
    Feature& f = feature(x.name);
    const double d = x.difference();
    if (std::isnan(d)) {
      ++f.missing;
      continue;
    }
    ++f.n;
    f.sum += d;
    f.sum_abs += std::abs(d);
    f.sum_sq += d * d;
    f.max_abs = std::max(f.max_abs, std::abs(d));
  }
}

void ShadowStats::merge(const ShadowStats& other) {
  steps_ += other.steps_;
  for (const Feature& o : other.features_) {
    Feature& f = feature(o.name);
    f.n += o.n;
    f.missing += o.missing;
    f.sum += o.sum;
    f.sum_abs += o.sum_abs;
    f.sum_sq += o.sum_sq;
    f.max_abs = std::max(f.max_abs, o.max_abs);
  }
}

std::string ShadowStats::text(std::size_t top) const {
  std::vector<const Feature*> order;
  for (const Feature& f : features_) order.push_back(&f);
  std::stable_sort(order.begin(), order.end(), [](const Feature* a, const Feature* b) {
    return a->mean_abs() > b->mean_abs();
  });
  std::string s = "shadow: " + std::to_string(steps_) + " steps; mean |snn - teacher|";
  char buf[96];
  for (std::size_t i = 0; i < std::min(top, order.size()); ++i) {
    std::snprintf(buf, sizeof buf, " %s %.4g", order[i]->name.c_str(), order[i]->mean_abs());
    s += (i ? "," : "") + std::string(buf);
  }
  return s;
}

void add_shadow(ShadowByRegion& by_region, std::string_view region, const ShadowStats& stats) {
  for (auto& [name, sum] : by_region)
    if (name == region) return sum.merge(stats);
  by_region.emplace_back(std::string(region), stats);
}

void Shadowed::keep(std::uint64_t step, std::vector<ShadowFeature> features) {
  const bool again = last_ && last_->step == step;
  last_ = ShadowRecord{step, std::move(features)};
  if (!again) stats_.add(*last_);
}

// ---- Features ---------------------------------------------------------------------------------

namespace {

const char* const kViewNames[task::kViews] = {"a1", "a2", "b1", "b2"};

void add(std::vector<ShadowFeature>& v, std::string name, double snn, double teacher,
         bool angle = false) {
  v.push_back({std::move(name), snn, teacher, angle});
}

void add_vector(std::vector<ShadowFeature>& v, const std::string& prefix,
                const Eigen::VectorXd& snn, const Eigen::VectorXd& teacher) {
  const long n = std::max(snn.size(), teacher.size());
  for (long i = 0; i < n; ++i)
    add(v, prefix + std::to_string(i), i < snn.size() ? snn[i] : NAN,
        i < teacher.size() ? teacher[i] : NAN);
}

}  // namespace

std::vector<ShadowFeature> shadow_features(const VisualState& s, const VisualState& t) {
  std::vector<ShadowFeature> v;
  for (int o = 0; o < task::kObjects; ++o)
    for (int c = 0; c < task::kCameras; ++c) {
      const std::string view = kViewNames[task::view(o, c)];
      add(v, "u_" + view, s.x.u(o, c), t.x.u(o, c));
      add(v, "v_" + view, s.x.v(o, c), t.x.v(o, c));
    }
  for (int o = 0; o < task::kObjects; ++o)
    for (int c = 0; c < task::kCameras; ++c)
      add(v, std::string("alpha_") + kViewNames[task::view(o, c)], s.x.alpha(o, c),
          t.x.alpha(o, c), true);
  for (int i = 0; i < task::kViews; ++i)
    add(v, std::string("radius_") + kViewNames[i], s.radius_px[i], t.radius_px[i]);
  for (int i = 0; i < task::kViews; ++i)
    add(v, std::string("valid_") + kViewNames[i], s.valid[i], t.valid[i]);
  return v;
}

std::vector<ShadowFeature> shadow_features(const DistanceEstimate& s, const DistanceEstimate& t) {
  std::vector<ShadowFeature> v;
  auto val = [](const DistanceEstimate& d, double x) { return d.valid ? x : NAN; };
  add(v, "r", val(s, s.sph.r), val(t, t.sph.r));
  add(v, "theta", val(s, s.sph.theta), val(t, t.sph.theta), true);
  add(v, "phi", val(s, s.sph.phi), val(t, t.sph.phi));
  for (int i = 0; i < 3; ++i)
    add(v, std::string("s_") + "xyz"[i], val(s, s.s[i]), val(t, t.s[i]));
  add(v, "valid", s.valid, t.valid);
  add(v, "overlap", s.overlap, t.overlap);
  return v;
}

std::vector<ShadowFeature> shadow_features(const std::vector<Eigen::Vector3d>& s,
                                           const std::vector<Eigen::Vector3d>& t) {
  std::vector<ShadowFeature> v;
  add(v, "predicted", !s.empty(), !t.empty());
  const std::size_t q = std::max(s.size(), t.size());
  for (std::size_t j = 0; j < q; ++j)
    for (int i = 0; i < 3; ++i)
      add(v, "s" + std::to_string(j + 1) + "_" + "xyz"[i], j < s.size() ? s[j][i] : NAN,
          j < t.size() ? t[j][i] : NAN);
  return v;
}

std::vector<ShadowFeature> shadow_features(const SummaryOut& s, const SummaryOut& t) {
  std::vector<ShadowFeature> v;
  add(v, "members", s.members, t.members);
  const std::size_t q = std::max(s.mean.size(), t.mean.size());
  for (std::size_t j = 0; j < q; ++j) {
    const std::string at = std::to_string(j + 1);
    for (int i = 0; i < 3; ++i)
      add(v, "mean" + at + "_" + "xyz"[i], j < s.mean.size() ? s.mean[j][i] : NAN,
          j < t.mean.size() ? t.mean[j][i] : NAN);
    add(v, "sigma" + at, j < s.sigma.size() ? s.sigma[j] : NAN,
        j < t.sigma.size() ? t.sigma[j] : NAN);
  }
  return v;
}

std::vector<ShadowFeature> shadow_features(const control::PlannerOutput& s,
                                           const control::PlannerOutput& t) {
  std::vector<ShadowFeature> v;
  add_vector(v, "tau_p_", s.tau_p, t.tau_p);
  auto norm = [](const Eigen::VectorXd& x) { return x.size() ? x.norm() : NAN; };
  add(v, "tau_p1_norm", norm(s.tau_p1), norm(t.tau_p1));
  add(v, "tau_p2_norm", norm(s.tau_p2), norm(t.tau_p2));
  return v;
}

std::vector<ShadowFeature> shadow_features(const CerebellumOut& s, const CerebellumOut& t) {
  std::vector<ShadowFeature> v;
  for (int i = 0; i < 3; ++i)
    add(v, std::string("tau_tilde_") + "xyz"[i], s.tau_tilde[i], t.tau_tilde[i]);
  add(v, "active", s.active, t.active);
  return v;
}

// ---- Decorators -------------------------------------------------------------------------------

namespace {

template <class R>
void require_both(const std::unique_ptr<R>& snn, const std::unique_ptr<R>& teacher) {
  if (!snn || !teacher) throw std::invalid_argument("shadowed: both backends are needed");
}

/// A region R and its teacher side by side.
template <class R>
class ShadowPair : public R, public Shadowed {
 public:
  ShadowPair(std::unique_ptr<R> s, std::unique_ptr<R> t)
      : snn_(std::move(s)), teacher_(std::move(t)) {}

 protected:
  std::unique_ptr<R> snn_, teacher_;
};

/// ... for a region with a reset (a new episode): both forget.
template <class R>
class ShadowResetPair : public ShadowPair<R> {
 public:
  using ShadowPair<R>::ShadowPair;
  void reset() override {
    this->snn_->reset();
    this->teacher_->reset();
  }
};

/// ... and a task: the network takes it first, as it refuses a task its models were not trained
/// for.
template <class R>
class ShadowTaskPair : public ShadowResetPair<R> {
 public:
  using ShadowResetPair<R>::ShadowResetPair;
  void set_task(const task::TaskParams& task) override {
    this->snn_->set_task(task);
    this->teacher_->set_task(task);
  }
};

class ShadowV1 final : public ShadowResetPair<PrimaryVisualCortex> {
 public:
  using ShadowResetPair::ShadowResetPair;

 protected:
  VisualState compute(const cv::Mat& f1, const cv::Mat& f2) override {
    const std::uint64_t k = computing_step();
    VisualState out = snn_->step(k, f1, f2);
    keep(k, shadow_features(out, teacher_->step(k, f1, f2)));
    return out;
  }
};

class ShadowVh final : public ShadowPair<HighVisualCortex> {
 public:
  using ShadowPair::ShadowPair;
  DistanceEstimate step(std::uint64_t k, const task::StateX& x) override {
    DistanceEstimate out = snn_->step(k, x);
    keep(k, shadow_features(out, teacher_->step(k, x)));
    return out;
  }
};

class ShadowMember final : public ShadowResetPair<Predictor> {
 public:
  using ShadowResetPair::ShadowResetPair;
  std::vector<Eigen::Vector3d> step(std::uint64_t k, const Eigen::Vector3d& s,
                                    bool valid) override {
    std::vector<Eigen::Vector3d> out = snn_->step(k, s, valid);
    keep(k, shadow_features(out, teacher_->step(k, s, valid)));
    return out;
  }
  int member() const override { return snn_->member(); }
  int horizon() const override { return snn_->horizon(); }
};

class ShadowSummary final : public ShadowPair<PredictionSummariser> {
 public:
  using ShadowPair::ShadowPair;
  SummaryOut summarise(std::uint64_t k,
                       const std::vector<std::vector<Eigen::Vector3d>>& p) override {
    SummaryOut out = snn_->summarise(k, p);
    keep(k, shadow_features(out, teacher_->summarise(k, p)));
    return out;
  }
  SummaryOut summarise_members(std::uint64_t k, const std::vector<int>& members,
                               const std::vector<std::vector<Eigen::Vector3d>>& p) override {
    SummaryOut out = snn_->summarise_members(k, members, p);
    keep(k, shadow_features(out, teacher_->summarise_members(k, members, p)));
    return out;
  }
  int horizon() const override { return snn_->horizon(); }
  bool sigma_covers_missing_members() const override {
    return snn_->sigma_covers_missing_members();
  }
};

class ShadowPlanning final : public ShadowTaskPair<Planning> {
 public:
  using ShadowTaskPair::ShadowTaskPair;
  control::PlannerOutput step(std::uint64_t k, const task::StateX& x, const task::StateX& x_d,
                              const std::optional<SummaryOut>& summary,
                              const task::ViewFlags& valid) override {
    control::PlannerOutput out = snn_->step(k, x, x_d, summary, valid);
    keep(k, shadow_features(out, teacher_->step(k, x, x_d, summary, valid)));
    return out;
  }
  Status status() const override { return snn_->status(); }
};

class ShadowCerebellum final : public ShadowTaskPair<Cerebellum> {
 public:
  using ShadowTaskPair::ShadowTaskPair;
  CerebellumOut step(std::uint64_t k, const Eigen::Vector3d& s, bool valid) override {
    CerebellumOut out = snn_->step(k, s, valid);
    keep(k, shadow_features(out, teacher_->step(k, s, valid)));
    return out;
  }
};

template <class D, class R>
std::unique_ptr<R> make(std::unique_ptr<R> snn, std::unique_ptr<R> teacher) {
  require_both(snn, teacher);
  return std::make_unique<D>(std::move(snn), std::move(teacher));
}

}  // namespace

std::unique_ptr<PrimaryVisualCortex> shadowed(std::unique_ptr<PrimaryVisualCortex> s,
                                              std::unique_ptr<PrimaryVisualCortex> t) {
  return make<ShadowV1>(std::move(s), std::move(t));
}
std::unique_ptr<HighVisualCortex> shadowed(std::unique_ptr<HighVisualCortex> s,
                                           std::unique_ptr<HighVisualCortex> t) {
  return make<ShadowVh>(std::move(s), std::move(t));
}
std::unique_ptr<Predictor> shadowed(std::unique_ptr<Predictor> s, std::unique_ptr<Predictor> t) {
  return make<ShadowMember>(std::move(s), std::move(t));
}
std::unique_ptr<PredictionSummariser> shadowed(std::unique_ptr<PredictionSummariser> s,
                                               std::unique_ptr<PredictionSummariser> t) {
  return make<ShadowSummary>(std::move(s), std::move(t));
}
std::unique_ptr<Planning> shadowed(std::unique_ptr<Planning> s, std::unique_ptr<Planning> t) {
  return make<ShadowPlanning>(std::move(s), std::move(t));
}
std::unique_ptr<Cerebellum> shadowed(std::unique_ptr<Cerebellum> s,
                                     std::unique_ptr<Cerebellum> t) {
  return make<ShadowCerebellum>(std::move(s), std::move(t));
}

}  // namespace neuroservo::regions
