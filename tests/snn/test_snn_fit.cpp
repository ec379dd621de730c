// snn::fit (fit.hpp): a resumed run gives the network an uninterrupted run gives, a checkpoint of
// another run is refused naming what differs, and early stopping keeps the best epoch.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <random>

#include "neuroservo/snn/fit.hpp"
#include "snn_test_util.hpp"

using namespace neuroservo::snn;
using namespace snn_test;
namespace fs = std::filesystem;

namespace {

NetworkDesc small() {
  return desc_from_yaml(R"(
T: 10
seed: 4
input: {size: 20, coding: [{name: x, lo: 0, hi: 1, neurons: 10}, {name: y, lo: 0, hi: 1, neurons: 10}]}
layers:
  - {name: h, type: dense, size: 24}
  - {name: out, type: dense, size: 10}
output: {layer: out, coding: [{name: f, lo: 0, hi: 2, neurons: 10}]}
)");
}

Dataset make(const Network& net, int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  Dataset d;
  for (int i = 0; i < n; ++i) {
    const double x = u(rng), y = u(rng);
    d.inputs.push_back(net.encode_input({x, y}));
    d.targets.push_back(Vector::Constant(1, Scalar(x + y)));
  }
  return d;
}

struct TempFile {
  fs::path p = fs::temp_directory_path() /
               ("ns_fit_" + std::to_string(::getpid()) + "_" +
                ::testing::UnitTest::GetInstance()->current_test_info()->name() + ".ckpt");
  ~TempFile() {
    fs::remove(p);
    fs::remove(p.string() + ".tmp");
  }
};

}  // namespace

TEST(SnnFit, AResumedRunGivesTheUninterruptedRunsNetwork) {
  Network a(small());
  const Dataset train = make(a, 96, 1), val = make(a, 32, 2);
  TrainOptions o;
  o.epochs = 4;
  o.batch_size = 16;
  o.learning_rate = 5e-3;
  FitOptions f;
  f.patience = 0;
  const FitResult whole = fit(a, train, val, o, f);
  EXPECT_EQ(whole.epochs_run, 4);

  TempFile ck;
  Network b(small());
  TrainOptions first = o;
  first.epochs = 2;  // "killed" after two epochs
  f.checkpoint = ck.p.string();
  fit(b, train, val, first, f);
  Network c(small());  // a fresh process: only the checkpoint survives
  f.resume = true;
  std::vector<long> seen;
  const FitResult resumed = fit(c, train, val, o, f, [&](const EpochReport& e) { seen.push_back(e.epoch); });
  EXPECT_EQ(resumed.epochs_run, 4);
  EXPECT_EQ(seen, (std::vector<long>{1, 2, 3, 4}));  // the history is replayed, then two new epochs
  EXPECT_EQ(resumed.best_epoch, whole.best_epoch);
  ASSERT_EQ(c.parameters().size(), a.parameters().size());
  EXPECT_TRUE(c.parameters() == a.parameters()) << "resumed parameters differ";
}

TEST(SnnFit, ACheckpointOfAnotherRunIsRefusedNamingWhatDiffers) {
  TempFile ck;
  Network a(small());
  const Dataset train = make(a, 48, 1), val = make(a, 16, 2);
  TrainOptions o;
  o.epochs = 1;
  FitOptions f;
  f.checkpoint = ck.p.string();
  fit(a, train, val, o, f);
  f.resume = true;
  o.epochs = 2;
  o.learning_rate = 2e-3;  // another run
  Network b(small());
  try {
    fit(b, train, val, o, f);
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("learning_rate"), std::string::npos) << e.what();
  }
  o.learning_rate = TrainOptions{}.learning_rate;
  const Dataset other = make(a, 48, 9);
  try {
    fit(b, other, val, o, f);
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("train_hash"), std::string::npos) << e.what();
  }
  f.checkpoint = (ck.p.string() + ".missing");
  EXPECT_THROW(fit(b, train, val, o, f), std::runtime_error);
}

TEST(SnnFit, ACosineScheduleAnnealsTheRateAndResumesExactly) {
  TrainOptions o;
  o.epochs = 10;
  o.learning_rate = 1e-2;
  o.lr_schedule = "cosine";
  o.lr_final_share = 0.1;
  EXPECT_DOUBLE_EQ(o.learning_rate_at(0), 1e-2);
  EXPECT_NEAR(o.learning_rate_at(5), 1e-3 + 9e-3 * 0.5, 1e-15);
  EXPECT_NEAR(o.learning_rate_at(10), 1e-3, 1e-15);
  for (long e = 1; e <= 10; ++e) EXPECT_LT(o.learning_rate_at(e), o.learning_rate_at(e - 1)) << e;
  TrainOptions constant = o;
  constant.lr_schedule = "constant";
  EXPECT_DOUBLE_EQ(constant.learning_rate_at(7), 1e-2);
  TrainOptions bad = o;
  bad.lr_schedule = "step";
  EXPECT_THROW(bad.validate(), std::invalid_argument);
  bad = o;
  bad.lr_final_share = 1.5;
  EXPECT_THROW(bad.validate(), std::invalid_argument);

  // Applied: the same run with a constant rate ends elsewhere.
  o.epochs = 4;
  o.batch_size = 16;
  constant = o;
  constant.lr_schedule = "constant";
  Network a(small()), k(small());
  const Dataset train = make(a, 96, 1), val = make(a, 32, 2);
  FitOptions f;
  f.patience = 0;
  fit(a, train, val, o, f);
  fit(k, train, val, constant, f);
  EXPECT_FALSE(a.parameters() == k.parameters());

  // Killed after epoch 2 (the checkpoint is written after each epoch's report), then resumed:
  // the rates depend on the epoch only, so the network is the uninterrupted run's.
  TempFile ck;
  f.checkpoint = ck.p.string();
  struct Killed {};
  Network b(small());
  EXPECT_THROW(fit(b, train, val, o, f, [](const EpochReport& e) { if (e.epoch == 3) throw Killed{}; }),
               Killed);
  f.resume = true;
  Network c(small());
  const FitResult resumed = fit(c, train, val, o, f);
  EXPECT_EQ(resumed.epochs_run, 4);
  EXPECT_TRUE(c.parameters() == a.parameters()) << "resumed parameters differ";
  // More planned epochs change every rate: that checkpoint is another run's.
  o.epochs = 6;
  Network d(small());
  try {
    fit(d, train, val, o, f);
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("epochs"), std::string::npos) << e.what();
  }
}

TEST(SnnFit, EarlyStoppingKeepsTheBestEpochsParameters) {
  Network a(small());
  const Dataset train = make(a, 64, 1), val = make(a, 32, 2);
  TrainOptions o;
  o.epochs = 200;
  o.learning_rate = 0.5;  // far too large: the validation loss soon stops improving
  FitOptions f;
  f.patience = 2;
  const FitResult r = fit(a, train, val, o, f);
  EXPECT_TRUE(r.stopped_early);
  EXPECT_LT(r.epochs_run, 200);
  EXPECT_EQ(r.epochs_run - r.best_epoch, 2);
  // The network holds the best epoch's parameters: its validation loss is the best one.
  Trainer t(a, o);
  EXPECT_NEAR(t.evaluate(val), r.best_val_loss, 1e-9);
}

// held_out_episodes: whole episodes, and with `spread` every kind of episode is held out whether
// the kinds come in blocks or alternate (datasets alternate drivers by episode); `stride` with an
// even stride holds out one parity only, the reason `spread` is the default.
TEST(HeldOutEpisodes, SpreadHoldsOutAlternatingAndBlockedKindsAlike) {
  std::vector<long> eps(1000);
  for (long i = 0; i < 1000; ++i) eps[size_t(i)] = 7 + i;  // ids need not start at 0
  const std::set<long> spread = held_out_episodes(eps, 0.1, "spread");
  const std::set<long> stride = held_out_episodes(eps, 0.1, "stride");
  auto count = [](const std::set<long>& s, auto pred) {
    return std::count_if(s.begin(), s.end(), pred);
  };
  // Alternating kinds: the parity of the id.
  const long even = count(spread, [](long e) { return e % 2 == 0; });
  const long odd = count(spread, [](long e) { return e % 2 != 0; });
  EXPECT_NEAR(double(spread.size()), 100.0, 3.0);
  EXPECT_NEAR(double(even), 50.0, 6.0);
  EXPECT_NEAR(double(odd), 50.0, 6.0);
  EXPECT_EQ(stride.size(), 100u);
  EXPECT_EQ(count(stride, [](long e) { return e % 2 == 0; }), 100);  // one kind only
  // Blocks: the first and second half of the ids.
  EXPECT_NEAR(double(count(spread, [](long e) { return e < 507; })), 50.0, 6.0);
  // Order-free input, duplicates ignored: the same pick.
  std::vector<long> shuffled = eps;
  shuffled.insert(shuffled.end(), eps.begin(), eps.begin() + 10);
  std::reverse(shuffled.begin(), shuffled.end());
  EXPECT_EQ(held_out_episodes(shuffled, 0.1, "spread"), spread);
}

TEST(HeldOutEpisodes, ABadShareOrPickOrTooFewEpisodesIsRefusedByName) {
  auto what = [](auto f) {
    try {
      f();
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no throw");
  };
  EXPECT_NE(what([] { held_out_episodes({1, 2, 3}, 0.1, "spread"); }).find("leaves no validation"),
            std::string::npos);
  EXPECT_NE(what([] { held_out_episodes({1, 2, 3}, 1.5, "spread"); }).find("not in (0, 1)"),
            std::string::npos);
  EXPECT_NE(what([] { held_out_episodes({1, 2, 3}, 0.5, "random"); }).find("unknown pick 'random'"),
            std::string::npos);
}
