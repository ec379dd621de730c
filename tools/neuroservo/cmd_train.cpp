/// @file cmd_train.cpp
/// `neuroservo train MODULE`: STBP training of a region's spiking network on a `neuroservo
/// dataset` file. Every module shares the run (snn::fit: epochs, early stopping on a held-out
/// split of whole episodes, a checkpoint after every epoch, --resume, determinism for a seed
/// whatever --jobs) and the model file's provenance; a module adapter says how dataset columns
/// become the network's input values and targets, and how decoded outputs become errors in
/// physical units. Modules with an adapter today: cerebellum, pfc_predict, vh.
#include <CLI/CLI.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <map>
#include <set>
#include <nlohmann/json.hpp>
#include <thread>

#include "command.hpp"
#include "h5_read.hpp"
#include "vh_data.hpp"
#include <neuroservo/regions/cerebellum_snn.hpp>
#include <neuroservo/regions/high_visual_cortex_snn.hpp>
#include <neuroservo/regions/prediction_snn.hpp>
#include <neuroservo/snn/description.hpp>
#include <neuroservo/snn/fit.hpp>
#include <neuroservo/snn/model_file.hpp>

namespace {

namespace fs = std::filesystem;
using namespace neuroservo;
using nlohmann::json;

/// A data set in the network's coding, with the episode of every sample (for the split).
struct ModuleData {
  std::vector<std::vector<double>> inputs, targets;
  std::vector<long> episode;
  json facts = json::object();  ///< what the model's provenance must carry (e.g. s_T_um)
};

/// Errors in physical units from decoded outputs and targets (same order as the coding).
using ErrorFn = std::map<std::string, double> (*)(const snn::NetworkDesc& desc,
                                                  const std::vector<double>& decoded,
                                                  const std::vector<double>& target);

struct Adapter {
  std::string module;
  std::string dataset_module;  ///< the `module` attribute the data file must have
  std::string what_labels;     ///< for --help and the provenance notes
  ModuleData (*load)(const cli::h5::In& f, const snn::NetworkDesc& desc);
  ErrorFn errors;
  std::string units;  ///< of the errors, for the progress lines
  std::vector<std::string> brief;  ///< the errors a progress line shows
};

// ---- cerebellum -----------------------------------------------------------------------------

ModuleData load_cerebellum(const cli::h5::In& f, const snn::NetworkDesc& desc) {
  const cli::h5::Array s = f.read("s", 3), s_prev = f.read("s_prev", 3),
                       inside = f.read("inside_prev", 1), tau = f.read("tau_tilde", 3),
                       ep = f.read("episode", 1);
  const double s_T = f.attr_double("s_T_um");
  ModuleData d;
  d.facts["s_T_um"] = s_T;
  const std::size_t n = s.rows();
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d st(s.at(i, 0), s.at(i, 1), s.at(i, 2));
    const Eigen::Vector3d sp(s_prev.at(i, 0), s_prev.at(i, 1), s_prev.at(i, 2));
    const Eigen::Vector3d tt(tau.at(i, 0), tau.at(i, 1), tau.at(i, 2));
    const Eigen::Vector3d mem =
        regions::CerebellumCoding::memory_input(inside.at(i) != 0.0, sp, st, s_T);
    d.inputs.push_back(regions::CerebellumCoding::inputs(desc, st, s_T, mem));
    // s̃_t = r d_s = s_t inside the region (0 at contact, where s_t = 0 too).
    d.targets.push_back(regions::CerebellumCoding::targets(tt, st));
    d.episode.push_back(long(ep.at(i)));
  }
  return d;
}

std::map<std::string, double> cerebellum_errors(const snn::NetworkDesc&,
                                                const std::vector<double>& out,
                                                const std::vector<double>& target) {
  const auto a = regions::CerebellumCoding::decode(out);
  const auto b = regions::CerebellumCoding::decode(target);
  std::map<std::string, double> e;
  const char* ax = "xyz";
  for (int i = 0; i < 3; ++i) {
    e[std::string("tau_tilde_") + ax[i]] = a.tau_tilde(i) - b.tau_tilde(i);
    e[std::string("s_tilde_") + ax[i]] = a.s_tilde(i) - b.s_tilde(i);
  }
  e["tau_tilde_norm"] = (a.tau_tilde - b.tau_tilde).norm();
  return e;
}

// ---- pfc_predict ----------------------------------------------------------------------------

ModuleData load_pfc_predict(const cli::h5::In& f, const snn::NetworkDesc& desc) {
  constexpr int H = regions::PfcPredictCoding::kHistory;
  const cli::h5::Array hist = f.read("history", H * 3), ep = f.read("episode", 1);
  const cli::h5::Array next = f.read("next");
  const int q = regions::PfcPredictCoding::horizon(desc);
  if (next.row_size() < std::size_t(3 * q))
    throw std::runtime_error("'" + f.path() + "': 'next' holds " +
                             std::to_string(next.row_size() / 3) + " steps, the network predicts " +
                             std::to_string(q));
  ModuleData d;
  d.facts["horizon"] = q;
  for (std::size_t i = 0; i < hist.rows(); ++i) {
    std::array<Eigen::Vector3d, H> h;
    for (int k = 0; k < H; ++k)
      h[k] = Eigen::Vector3d(hist.at(i, 3 * k), hist.at(i, 3 * k + 1), hist.at(i, 3 * k + 2));
    std::vector<Eigen::Vector3d> nx;
    for (int j = 0; j < q; ++j)
      nx.emplace_back(next.at(i, 3 * j), next.at(i, 3 * j + 1), next.at(i, 3 * j + 2));
    d.inputs.push_back(regions::PfcPredictCoding::inputs(desc, h));
    d.targets.push_back(regions::PfcPredictCoding::targets(desc, h[H - 1], nx));
    d.episode.push_back(long(ep.at(i)));
  }
  return d;
}

std::map<std::string, double> pfc_predict_errors(const snn::NetworkDesc& desc,
                                                 const std::vector<double>& decoded,
                                                 const std::vector<double>& targets) {
  const auto out = regions::PfcPredictCoding::changes(desc, decoded);
  const auto target = regions::PfcPredictCoding::changes(desc, targets);
  std::map<std::string, double> e;
  for (size_t j = 0; j < out.size() / 3; ++j) {
    Eigen::Vector3d v;
    for (int a = 0; a < 3; ++a) {
      v(a) = out[3 * j + a] - target[3 * j + a];
      e[regions::PfcPredictCoding::output_name(int(j), a)] = v(a);
    }
    e["p" + std::to_string(j + 1) + "_norm"] = v.norm();
  }
  return e;
}

// ---- vh ---------------------------------------------------------------------------------------

ModuleData load_vh(const cli::h5::In& f, const snn::NetworkDesc& desc) {
  const cli::h5::Array x = f.read("x", 12), sph = f.read("sph", 3), s = f.read("s", 3);
  if (x.rows() != sph.rows())
    throw std::runtime_error("'" + f.path() + "': 'x' has " + std::to_string(x.rows()) +
                             " samples, 'sph' " + std::to_string(sph.rows()));
  const regions::Calibration cal = cli::vh_calibration(f);
  ModuleData d;
  d.facts["calibration"] = regions::VhCoding::calibration_facts(cal);
  for (std::size_t i = 0; i < x.rows(); ++i) {
    task::StateX xi;
    for (int k = 0; k < 12; ++k) xi(k) = x.at(i, std::size_t(k));
    d.inputs.push_back(regions::VhCoding::inputs(desc, cal, xi));
    d.targets.push_back(regions::VhCoding::targets(desc, {s.at(i, 0), s.at(i, 1), s.at(i, 2)},
                                                   {sph.at(i, 0), sph.at(i, 1), sph.at(i, 2)}));
    d.episode.push_back(long(i));  // independent states: each sample is its own "episode"
  }
  return d;
}

std::map<std::string, double> vh_errors(const snn::NetworkDesc& desc,
                                        const std::vector<double>& decoded,
                                        const std::vector<double>& targets) {
  const Eigen::Vector3d out = regions::VhCoding::spherical(desc, decoded);
  const Eigen::Vector3d target = regions::VhCoding::spherical(desc, targets);
  // θ on the circle: an error of 2π − ε is ε.
  const double dth = std::remainder(out[1] - target[1], 2.0 * M_PI);
  return {{"r", out[0] - target[0]}, {"theta", dth}, {"phi", out[2] - target[2]}};
}

const std::vector<Adapter>& adapters() {
  static const std::vector<Adapter> a = {
      {"cerebellum", "cerebellum",
       "targets: the teacher's tau~_r (CerebellumTeacher, eqs. 13-15) and s~_t = s_t; inputs "
       "(those the preset codes): s_t as [r, theta, phi] and Cartesian, s_T, and the memory "
       "s~_{t-1} (s_{t-1} while inside, s_T d_s on entry); from cerebellum.h5 (s, s_prev, "
       "inside_prev, tau_tilde, s_T_um)",
       &load_cerebellum, &cerebellum_errors, "tau~ um/s, s~ um", {"tau_tilde_norm", "s_tilde_x"}},
      {"pfc_predict", "pfc_predict",
       "targets: the true next distances s_{t+j} - s_t (j = 1..q, Cartesian; rig truth, not a "
       "teacher member); inputs (those the preset codes): the changes s_t - s_{t-k} (k = 1..4) "
       "and s_t; from pfc_predict.h5 (history, next); --member i picks the member's LSM seed and "
       "structure",
       &load_pfc_predict, &pfc_predict_errors, "um", {"p1_norm", "p1_x", "p3_norm"}},
      {"vh", "vh",
       "targets: the certified distance s_t as [r, theta, phi] (sph) or as Cartesian push-pull pairs (s), "
       "as the preset codes it (geometry::shortest_distance "
       "on the true cylinders, not the teacher's estimate); inputs (those the preset codes): V1's "
       "12 features x, or the calibrated stage's p_s, |p_s|, d_a, d_b (eqs. 9-10 with the set's "
       "J_u, recorded in the model with R and L); from vh.h5 (x, sph, s, J_u, radius_um, length_um)",
       &load_vh, &vh_errors, "r um, theta/phi rad", {"r", "theta", "phi"}}};
  return a;
}

// ---- the run ----------------------------------------------------------------------------------

struct Options {
  std::string module;
  std::string preset = "compact";
  std::string data, out;
  int epochs = 40, batch = 32, jobs = 0, patience = 5;
  int member = -1;  ///< pfc_predict: the ensemble member (-1: not given, member 0)
  double lr = 1e-3, val_split = 0.1;
  std::uint64_t seed = 1;
  bool resume = false;
  std::string recipe;  ///< how the model is rebuilt (provenance), e.g. scripts/train-models
};

/// mean and std of each named error over a data set.
json error_summary(const snn::Network& net, const snn::Dataset& d, const Adapter& ad) {
  auto ws = net.make_workspace();
  std::map<std::string, std::pair<double, double>> acc;  // sum, sum of squares
  const size_t B = 256;
  for (size_t b = 0; b < d.size(); b += B) {
    const size_t e = std::min(d.size(), b + B);
    const snn::Matrix counts = net.forward_counts(d.inputs, b, e, *ws);
    for (size_t i = b; i < e; ++i) {
      const snn::Vector c = counts.col(long(i - b));
      const std::vector<double> out = net.decode_output(c);
      std::vector<double> tg(d.targets[i].data(), d.targets[i].data() + d.targets[i].size());
      for (const auto& [k, v] : ad.errors(net.description(), out, tg)) {
        acc[k].first += v;
        acc[k].second += v * v;
      }
    }
  }
  json j = json::object();
  const double n = double(d.size());
  for (const auto& [k, s] : acc) {
    const double mean = s.first / n;
    j[k] = {{"mean", mean}, {"std", std::sqrt(std::max(0.0, s.second / n - mean * mean))},
            {"rms", std::sqrt(s.second / n)}};
  }
  return j;
}

std::string brief(const json& errs, const Adapter& ad) {
  std::string s;
  char buf[96];
  for (const std::string& k : ad.brief) {
    if (!errs.contains(k)) continue;
    std::snprintf(buf, sizeof buf, "%s%s rms %.2f", s.empty() ? "" : ", ", k.c_str(),
                  errs[k]["rms"].get<double>());
    s += buf;
  }
  return s;
}

snn::Dataset to_dataset(const snn::Network& net, const ModuleData& md,
                        const std::vector<size_t>& idx) {
  snn::Dataset d;
  for (size_t i : idx) {
    d.inputs.push_back(net.encode_input(md.inputs[i]));
    snn::Vector t(long(md.targets[i].size()));
    for (size_t j = 0; j < md.targets[i].size(); ++j) t[long(j)] = snn::Scalar(md.targets[i][j]);
    d.targets.push_back(std::move(t));
  }
  return d;
}

int run(const Options& o, const std::string& command_line) {
  const Adapter* ad = nullptr;
  for (const Adapter& a : adapters())
    if (a.module == o.module) ad = &a;
  if (!ad) throw std::runtime_error("train: no module '" + o.module + "'");
  const std::string desc_path = (o.preset == "compact" || o.preset == "paper")
                                    ? snn::presets_dir() + "/" + o.module + "_" + o.preset + ".yaml"
                                    : o.preset;
  snn::NetworkDesc desc = snn::load_description(desc_path);
  if (desc.module != o.module)
    throw std::runtime_error("--preset '" + desc_path + "' describes module '" + desc.module +
                             "', not '" + o.module + "'");
  if (o.module == "cerebellum") regions::CerebellumCoding::check(desc, desc_path);
  if (o.module == "vh") regions::VhCoding::check(desc, desc_path);
  if (o.member >= 0 && o.module != "pfc_predict")
    throw std::runtime_error("--member is for pfc_predict (an ensemble member), not " + o.module);
  json member_facts;
  if (o.module == "pfc_predict") {
    regions::PfcPredictCoding::check(desc, desc_path);
    const int member = std::max(0, o.member);
    const auto v = regions::PfcPredictCoding::variant(desc, member);
    desc = regions::PfcPredictCoding::member_description(desc, member);
    member_facts = {{"member", member}, {"lsm_seed", v.lsm_seed}, {"lsm_lambda", v.lambda},
                    {"init_seed", v.init_seed}};
  }

  const cli::h5::In f(o.data);
  const std::string dm = f.attr_string("module");
  if (dm != ad->dataset_module)
    throw std::runtime_error("--data '" + o.data + "' is a '" + dm + "' dataset; train " +
                             o.module + " needs a '" + ad->dataset_module +
                             "' one (neuroservo dataset --module " + ad->dataset_module + ")");
  const ModuleData md = ad->load(f, desc);
  if (md.inputs.empty()) throw std::runtime_error("--data '" + o.data + "' has no samples");

  // Held out by whole episodes (samples of one episode are correlated), spread over the data's
  // episode order (a set may hold parts of several kinds one after the other): of the episodes in
  // order, every (1/val_split)-th.
  std::vector<long> eps = md.episode;
  std::sort(eps.begin(), eps.end());
  eps.erase(std::unique(eps.begin(), eps.end()), eps.end());
  const double stride = 1.0 / o.val_split;
  std::set<long> held_out;
  for (double x = stride - 1.0; x < double(eps.size()); x += stride) held_out.insert(eps[size_t(x)]);
  const size_t n_val_eps = held_out.size();
  if (n_val_eps == 0 || n_val_eps >= eps.size())
    throw std::runtime_error("--val-split " + std::to_string(o.val_split) + " leaves no " +
                             (n_val_eps == 0 ? "validation" : "training") + " episodes (" +
                             std::to_string(eps.size()) + " episodes in the data)");
  std::vector<size_t> tr, va;
  for (size_t i = 0; i < md.episode.size(); ++i)
    (held_out.count(md.episode[i]) ? va : tr).push_back(i);

  snn::Network net(desc);
  const snn::Dataset train = to_dataset(net, md, tr), val = to_dataset(net, md, va);
  snn::TrainOptions topt;
  topt.epochs = o.epochs;
  topt.batch_size = o.batch;
  topt.learning_rate = o.lr;
  topt.seed = o.seed;
  topt.threads = o.jobs > 0 ? o.jobs : int(std::max(1u, std::thread::hardware_concurrency()));
  topt.chunks = 2;  // fixed: the result depends on the seed, never on --jobs
  snn::FitOptions fopt;
  fopt.patience = o.patience;
  fopt.checkpoint = o.out + ".ckpt";
  fopt.resume = o.resume;
  std::cerr << "train " << o.module << ": " << desc.name << " (" << net.parameters().size()
            << " trainable parameters, T = " << desc.steps << "), " << train.size()
            << " training / " << val.size() << " validation samples (" << n_val_eps << " of "
            << eps.size() << " episodes held out), " << topt.threads << " threads\n";
  const auto t0 = std::chrono::steady_clock::now();
  snn::Network probe(desc);  // decoded errors of each epoch's parameters
  const snn::FitResult res = snn::fit(net, train, val, topt, fopt, [&](const snn::EpochReport& e) {
    std::string errs;
    if (e.seconds > 0) {
      // Only live epochs: the network holds their parameters now (replayed ones do not).
      probe.set_parameters(net.parameters());
      errs = "  val " + brief(error_summary(probe, val, *ad), *ad);
    }
    std::fprintf(stderr, "epoch %3ld/%d  loss train %.6f  val %.6f%s%s  %.1f s\n", e.epoch,
                 o.epochs, e.train_loss, e.val_loss, errs.c_str(), e.best ? "  (best)" : "",
                 e.seconds);
  });
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  snn::Provenance prov;
  prov.preset = desc.preset;
  prov.seed = o.seed;
  prov.dataset_hash = snn::dataset_hash(train);
  prov.epochs = res.best_epoch;
  prov.notes = command_line + " | " + ad->what_labels;
  prov.metrics = md.facts;
  if (!member_facts.is_null()) prov.metrics.update(member_facts);
  prov.metrics["validation_errors"] = error_summary(net, val, *ad);
  prov.metrics["validation_loss"] = res.best_val_loss;
  prov.metrics["error_units"] = ad->units;
  prov.metrics["epochs_run"] = res.epochs_run;
  prov.metrics["stopped_early"] = res.stopped_early;
  prov.metrics["train_samples"] = train.size();
  prov.metrics["val_samples"] = val.size();
  prov.metrics["data"] = {{"file", fs::path(o.data).filename().string()},
                          {"generator", f.attr_string("generator")},
                          {"seed", f.attr_double("seed")}};
  prov.metrics["train_wall_s_this_run"] = wall;
  prov.metrics["threads"] = topt.threads;
  if (!o.recipe.empty()) prov.metrics["rebuild"] = o.recipe;
  snn::save_model(o.out, net, prov);
  std::cerr << "best epoch " << res.best_epoch << " of " << res.epochs_run
            << (res.stopped_early ? " (stopped early)" : "") << "; validation "
            << brief(prov.metrics["validation_errors"], *ad) << "\nwrote " << o.out << " (checkpoint "
            << fopt.checkpoint << ")\n";
  return 0;
}

std::string joined_args(const CLI::App& app) {
  std::string s = "neuroservo train";
  for (const CLI::Option* opt : app.get_options()) {
    if (opt->count() == 0 || opt->get_name() == "--help") continue;
    s += " " + (opt->get_name().rfind("-", 0) == 0 ? opt->get_name() : std::string());
    for (const std::string& r : opt->results()) s += " " + r;
  }
  return s;
}

const neuroservo::cli::Registration reg{
    "train", "Train a region's spiking network (STBP) on a neuroservo dataset file",
    [](CLI::App& app) {
      auto o = std::make_shared<Options>();
      std::vector<std::string> modules;
      std::string help_modules;
      for (const Adapter& a : adapters()) {
        modules.push_back(a.module);
        help_modules += "\n  " + a.module + ": " + a.what_labels;
      }
      app.footer("Modules:" + help_modules +
                 "\nA checkpoint OUT.ckpt is written after every epoch; --resume continues it and "
                 "gives the model an uninterrupted run gives. The result depends on --seed, never "
                 "on --jobs.");
      app.add_option("module", o->module, "Region to train")
          ->required()
          ->check(CLI::IsMember(modules));
      app.add_option("--preset", o->preset,
                     "compact | paper (presets/<module>_<preset>.yaml) or a description file")
          ->capture_default_str();
      app.add_option("--data", o->data, "Training set (neuroservo dataset --module ...)")
          ->required()
          ->check(CLI::ExistingFile);
      app.add_option("--out", o->out, "Model file to write")->required();
      app.add_option("--epochs", o->epochs, "Most epochs")->capture_default_str()->check(CLI::Range(1, 100000));
      app.add_option("--batch", o->batch, "Minibatch size")->capture_default_str()->check(CLI::Range(1, 65536));
      app.add_option("--lr", o->lr, "Adam learning rate")->capture_default_str()->check(CLI::PositiveNumber);
      app.add_option("--seed", o->seed, "Shuffling seed")->capture_default_str();
      app.add_option("--val-split", o->val_split,
                     "Share of the data's episodes held out for validation and early stopping")
          ->capture_default_str()
          ->check(CLI::Range(0.01, 0.9));
      app.add_option("--patience", o->patience,
                     "Stop after this many epochs without a better validation loss (0: never)")
          ->capture_default_str()
          ->check(CLI::Range(0, 100000));
      app.add_option("-j,--jobs", o->jobs, "Threads (0: one per core)")
          ->capture_default_str()
          ->check(CLI::Range(0, 64));
      app.add_flag("--resume", o->resume, "Continue from OUT.ckpt");
      app.add_option("--member", o->member,
                     "pfc_predict: the ensemble member i (its LSM seed and structure; default 0)")
          ->check(CLI::Range(0, 1000));
      app.add_option("--recipe", o->recipe,
                     "The command that rebuilds this model, recorded in its provenance "
                     "(scripts/train-models passes itself)");
      return [o, &app] {
        try {
          return run(*o, joined_args(app));
        } catch (const std::exception& e) {
          std::cerr << "neuroservo train: " << e.what() << "\n";
          return 2;
        }
      };
    }};

}  // namespace
