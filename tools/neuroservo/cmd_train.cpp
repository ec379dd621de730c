/// @file cmd_train.cpp
/// `neuroservo train MODULE`: STBP training of a region's spiking network on a `neuroservo
/// dataset` file. Every module shares the run (snn::fit: epochs, early stopping on a held-out
/// split of whole episodes, a checkpoint after every epoch, --resume, determinism for a seed
/// whatever --jobs) and the model file's provenance; a module adapter says how dataset columns
/// become the network's input values and targets, and how decoded outputs become errors in
/// physical units. Modules with an adapter today: cerebellum, pfc_predict, pfc_summary (whose
/// inputs are the outputs of trained pfc_predict members, --members), pfc_plan (one subnetwork
/// a run, --subnet), v1, v1_fovea (V1's foveal stage), v1_axis (its axis stage), vh.
#include <CLI/CLI.hpp>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <map>
#include <random>
#include <set>
#include <nlohmann/json.hpp>
#include <random>
#include <thread>

#include "command.hpp"
#include "h5_read.hpp"
#include "plan_data.hpp"
#include "train_ppo.hpp"
#include "vh_data.hpp"
#include <neuroservo/regions/cerebellum_snn.hpp>
#include <neuroservo/regions/high_visual_cortex_snn.hpp>
#include <neuroservo/regions/prediction.hpp>
#include <neuroservo/regions/planning_snn.hpp>
#include <neuroservo/regions/prediction_snn.hpp>
#include <neuroservo/regions/summary_snn.hpp>
#include <neuroservo/regions/visual_cortex_fovea.hpp>
#include <neuroservo/regions/visual_cortex_snn.hpp>
#include <neuroservo/snn/description.hpp>
#include <neuroservo/snn/fit.hpp>
#include <neuroservo/snn/model_file.hpp>

namespace {

namespace fs = std::filesystem;
using namespace neuroservo;
namespace plan_data = neuroservo::cli::plan_data;
using nlohmann::json;

/// A data set in the network's coding, with the episode of every sample (for the split).
struct ModuleData {
  std::vector<std::vector<double>> inputs, targets;
  std::vector<long> episode;
  json facts = json::object();  ///< what the model's provenance must carry (e.g. s_T_um)
  /// Input rasters made by the module itself (images: V1), used instead of encoding `inputs`.
  std::vector<snn::Raster> rasters;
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
  /// Instead of `load`, for a module whose inputs are other trained networks' outputs
  /// (pfc_summary: the members' model files, --members).
  ModuleData (*load_members)(const cli::h5::In& f, const snn::NetworkDesc& desc,
                             const std::vector<std::string>& members,
                             const std::string& sigma_target) = nullptr;
  /// After training: what the module measures on the validation split for its provenance
  /// (pfc_summary: the σ calibration).
  json (*calibrate)(const snn::Network& net, const snn::Dataset& val) = nullptr;
  /// Instead of `load`, for a module whose crops take --fovea-bin (v1_fovea, v1_axis).
  ModuleData (*load_binned)(const cli::h5::In& f, const snn::NetworkDesc& desc, int bin) = nullptr;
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

// ---- pfc_summary ----------------------------------------------------------------------------

/// The members' predictions of every window of a pfc_predict data set (the member's network on
/// the window's full history, as PredictionMemberSnn's step at the window's last step), and the
/// window's truth. Each window keeps all members (half of them) or a random non-empty proper
/// subset (the other half, a fixed draw), so the summary learns to answer a lost member.
/// `sigma_target`: "error" (the realised error of the plain mean, scaled to a Gaussian's 68 %
/// radius: the shipped design) or "spread" (the present members' rms spread, the teacher's σ; for
/// the comparison in docs/snn.md).
ModuleData load_pfc_summary(const cli::h5::In& f, const snn::NetworkDesc& desc,
                            const std::vector<std::string>& members,
                            const std::string& sigma_target) {
  constexpr int H = regions::PfcPredictCoding::kHistory;
  const int n = regions::PfcSummaryCoding::slots(desc), q = regions::PfcSummaryCoding::horizon(desc);
  if (int(members.size()) != n)
    throw std::runtime_error("--members: " + std::to_string(members.size()) +
                             " model files given, the summary network has " + std::to_string(n) +
                             " member slots (give members 0 .. " + std::to_string(n - 1) +
                             ", in order)");
  std::vector<snn::Network> nets;
  ModuleData d;
  json info = json::array();
  for (int i = 0; i < n; ++i) {
    snn::Model m = snn::load_model(members[std::size_t(i)], "pfc_predict");
    const std::string where = "--members '" + members[std::size_t(i)] + "'";
    regions::PfcPredictCoding::check(m.network.description(), where);
    const json& mt = m.provenance.metrics;
    const int member = mt.contains("member") ? mt["member"].get<int>() : i;
    if (member != i)
      throw std::runtime_error(where + " is member " + std::to_string(member) + ", slot " +
                               std::to_string(i) + " takes member " + std::to_string(i) +
                               " (give the members in order)");
    if (regions::PfcPredictCoding::horizon(m.network.description()) != q)
      throw std::runtime_error(where + " predicts " +
                               std::to_string(regions::PfcPredictCoding::horizon(m.network.description())) +
                               " steps, the summary network q = " + std::to_string(q));
    info.push_back({{"file", fs::path(members[std::size_t(i)]).filename().string()},
                    {"member", member},
                    {"dataset_hash", m.provenance.dataset_hash},
                    {"created_utc", m.provenance.created_utc},
                    {"preset", m.provenance.preset},
                    {"T", m.network.steps()},
                    {"data", mt.value("data", json())}});
    nets.push_back(std::move(m.network));
  }
  std::vector<std::unique_ptr<snn::InferenceSession>> sessions;
  for (const auto& net : nets) sessions.push_back(std::make_unique<snn::InferenceSession>(net));
  const cli::h5::Array hist = f.read("history", H * 3), ep = f.read("episode", 1);
  const cli::h5::Array next = f.read("next");
  if (next.row_size() < std::size_t(3 * q))
    throw std::runtime_error("'" + f.path() + "': 'next' holds " +
                             std::to_string(next.row_size() / 3) + " steps, the summary has q = " +
                             std::to_string(q));
  std::mt19937_64 rng(0x5u);  // the subsets: a fixed draw, the same for every run on this data
  const unsigned all = (1u << n) - 1u;
  std::vector<std::vector<double>> ratio(static_cast<std::size_t>(q));  // |truth − c| / spread, all members
  for (std::size_t w = 0; w < hist.rows(); ++w) {
    std::array<Eigen::Vector3d, H> h;
    for (int k = 0; k < H; ++k)
      h[k] = Eigen::Vector3d(hist.at(w, 3 * k), hist.at(w, 3 * k + 1), hist.at(w, 3 * k + 2));
    std::vector<Eigen::Vector3d> truth;
    for (int j = 0; j < q; ++j)
      truth.emplace_back(next.at(w, 3 * j), next.at(w, 3 * j + 1), next.at(w, 3 * j + 2));
    std::vector<std::vector<Eigen::Vector3d>> pred(static_cast<std::size_t>(n));
    for (int i = 0; i < n; ++i) {
      const auto& desc_i = nets[std::size_t(i)].description();
      sessions[std::size_t(i)]->run(
          nets[std::size_t(i)].encode_input(regions::PfcPredictCoding::inputs(desc_i, h)));
      pred[std::size_t(i)] =
          regions::PfcPredictCoding::decode(desc_i, sessions[std::size_t(i)]->decoded(), h[H - 1]);
    }
    {  // the members' own spread (the teacher's σ) on these held-out windows, for calibration
      const regions::SummaryOut t = regions::PredictionSummary::summarise(0, pred, q);
      for (int j = 0; j < q; ++j)
        ratio[std::size_t(j)].push_back((truth[std::size_t(j)] - t.mean[std::size_t(j)]).norm() /
                                        std::max(t.sigma[std::size_t(j)], 1e-9));
    }
    unsigned mask = all;
    if (n > 1 && (rng() & 1u))
      mask = 1u + unsigned(rng() % (all - 1u));  // 1 .. all − 1: a non-empty proper subset
    std::vector<std::vector<Eigen::Vector3d>> by_slot(static_cast<std::size_t>(n));
    for (int i = 0; i < n; ++i)
      if (mask & (1u << i)) by_slot[std::size_t(i)] = pred[std::size_t(i)];
    const auto c = regions::PfcSummaryCoding::reference(by_slot, q);
    d.inputs.push_back(regions::PfcSummaryCoding::inputs(desc, by_slot));
    std::vector<double> sigma;  // empty: the realised error
    if (sigma_target == "spread") sigma = regions::PredictionSummary::summarise(0, by_slot, q).sigma;
    d.targets.push_back(regions::PfcSummaryCoding::targets(desc, c, truth, sigma));
    d.episode.push_back(long(ep.at(w)));
  }
  json spread = json::array();
  for (int j = 0; j < q; ++j) {
    auto& r = ratio[std::size_t(j)];
    std::sort(r.begin(), r.end());
    const auto share = [&](double k) {
      return double(std::upper_bound(r.begin(), r.end(), k) - r.begin()) / double(r.size());
    };
    spread.push_back({{"step", j + 1},
                      {"within_1_sigma", share(1.0)},
                      {"within_2_sigma", share(2.0)},
                      {"scale_for_68", r[std::size_t(0.6827 * double(r.size() - 1))]}});
  }
  d.facts["horizon"] = q;
  d.facts["member_slots"] = n;
  d.facts["members"] = info;
  d.facts["member_spread_calibration"] = spread;
  d.facts["subsets"] = "half of the windows all members, half a uniform non-empty proper subset";
  d.facts["sigma_target"] = sigma_target == "spread"
                                ? "spread: the present members' rms spread about their mean"
                                : "error: 1.177 |s_{t+j} - c_j|";
  return d;
}

std::map<std::string, double> pfc_summary_errors(const snn::NetworkDesc& desc,
                                                 const std::vector<double>& decoded,
                                                 const std::vector<double>& targets) {
  std::vector<Eigen::Vector3d> c_out, c_tg;
  std::vector<double> s_out, s_tg;
  regions::PfcSummaryCoding::split(desc, decoded, c_out, s_out);
  regions::PfcSummaryCoding::split(desc, targets, c_tg, s_tg);
  std::map<std::string, double> e;
  for (std::size_t j = 0; j < c_out.size(); ++j) {
    const std::string p = "p" + std::to_string(j + 1);
    const Eigen::Vector3d v = c_out[j] - c_tg[j];  // s^_j − s_j: the plain mean c_j cancels
    for (int a = 0; a < 3; ++a) e[p + "_" + std::string(1, "xyz"[a])] = v(a);
    e[p + "_norm"] = v.norm();
    e["plain_mean_" + p + "_norm"] = c_tg[j].norm();  // the members' plain mean, for scale
    e["sigma" + std::to_string(j + 1)] = s_out[j] - s_tg[j];
  }
  return e;
}

/// σ_j's held-out calibration: the factor that puts 68.3 % of the validation truths within
/// factor · σ_j of s̄_j (the network's raw σ is trained to a Gaussian's 68 % radius of the
/// error; this corrects what the error's shape and the fit leave), and the raw shares.
json pfc_summary_calibrate(const snn::Network& net, const snn::Dataset& val) {
  const auto& desc = net.description();
  const int q = regions::PfcSummaryCoding::horizon(desc);
  std::vector<std::vector<double>> ratio(static_cast<std::size_t>(q));
  auto ws = net.make_workspace();
  const std::size_t B = 256;
  for (std::size_t b = 0; b < val.size(); b += B) {
    const std::size_t e = std::min(val.size(), b + B);
    const snn::Matrix counts = net.forward_counts(val.inputs, b, e, *ws);
    for (std::size_t i = b; i < e; ++i) {
      const snn::Vector cc = counts.col(long(i - b));
      const std::vector<double> out = net.decode_output(cc);
      const std::vector<double> tg(val.targets[i].data(), val.targets[i].data() + val.targets[i].size());
      std::vector<Eigen::Vector3d> c_out, c_tg;
      std::vector<double> s_out, s_tg;
      regions::PfcSummaryCoding::split(desc, out, c_out, s_out);
      regions::PfcSummaryCoding::split(desc, tg, c_tg, s_tg);
      for (int j = 0; j < q; ++j)
        ratio[std::size_t(j)].push_back((c_out[std::size_t(j)] - c_tg[std::size_t(j)]).norm() /
                                        std::max(s_out[std::size_t(j)], 1e-9));
    }
  }
  json scale = json::array(), raw = json::array();
  for (int j = 0; j < q; ++j) {
    auto& r = ratio[std::size_t(j)];
    std::sort(r.begin(), r.end());
    const auto share = [&](double k) {
      return double(std::upper_bound(r.begin(), r.end(), k) - r.begin()) / double(r.size());
    };
    scale.push_back(r[std::size_t(0.6827 * double(r.size() - 1))]);
    raw.push_back({{"step", j + 1}, {"within_1_sigma", share(1.0)}, {"within_2_sigma", share(2.0)}});
  }
  return {{"sigma_scale", scale},
          {"sigma_raw_calibration_validation", raw},
          {"sigma_scale_rule", "68.27th percentile of |s^_j - s_j| / raw sigma_j on the validation "
                               "split (held-out episodes, members subsets as in training)"}};
}

// ---- v1 ---------------------------------------------------------------------------------------

/// v1.h5's frames, read sample by sample (a whole set as doubles would not fit in memory), and
/// what a V1 model records about them: the frame size and the cameras' scale (px per µm, as
/// Calibration::px_per_um: |dv_i/dz| of J_u), which the backend compares with its calibration.
class V1Frames {
 public:
  /// `n`: the samples the set's labels hold ('frames' must hold as many).
  V1Frames(const cli::h5::In& f, std::size_t n)
      : path_(f.path()), file_(f.path(), H5F_ACC_RDONLY), n_(n) {
    if (!file_.nameExists("frames"))
      throw std::runtime_error("'" + path_ + "': has no dataset 'frames'");
    frames_ = file_.openDataSet("frames");
    space_ = frames_.getSpace();
    if (space_.getSimpleExtentNdims() != 4 || (space_.getSimpleExtentDims(dims_), dims_[1] != 2))
      throw std::runtime_error("'" + path_ + "': 'frames' must be [N, 2, H, W] (two cameras)");
    if (dims_[0] != n_)
      throw std::runtime_error("'" + path_ + "': 'frames' and 'x' hold different sample counts");
    H5::Attribute ja = file_.openAttribute("J_u");
    std::vector<double> J(12);
    ja.read(H5::PredType::NATIVE_DOUBLE, J.data());
    facts_["frame_rows"] = rows();
    facts_["frame_cols"] = cols();
    facts_["px_per_um"] = {std::abs(J[3 * 1 + 2]), std::abs(J[3 * 3 + 2])};
    facts_["downscale"] = f.attr_double("downscale");
    buf_.resize(size_t(2) * rows() * cols());
  }
  int rows() const { return int(dims_[2]); }
  int cols() const { return int(dims_[3]); }
  std::size_t size() const { return n_; }
  const json& facts() const { return facts_; }
  /// Sample i's two frames, camera 1 then camera 2 (valid until the next read).
  const std::uint8_t* read(std::size_t i) {
    const hsize_t count[4] = {1, 2, dims_[2], dims_[3]}, start[4] = {i, 0, 0, 0};
    H5::DataSpace mem(4, count);
    space_.selectHyperslab(H5S_SELECT_SET, count, start);
    frames_.read(buf_.data(), H5::PredType::NATIVE_UINT8, mem, space_);
    return buf_.data();
  }
  std::string what() const {
    return "--data '" + path_ + "' (frames " + std::to_string(cols()) + " x " +
           std::to_string(rows()) + " px)";
  }

 private:
  std::string path_;
  H5::H5File file_;
  H5::DataSet frames_;
  H5::DataSpace space_;
  hsize_t dims_[4] = {0, 0, 0, 0};
  std::size_t n_;
  json facts_ = json::object();
  std::vector<std::uint8_t> buf_;
};

/// Codes v1.h5's frames (V1Coding) as they are read.
ModuleData load_v1(const cli::h5::In& f, const snn::NetworkDesc& desc) {
  regions::V1Coding::check(desc, "the network description");
  const cli::h5::Array x = f.read("x", 12), radius = f.read("radius_px", 4),
                       valid = f.read("valid", 4);
  V1Frames frames(f, x.rows());
  const int rows = frames.rows(), cols = frames.cols();
  const regions::V1Coding::Layout lay = regions::V1Coding::layout(
      desc, rows, cols, frames.what() + " for network '" + desc.name + "'");
  ModuleData d;
  d.facts = frames.facts();
  d.facts["bin"] = lay.bin;
  d.facts["binarisation"] = {{"threshold", regions::V1Coding::kThreshold},
                             {"background_block", regions::V1Coding::kBackgroundBlock}};
  for (std::size_t i = 0; i < frames.size(); ++i) {
    const std::uint8_t* buf = frames.read(i);
    d.rasters.push_back(regions::V1Coding::input(lay, buf, buf + size_t(rows) * cols));
    d.inputs.emplace_back();  // the rasters stand for them
    d.targets.push_back(regions::V1Coding::targets(desc, &x.v[12 * i], &radius.v[4 * i],
                                                   &valid.v[4 * i]));
    d.episode.push_back(long(i));  // independent states
  }
  return d;
}

/// What a crop stage's model records of its input (v1_fovea, v1_axis): the frames' facts, the
/// crop's binning and the binarisation; throws naming the file when a crop of P px (of the
/// frame) does not fit its frames.
json crop_stage_facts(const V1Frames& frames, int P, int bin, const std::string& stage) {
  if (frames.rows() < P || frames.cols() < P)
    throw std::runtime_error(frames.what() + " are smaller than the " + stage + "'s " +
                             std::to_string(P) + " x " + std::to_string(P) + " px crop");
  json facts = frames.facts();
  facts["bin"] = bin;
  facts["binarisation"] = {{"threshold", regions::V1Coding::kThreshold},
                           {"background_px", regions::V1FoveaCoding::kBackgroundPx},
                           {"binned_pixel", "1 where at least half of its bin x bin px are"}};
  return facts;
}

/// Sample i's two frames (V1Frames::read) binarised at bin 1, camera 1 then camera 2.
std::array<snn::BinaryImage, 2> binarised(V1Frames& frames, std::size_t i) {
  const std::uint8_t* buf = frames.read(i);
  const int rows = frames.rows(), cols = frames.cols();
  return {regions::V1FoveaCoding::binarise(buf, rows, cols),
          regions::V1FoveaCoding::binarise(buf + size_t(rows) * cols, rows, cols)};
}

/// Calls f(i, view, the binary frame of the view's camera, u, v, α) for every view of every
/// sample whose truth in x is finite, samples in order (the crop stages' loaders).
template <class F>
void for_each_true_view(V1Frames& frames, const cli::h5::Array& x, F&& f) {
  for (std::size_t i = 0; i < frames.size(); ++i) {
    const auto binary = binarised(frames, i);
    const double* xi = &x.v[12 * i];
    for (int view = 0; view < 4; ++view) {
      const int obj = view / 2, cam = view % 2;
      const double u = xi[4 * obj + 2 * cam], v = xi[4 * obj + 2 * cam + 1], alpha = xi[8 + view];
      if (std::isfinite(u) && std::isfinite(v) && std::isfinite(alpha))
        f(i, view, binary[size_t(cam)], u, v, alpha);
    }
  }
}

/// One crop sample of sample i: its raster and targets (no vector inputs), split with its frame.
void add_crop(ModuleData& d, snn::Raster raster, std::vector<double> targets, std::size_t i) {
  d.rasters.push_back(std::move(raster));
  d.inputs.emplace_back();
  d.targets.push_back(std::move(targets));
  d.episode.push_back(long(i));
}

// ---- v1_fovea ---------------------------------------------------------------------------------

/// Crops per view and frame, and the spread of their centres around the truth as shares of the
/// crop's side S (px of the frame): the global stage's errors were ≈ 15 px (u) and 8 px (v) std
/// in frame px (docs/snn.md), so the fine compact stage (S = 96) learns to find the end face from
/// up to S / 3.2 = 30 px away, N(0, S / 9.6 = 10 px) per axis, densest near the centre (where a
/// second pass, recentred on the first one's answer, looks); the wide stage (S = 192) from 60.
constexpr int kFoveaCropsPerView = 2;
constexpr double kFoveaSigma = 1.0 / 9.6, kFoveaClip = 1.0 / 3.2;

/// Every view of every frame of v1.h5, kFoveaCropsPerView times, each crop centred on the truth's
/// end face plus a seeded offset (by sample, view and crop: deterministic); a frame's crops share
/// its episode, so the split holds out whole frames.
/// `bin` (--fovea-bin): the crop's binning (1: the fine stage; 2: a wide one that reaches twice
/// as far), recorded in the model for the backend.
ModuleData load_v1_fovea(const cli::h5::In& f, const snn::NetworkDesc& desc, int bin) {
  using regions::V1FoveaCoding;
  V1FoveaCoding::check(desc, "the network description");
  const cli::h5::Array x = f.read("x", 12);
  V1Frames frames(f, x.rows());
  const int rows = frames.rows(), cols = frames.cols();
  const int P = desc.input_shape[1] * bin;  // the crop's side in px of the frame
  ModuleData d;
  d.facts = crop_stage_facts(frames, P, bin, "fovea");
  d.facts["crops"] = {{"size_px", P},
                      {"per_view", kFoveaCropsPerView},
                      {"offset_sigma_px", kFoveaSigma * P},
                      {"offset_clip_px", kFoveaClip * P}};
  for_each_true_view(frames, x, [&](std::size_t i, int view, const snn::BinaryImage& binary,
                                    double u, double v, double alpha) {
    std::mt19937_64 rng(0x51ed2701u ^ (std::uint64_t(i) << 8) ^ std::uint64_t(view));
    std::normal_distribution<double> off(0.0, kFoveaSigma * P);
    for (int k = 0; k < kFoveaCropsPerView; ++k) {
      const double du = std::clamp(off(rng), -kFoveaClip * P, kFoveaClip * P),
                   dv = std::clamp(off(rng), -kFoveaClip * P, kFoveaClip * P);
      const V1FoveaCoding::Crop c =
          V1FoveaCoding::crop_at(desc, view, u + du, v + dv, rows, cols, bin);
      add_crop(d, V1FoveaCoding::input(binary, c), V1FoveaCoding::targets(desc, c, u, v, alpha), i);
    }
  });
  return d;
}

/// du, dv (px of the frame), alpha (rad, wrapped) and position_rms = sqrt((du² + dv²) / 2).
std::map<std::string, double> v1_fovea_errors(const snn::NetworkDesc& desc,
                                              const std::vector<double>& out,
                                              const std::vector<double>& target) {
  std::map<std::string, double> e;
  double pos2 = 0;
  for (std::size_t k = 0; k < desc.output_coding.size(); ++k) {
    const std::string& n = desc.output_coding[k].name;
    double v = out[k] - target[k];
    if (n == "alpha") v = std::remainder(v, 2.0 * M_PI);
    else pos2 += v * v;
    e[n] = v;
  }
  e["position_rms"] = std::sqrt(pos2 / 2.0);
  return e;
}

// ---- v1_axis ----------------------------------------------------------------------------------

/// Crop centres per view and frame, where along the axis and how far off it, in the view's
/// radius R (the truth's radius_px, so the rule holds at any zoom or downscale): uniform between
/// kAxisNear and kAxisFar behind the truth's end face (and no further than the body's projected
/// length less half a crop, so the crop holds body), then off the axis along its normal by
/// N(0, kAxisSigma) clipped to ±kAxisClip. The backend's points (axis_near_radii 2.25,
/// axis_far_radii 6.4: 56 and 160 px at downscale 4, R ≈ 25 px) sit on the foveal stages'
/// estimate, whose lateral error at 160 px is the end face's (≈ 1 px) plus 160 px × their α
/// error (0.025 rad std): ≈ 4 px = 0.16 R.
constexpr int kAxisCropsPerView = 2;
constexpr double kAxisNear = 1.6, kAxisFar = 8.0, kAxisSigma = 0.2, kAxisClip = 0.6;

/// Every view of every frame of v1.h5, kAxisCropsPerView crops each whose whole crop lies in the
/// frame (as the backend's), centred on the truth's axis as above (seeded by sample, view and
/// crop); the target is the axis's vertical offset at the crop's middle column
/// (V1AxisCoding::offset). The body's projected length comes from the set's pose, J_u and
/// length_um (the data's exact camera model).
ModuleData load_v1_axis(const cli::h5::In& f, const snn::NetworkDesc& desc, int bin) {
  using regions::V1AxisCoding;
  using regions::V1FoveaCoding;
  V1AxisCoding::check(desc, "the network description");
  const cli::h5::Array x = f.read("x", 12), pose = f.read("pose", 10),
                       radius = f.read("radius_px", 4);
  V1Frames frames(f, x.rows());
  const std::vector<double> J = f.attr_doubles("J_u", 12), L = f.attr_doubles("length_um", 2);
  const int rows = frames.rows(), cols = frames.cols();
  const int S = desc.input_shape[1] * bin;  // the crop's side in px of the frame
  const double half = 0.5 * S;
  ModuleData d;
  d.facts = crop_stage_facts(frames, S, bin, "axis stage");
  d.facts["crops"] = {{"size_px", S},
                      {"per_view", kAxisCropsPerView},
                      {"along_axis_radii", {kAxisNear, kAxisFar}},
                      {"off_axis_sigma_radii", kAxisSigma},
                      {"off_axis_clip_radii", kAxisClip}};
  long skipped = 0;
  for_each_true_view(frames, x, [&](std::size_t i, int view, const snn::BinaryImage& binary,
                                    double u, double v, double alpha) {
    const int obj = view / 2, cam = view % 2;
    const double R = radius.v[4 * i + size_t(view)];
    if (!(R > 0)) return;
    // The body's far end in this camera: J_u's rows of the camera times L·d (pose: x, y, z,
    // yaw, pitch; d = [cos p cos y, cos p sin y, sin p]).
    const double yaw = pose.v[10 * i + 5 * obj + 3], pitch = pose.v[10 * i + 5 * obj + 4];
    const double dw[3] = {std::cos(pitch) * std::cos(yaw), std::cos(pitch) * std::sin(yaw),
                          std::sin(pitch)};
    double du = 0, dv = 0;
    for (int k = 0; k < 3; ++k) {
      du += J[3 * (2 * cam) + k] * L[size_t(obj)] * dw[k];
      dv += J[3 * (2 * cam + 1) + k] * L[size_t(obj)] * dw[k];
    }
    const double near = kAxisNear * R, far = std::min(kAxisFar * R, std::hypot(du, dv) - half);
    // No body to crop beyond half a crop, or an axis too near vertical for an offset target.
    if (far < near || !std::isfinite(V1AxisCoding::offset(V1FoveaCoding::Crop{}, u, v, alpha))) {
      skipped += kAxisCropsPerView;
      return;
    }
    std::mt19937_64 rng(0xa815u ^ (std::uint64_t(i) << 8) ^ std::uint64_t(view));
    std::uniform_real_distribution<double> along(near, far);
    std::normal_distribution<double> off(0.0, kAxisSigma * R);
    const double ca = std::cos(alpha), sa = std::sin(alpha);
    for (int k = 0; k < kAxisCropsPerView; ++k) {
      const double D = along(rng), e = std::clamp(off(rng), -kAxisClip * R, kAxisClip * R);
      const double qu = u + D * ca - e * sa, qv = v + D * sa + e * ca;
      if (qu < half || qv < half || qu > cols - half || qv > rows - half) {
        ++skipped;
        continue;
      }
      const V1FoveaCoding::Crop c = V1FoveaCoding::crop_at(desc, view, qu, qv, rows, cols, bin);
      add_crop(d, V1FoveaCoding::input(binary, c), V1AxisCoding::targets(desc, c, u, v, alpha), i);
    }
  });
  d.facts["crops"]["skipped"] = skipped;
  return d;
}

std::map<std::string, double> v1_axis_errors(const snn::NetworkDesc&, const std::vector<double>& out,
                                             const std::vector<double>& target) {
  return {{"dv", out.at(0) - target.at(0)}};
}

// ---- pfc_plan (one subnetwork a run) -------------------------------------------------------

using regions::PfcPlanCoding;

using plan_data::row10;
using plan_data::state_row;
using plan_data::summary_row;

/// The intrusion subnetwork trains on the states whose summary comes within this of s_T: the
/// gate silences the block beyond s_T, so the others teach it nothing.
constexpr double kIntrusionBand = 100.0;

ModuleData load_pfc_plan(const cli::h5::In& f, const snn::NetworkDesc& desc) {
  const PfcPlanCoding::Subnet sub = PfcPlanCoding::check(desc, "the description");
  const std::vector<PfcPlanCoding::OutputSlot> slots = PfcPlanCoding::output_slots(desc);
  const double s_T = f.attr_double("s_T_um"), tau_max = f.attr_double("tau_max");
  const cli::h5::Array ep = f.read("episode", 1);
  ModuleData d;
  d.facts = {{"subnet", PfcPlanCoding::name(sub)}, {"s_T_um", s_T}, {"tau_max", tau_max},
             {"saturation", "priority"}};
  const std::size_t n = ep.rows();
  if (sub == PfcPlanCoding::Subnet::attraction) {
    // Eq. 16 alone: PlanningTeacher with its rules off, on the set's rig and gains.
    const cli::h5::Array x = f.read("x", 12), xp = f.read("x_prev", 12), xd = f.read("x_d", 12);
    regions::PlanningTeacher teacher = plan_data::eq16_teacher(f);
    // Two turns: up to ±0.5 rad, and up to ±0.08 rad (the last few hundredths of a rad the goal
    // tolerance, 0.02 rad, needs: with the wide turns alone the closed loop stopped 0.02–0.03 rad
    // short, the block silent there).
    constexpr double kGoalBand = 8.0;
    constexpr std::array<double, 2> kTurns{0.5, 0.08};
    long turned = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const task::StateX xt = state_row(x, i), xpt = state_row(xp, i), xdt = state_row(xd, i);
      const Eigen::VectorXd t1 = plan_data::eq16(teacher, xt, xpt, xdt);
      d.inputs.push_back(PfcPlanCoding::attraction_inputs(desc, xt, xpt, xdt));
      d.targets.push_back(PfcPlanCoding::targets(slots, PfcPlanCoding::bounded(t1, tau_max)));
      d.episode.push_back(long(ep.at(i)));
      // States at the goal position with the angles off: the teacher's episodes turn while they
      // travel, so without these (0.02 % of a set) the block never learns to turn once the
      // translation is done (measured: every closed-loop goal missed on the angles). Each state
      // within kGoalBand px of x_d in every image coordinate is added once per kTurns with x_d's
      // positions and its angles turned by up to ±turn rad, no motion (x_{t−1} = x_t).
      double e_max = 0;
      for (int j = 0; j < 8; ++j) e_max = std::max(e_max, std::abs(xdt[j] - xt[j]));
      if (e_max >= kGoalBand) continue;
      std::mt19937_64 rng(0x9e3779b97f4a7c15ull ^ std::uint64_t(i));  // by index: deterministic
      for (const double turn : kTurns) {
        task::StateX xa = xdt;
        for (int j = 8; j < 12; ++j)
          xa[j] = std::remainder(xdt[j] + turn * (2.0 * double(rng() >> 11) * 0x1.0p-53 - 1.0),
                                 2 * M_PI);
        Eigen::VectorXd ta;
        try {
          ta = plan_data::eq16(teacher, xa, xa, xdt);
        } catch (const std::invalid_argument&) {
          continue;  // turned onto a camera's view axis: α undefined, no such state
        }
        d.inputs.push_back(PfcPlanCoding::attraction_inputs(desc, xa, xa, xdt));
        d.targets.push_back(PfcPlanCoding::targets(slots, PfcPlanCoding::bounded(ta, tau_max)));
        d.episode.push_back(long(ep.at(i)));
        ++turned;
      }
    }
    d.facts["labels_from"] = "PlanningTeacher eq. 16 (rules off), exact calibration of rig_config";
    d.facts["turned_states"] = turned;
    return d;
  }
  const cli::h5::Array p1 = f.read("tau_p1", 10), p2 = f.read("tau_p2", 10);
  if (sub == PfcPlanCoding::Subnet::intrusion) {
    const cli::h5::Array mean = f.read("pred_mean"), sigma = f.read("pred_sigma"),
                         members = f.read("pred_members", 1);
    long kept = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const regions::SummaryOut s = summary_row(mean, sigma, members, i);
      if (s.members < 1) continue;
      double r_min = std::numeric_limits<double>::infinity();
      for (const auto& m : s.mean) r_min = std::min(r_min, m.norm());
      if (r_min > s_T + kIntrusionBand) continue;
      const Eigen::Vector3d tilde(p2.at(i, 3), p2.at(i, 4), p2.at(i, 5));
      d.inputs.push_back(PfcPlanCoding::intrusion_inputs(desc, s, s_T));
      d.targets.push_back(PfcPlanCoding::targets(slots, PfcPlanCoding::bounded_tilde(tilde, tau_max)));
      d.episode.push_back(long(ep.at(i)));
      ++kept;
    }
    d.facts["kept"] = "states with min r_bar <= s_T + " + std::to_string(int(kIntrusionBand)) +
                      " um: " + std::to_string(kept) + " of " + std::to_string(n);
    return d;
  }
  const cli::h5::Array p = f.read("tau_p", 10);
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d tilde(p2.at(i, 3), p2.at(i, 4), p2.at(i, 5));
    d.inputs.push_back(PfcPlanCoding::saturation_inputs(
        desc, PfcPlanCoding::bounded(row10(p1, i), tau_max),
        PfcPlanCoding::bounded_tilde(tilde, tau_max)));
    d.targets.push_back(PfcPlanCoding::targets(slots, row10(p, i)));
    d.episode.push_back(long(ep.at(i)));
  }
  return d;
}

// ---- vh ---------------------------------------------------------------------------------------

ModuleData load_vh(const cli::h5::In& f, const snn::NetworkDesc& desc) {
  const cli::h5::Array x = f.read("x", 12), sph = f.read("sph", 3), s = f.read("s", 3);
  if (x.rows() != sph.rows())
    throw std::runtime_error("'" + f.path() + "': 'x' has " + std::to_string(x.rows()) +
                             " samples, 'sph' " + std::to_string(sph.rows()));
  const regions::Calibration cal = cli::vh_calibration(f);
  // States along loop episodes (dataset --vh-episodes) carry their episode, so the split holds
  // out whole episodes; a sampler-only set's states are independent.
  std::optional<cli::h5::Array> ep;
  if (f.has("episode")) {
    ep = f.read("episode", 1);
    if (ep->rows() != x.rows())
      throw std::runtime_error("'" + f.path() + "': 'x' has " + std::to_string(x.rows()) +
                               " samples, 'episode' " + std::to_string(ep->rows()));
  }
  ModuleData d;
  d.facts["calibration"] = regions::VhCoding::calibration_facts(cal);
  for (std::size_t i = 0; i < x.rows(); ++i) {
    task::StateX xi;
    for (int k = 0; k < 12; ++k) xi(k) = x.at(i, std::size_t(k));
    d.inputs.push_back(regions::VhCoding::inputs(desc, cal, xi));
    d.targets.push_back(regions::VhCoding::targets(desc, {s.at(i, 0), s.at(i, 1), s.at(i, 2)},
                                                   {sph.at(i, 0), sph.at(i, 1), sph.at(i, 2)}));
    d.episode.push_back(ep ? long(ep->at(i)) : long(i));
  }
  return d;
}

/// Per output: decoded − truth (angles wrapped, so a's ±π is no error), in px of the frames and
/// rad; position_rms / alpha_rms over the 8 coordinates / 4 angles of a sample; valid_wrong: share
/// of the 4 views whose published flag differs from the truth's.
std::map<std::string, double> v1_errors(const snn::NetworkDesc& desc,
                                        const std::vector<double>& out,
                                        const std::vector<double>& target) {
  std::map<std::string, double> e;
  double pos2 = 0, ang2 = 0, wrong = 0;
  for (std::size_t k = 0; k < desc.output_coding.size(); ++k) {
    const std::string& n = desc.output_coding[k].name;
    double v = out[k] - target[k];
    if (n.rfind("alpha_", 0) == 0) {
      v = std::remainder(v, 2.0 * M_PI);
      ang2 += v * v;
    } else if (n.rfind("valid_", 0) == 0) {
      wrong += double((out[k] >= 0.5) != (target[k] >= 0.5));
    } else if (n.rfind("radius_", 0) != 0) {
      pos2 += v * v;
    }
    e[n] = v;
  }
  e["position_rms"] = std::sqrt(pos2 / 8.0);
  e["alpha_rms"] = std::sqrt(ang2 / 4.0);
  e["valid_wrong"] = wrong / 4.0;
  return e;
}

std::map<std::string, double> pfc_plan_errors(const snn::NetworkDesc& desc,
                                              const std::vector<double>& decoded,
                                              const std::vector<double>& targets) {
  const std::vector<PfcPlanCoding::OutputSlot> slots = PfcPlanCoding::output_slots(desc);
  const Eigen::VectorXd a = PfcPlanCoding::decode(slots, decoded), b = PfcPlanCoding::decode(slots, targets);
  std::map<std::string, double> e;
  const std::string out0 = desc.output_coding.at(0).name;
  if (a.size() == 3) {  // intrusion: τ̃ → the drive [−τ̃; τ̃; 0]
    const char* ax = "xyz";
    for (int i = 0; i < 3; ++i) e[std::string("tau_p2_") + ax[i]] = a[i] - b[i];
    e["tau_p2_norm"] = std::sqrt(2.0) * (a - b).norm();
    return e;
  }
  const std::string l = out0.rfind("tau_p1_", 0) == 0 ? "tau_p1" : "tau_p";
  const Eigen::VectorXd d = a - b;
  for (int i = 0; i < 10; ++i) e[l + "_" + std::to_string(i)] = d[i];
  e[l + "_norm"] = d.norm();
  e[l + "_trans_norm"] = d.head<6>().norm();
  e[l + "_rot_norm"] = d.tail<4>().norm();
  return e;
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
      {"pfc_summary", "pfc_predict",
       "targets: the true distances s_{t+j} (rig truth) as s_{t+j} - c_j, c_j the plain mean of "
       "the members present, and sigma_j = 1.177 |s_{t+j} - c_j| (the 68 % radius of a Gaussian "
       "error with that mean norm); inputs: the trained members' (--members, in order 0..n-1) "
       "predictions on each window of a pfc_predict.h5 the members never trained on, relative "
       "to c_j, each member's presence, and c_j - c_{j-1}; half of the windows drop a random "
       "proper subset of the members. After training, sigma's calibration factor on the "
       "validation split is stored (sigma_scale)",
       nullptr, &pfc_summary_errors, "um", {"p1_norm", "plain_mean_p1_norm", "sigma1"},
       &load_pfc_summary, &pfc_summary_calibrate},
      {"v1", "v1",
       "targets: the rig's truth (x: end-face centres u, v per object and camera in px of the "
       "frames, axis angles alpha in rad; radius_px; valid), not the teacher; input: both "
       "frames binarised (bin, background flattening, threshold: regions/visual_cortex_snn.hpp) "
       "and stitched as spikes; from v1.h5 (frames, x, radius_px, valid); the frames' size must "
       "fit the preset's input, and the model records it with the cameras' px/um",
       &load_v1, &v1_errors, "px of the frames, rad", {"position_rms", "alpha_rms", "radius_a1"}},
      {"v1_fovea", "v1",
       "V1's foveal stage (regions/visual_cortex_fovea.hpp): targets: the rig's truth end-face "
       "centre as its offset (du, dv, px of the frame) from the centre of a P x P px crop (96 in the compact preset), and the "
       "axis angle alpha (rad), object a's crops mirrored left-right; inputs: the crop of the "
       "frame binarised (at bin 1, then --fovea-bin), centred on the truth plus N(0, S/9.6) per "
       "axis clipped to +-S/3.2 (S the crop's side in px: 10 and 30 for the fine compact "
       "stage), twice per view; from v1.h5 (frames, x)",
       nullptr, &v1_fovea_errors, "px of the frames, rad", {"position_rms", "du", "dv", "alpha"},
       nullptr, nullptr, &load_v1_fovea},
      {"v1_axis", "v1",
       "V1's axis stage (regions/visual_cortex_fovea.hpp, V1AxisCoding): target: the truth's "
       "axis's vertical offset dv (px of the frame) from the centre of a P x P px crop (64 in "
       "the compact preset) at its middle column; inputs: the crop of the frame binarised (at "
       "bin 1, then --fovea-bin), object a's mirrored left-right, centred 1.6-8 radii R behind "
       "the truth's end face along its axis (within the body's projected length less half a "
       "crop, from pose, J_u, length_um) and N(0, 0.2 R) off it, clipped to +-0.6 R, twice per "
       "view, only crops wholly in the frame; from v1.h5 (frames, x, pose, radius_px)",
       nullptr, &v1_axis_errors, "px of the frames", {"dv"}, nullptr, nullptr, &load_v1_axis},
      {"pfc_plan", "plan",
       "one subnetwork a run (--subnet, a model each), from plan.h5 (s_T_um, tau_max, gains_yaml, "
       "rig_config). attraction: inputs x_d - x_t, x_{t-1} - x_t, x_t (x, x_d, x_prev), target "
       "eq. 16's tau_p1 of PlanningTeacher with its rules off (all views seen, no retreat, full "
       "boundary attraction), recomputed on the data's exact calibration and gains, bounded to "
       "tau_max; plus every state within 8 px of x_d again at x_d's positions with its angles "
       "turned by up to 0.5 rad and once more by up to 0.08 rad (labels the same way). intrusion: inputs the summary (pred_mean, pred_sigma: r_bar, d_bar, sigma per "
       "step, min r_bar) + s_T, target tau~ of the data's tau_p2 (eq. 17) bounded to |tau_p2| <= "
       "tau_max; only states with min r_bar <= s_T + 100 um (the gate silences the rest). "
       "saturation: inputs the data's tau_p1 (after the teacher's rules) bounded to tau_max and "
       "tau~ of its bounded tau_p2, target the data's tau_p (eq. 19, priority). Errors in um/s "
       "(rotations rad/s)",
       &load_pfc_plan, &pfc_plan_errors, "um/s, rad/s",
       {"tau_p1_norm", "tau_p1_trans_norm", "tau_p2_norm", "tau_p_norm", "tau_p_trans_norm"}},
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
  /// More training sets of the same module (e.g. dataset --from-traces), appended after --data's
  /// states with their episodes kept apart.
  std::vector<std::string> add_data;
  int epochs = 40, batch = 32, jobs = 0, patience = 5;
  int member = -1;  ///< pfc_predict: the ensemble member (-1: not given, member 0)
  std::vector<std::string> members;  ///< pfc_summary: the members' model files, member 0 first
  std::string sigma_target = "error";  ///< pfc_summary: what σ is trained to (error | spread)
  std::string subnet;  ///< pfc_plan: attraction | intrusion | saturation
  int fovea_bin = 1;   ///< v1_fovea: the crop's binning
  double lr = 1e-3, val_split = 0.1;
  std::string lr_schedule = "constant";  ///< snn::TrainOptions::lr_schedule
  double lr_final = 0.05;                ///< cosine: the last rate as a share of --lr
  std::string val_pick = "spread";  ///< snn::held_out_episodes
  std::uint64_t seed = 1;
  bool resume = false;
  std::string recipe;  ///< how the model is rebuilt (provenance), e.g. scripts/train-models
  bool ppo = false;    ///< the second stage: PPO fine-tuning of --from (train_ppo.hpp)
  cli::train_ppo::Options ppo_options;
  std::vector<CLI::Option*> stbp_only;  ///< options that --ppo does not take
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
    d.inputs.push_back(md.rasters.empty() ? net.encode_input(md.inputs[i]) : md.rasters[i]);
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
  if (!o.subnet.empty() && o.module != "pfc_plan")
    throw std::runtime_error("--subnet is for pfc_plan (its subnetworks), not " + o.module);
  if (o.module == "pfc_plan" && o.subnet.empty())
    throw std::runtime_error("train pfc_plan needs --subnet attraction|intrusion|saturation "
                             "(one model a subnetwork)");
  const std::string preset_stem =
      o.module == "pfc_plan" ? o.module + "_" + o.subnet : o.module;  // pfc_plan_<subnet>_<preset>
  const std::string desc_path = (o.preset == "compact" || o.preset == "paper")
                                    ? snn::presets_dir() + "/" + preset_stem + "_" + o.preset + ".yaml"
                                    : o.preset;
  snn::NetworkDesc desc = snn::load_description(desc_path);
  if (desc.module != o.module)
    throw std::runtime_error("--preset '" + desc_path + "' describes module '" + desc.module +
                             "', not '" + o.module + "'");
  if (o.module == "cerebellum") regions::CerebellumCoding::check(desc, desc_path);
  if (o.module == "pfc_summary") regions::PfcSummaryCoding::check(desc, desc_path);
  if (!o.members.empty() != (o.module == "pfc_summary"))
    throw std::runtime_error(o.module == "pfc_summary"
                                 ? "train pfc_summary needs --members (the members' model files, "
                                   "member 0 first: neuroservo train pfc_predict --member i)"
                                 : "--members is for pfc_summary, not " + o.module);
  if (o.module == "v1") regions::V1Coding::check(desc, desc_path);
  if (o.module == "v1_fovea") regions::V1FoveaCoding::check(desc, desc_path);
  if (o.module == "v1_axis") regions::V1AxisCoding::check(desc, desc_path);
  if (o.fovea_bin != 1 && o.module != "v1_fovea" && o.module != "v1_axis")
    throw std::runtime_error("--fovea-bin is for v1_fovea and v1_axis (V1's crop stages), not " +
                             o.module);
  if (o.module == "pfc_plan") {
    const auto s = PfcPlanCoding::check(desc, desc_path);
    if (s != PfcPlanCoding::parse(o.subnet))
      throw std::runtime_error("--preset '" + desc_path + "' is the " + PfcPlanCoding::name(s) +
                               " subnetwork, not --subnet " + o.subnet);
  }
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

  // Each file's samples and what the provenance says of it (file, generator, seed).
  auto load_file = [&](const std::string& path, const std::string& option, json& source) {
    const cli::h5::In f(path);
    const std::string dm = f.attr_string("module");
    if (dm != ad->dataset_module)
      throw std::runtime_error(option + " '" + path + "' is a '" + dm + "' dataset; train " +
                               o.module + " needs a '" + ad->dataset_module +
                               "' one (neuroservo dataset --module " + ad->dataset_module + ")");
    ModuleData d = ad->load_members  ? ad->load_members(f, desc, o.members, o.sigma_target)
                   : ad->load_binned ? ad->load_binned(f, desc, o.fovea_bin)
                                     : ad->load(f, desc);
    if (d.inputs.empty()) throw std::runtime_error(option + " '" + path + "' has no samples");
    source = {{"file", fs::path(path).filename().string()},
              {"generator", f.attr_string("generator")},
              {"seed", f.attr_double("seed")}};
    return d;
  };
  json data_source;
  ModuleData md = load_file(o.data, "--data", data_source);
  for (const std::string& more : o.add_data) {
    json added;
    ModuleData d = load_file(more, "--add-data", added);
    data_source["added"].push_back(std::move(added));
    // What the model records of its data (the calibration VH's stage applied, s_T, ...) must
    // hold for every file, or the network learns two rigs at once.
    if (d.facts != md.facts)
      throw std::runtime_error("--add-data '" + more + "' does not match --data '" + o.data +
                               "': " + d.facts.dump() + " against " + md.facts.dump() +
                               " (a set of another rig or task)");
    const long offset = *std::max_element(md.episode.begin(), md.episode.end()) + 1;
    for (std::size_t i = 0; i < d.inputs.size(); ++i) {
      md.inputs.push_back(std::move(d.inputs[i]));
      md.targets.push_back(std::move(d.targets[i]));
      md.episode.push_back(offset + d.episode[i]);
    }
    if (md.rasters.empty() != d.rasters.empty())
      throw std::runtime_error("--add-data '" + more + "': a set of another layout than --data's");
    for (auto& r : d.rasters) md.rasters.push_back(std::move(r));
  }

  // Held out by whole episodes (snn::held_out_episodes, --val-pick).
  std::set<long> held_out;
  size_t n_eps = 0;
  {
    std::vector<long> eps = md.episode;
    std::sort(eps.begin(), eps.end());
    eps.erase(std::unique(eps.begin(), eps.end()), eps.end());
    n_eps = eps.size();
    try {
      held_out = snn::held_out_episodes(eps, o.val_split, o.val_pick);
    } catch (const std::invalid_argument& e) {
      throw std::runtime_error(std::string("--val-split/--val-pick: ") + e.what());
    }
  }
  const size_t n_val_eps = held_out.size();
  std::vector<size_t> tr, va;
  for (size_t i = 0; i < md.episode.size(); ++i)
    (held_out.count(md.episode[i]) ? va : tr).push_back(i);

  snn::Network net(desc);
  const snn::Dataset train = to_dataset(net, md, tr), val = to_dataset(net, md, va);
  snn::TrainOptions topt;
  topt.epochs = o.epochs;
  topt.batch_size = o.batch;
  topt.learning_rate = o.lr;
  topt.lr_schedule = o.lr_schedule;
  topt.lr_final_share = o.lr_final;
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
            << n_eps << " episodes held out, " << o.val_pick << "), " << topt.threads << " threads\n";
  const auto t0 = std::chrono::steady_clock::now();
  snn::Network probe(desc);  // decoded errors of each epoch's parameters
  const snn::FitResult res = snn::fit(net, train, val, topt, fopt, [&](const snn::EpochReport& e) {
    std::string errs;
    if (e.seconds > 0) {
      // Only live epochs: the network holds their parameters now (replayed ones do not).
      probe.set_parameters(net.parameters());
      errs = "  val " + brief(error_summary(probe, val, *ad), *ad);
    }
    std::fprintf(stderr, "epoch %3ld/%d  lr %.2e  loss train %.6f  val %.6f%s%s  %.1f s\n",
                 e.epoch, o.epochs, topt.learning_rate_at(e.epoch - 1), e.train_loss, e.val_loss,
                 errs.c_str(), e.best ? "  (best)" : "", e.seconds);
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
  if (ad->calibrate) prov.metrics.update(ad->calibrate(net, val));
  prov.metrics["error_units"] = ad->units;
  prov.metrics["epochs_run"] = res.epochs_run;
  prov.metrics["stopped_early"] = res.stopped_early;
  prov.metrics["train_samples"] = train.size();
  prov.metrics["val_samples"] = val.size();
  prov.metrics["val_pick"] = o.val_pick;
  prov.metrics["val_episodes"] = n_val_eps;
  prov.metrics["data"] = data_source;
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
                 "on --jobs.\n" + cli::train_ppo::help());
      app.add_option("module", o->module, "Region to train")
          ->required()
          ->check(CLI::IsMember(modules));
      app.add_option("--preset", o->preset,
                     "compact | paper (presets/<module>_<preset>.yaml) or a description file")
          ->capture_default_str();
      o->stbp_only.push_back(
          app.add_option("--data", o->data, "Training set (neuroservo dataset --module ...); "
                                            "required without --ppo")
              ->check(CLI::ExistingFile));
      o->stbp_only.push_back(
          app.add_option("--add-data", o->add_data,
                         "More training sets of the same module and rig (e.g. neuroservo dataset "
                         "--module vh --from-traces), appended after --data's, their episodes "
                         "kept apart (repeatable)")
              ->check(CLI::ExistingFile)
              ->take_all());
      app.add_option("--out", o->out, "Model file to write")->required();
      app.add_option("--epochs", o->epochs, "Most epochs")->capture_default_str()->check(CLI::Range(1, 100000));
      app.add_option("--batch", o->batch, "Minibatch size")->capture_default_str()->check(CLI::Range(1, 65536));
      app.add_option("--lr", o->lr, "Adam learning rate")->capture_default_str()->check(CLI::PositiveNumber);
      app.add_option("--lr-schedule", o->lr_schedule,
                     "learning rate over the epochs: constant, or cosine (from --lr down to "
                     "--lr-final x --lr at --epochs; early stopping may end it sooner)")
          ->capture_default_str()
          ->check(CLI::IsMember(snn::kLrSchedules));
      app.add_option("--lr-final", o->lr_final, "cosine: the last epochs' rate as a share of --lr, in [0, 1]")
          ->capture_default_str()
          ->check(CLI::Range(0.0, 1.0));
      app.add_option("--seed", o->seed, "Shuffling seed")->capture_default_str();
      app.add_option("--val-split", o->val_split,
                     "Share of the data's episodes held out for validation and early stopping")
          ->capture_default_str()
          ->check(CLI::Range(0.01, 0.9));
      app.add_option("--val-pick", o->val_pick,
                     "Which episodes are held out: spread (low-discrepancy over the data's episode "
                     "order, so alternating kinds are all held out) or stride (every "
                     "(1/val-split)-th; the earlier rule, to rebuild models made with it)")
          ->capture_default_str()
          ->check(CLI::IsMember(neuroservo::snn::kValPickValues));
      app.add_option("--patience", o->patience,
                     "Stop after this many epochs without a better validation loss (0: never)")
          ->capture_default_str()
          ->check(CLI::Range(0, 100000));
      app.add_option("-j,--jobs", o->jobs, "Threads (0: one per core)")
          ->capture_default_str()
          ->check(CLI::Range(0, 64));
      app.add_flag("--resume", o->resume, "Continue from OUT.ckpt");
      app.add_flag("--ppo", o->ppo,
                   "The second stage: PPO fine-tuning of --from on intrusion episodes (cerebellum)");
      cli::train_ppo::add_options(app, o->ppo_options);
      app.add_option("--member", o->member,
                     "pfc_predict: the ensemble member i (its LSM seed and structure; default 0)")
          ->check(CLI::Range(0, 1000));
      app.add_option("--members", o->members,
                     "pfc_summary: the trained members' model files, member 0 first (their "
                     "predictions on --data are the summary's inputs; --data must be a set they "
                     "never trained on)")
          ->check(CLI::ExistingFile);
      app.add_option("--sigma-target", o->sigma_target,
                     "pfc_summary: what sigma_j is trained to: error (1.177 |s_{t+j} - c_j|, the "
                     "68 % radius of the plain mean's realised error) or spread (the members' rms "
                     "spread, the teacher's sigma); either is then calibrated on the validation "
                     "split")
          ->capture_default_str()
          ->check(CLI::IsMember({"error", "spread"}));
      app.add_option("--fovea-bin", o->fovea_bin,
                     "v1_fovea, v1_axis: the crop's binning, recorded in the model: 1 (a crop "
                     "of P x P px of the frame: the fine and axis stages) or more (a wide stage: "
                     "P bin x P bin px, binned; it reaches bin times as far)")
          ->capture_default_str()
          ->check(CLI::Range(1, 8));
      app.add_option("--subnet", o->subnet,
                     "pfc_plan: the subnetwork to train, one model each (attraction: eq. 16, "
                     "intrusion: eq. 17 with its gate, saturation: eq. 19); --preset compact "
                     "reads presets/pfc_plan_<subnet>_compact.yaml")
          ->check(CLI::IsMember({"attraction", "intrusion", "saturation"}));
      app.add_option("--recipe", o->recipe,
                     "The command that rebuilds this model, recorded in its provenance "
                     "(scripts/train-models passes itself)");
      for (const char* name : {"--preset", "--epochs", "--batch", "--lr", "--lr-schedule",
                               "--lr-final", "--val-split", "--val-pick", "--patience", "--member",
                               "--members", "--sigma-target", "--fovea-bin", "--subnet"})
        o->stbp_only.push_back(app.get_option(name));
      return [o, &app] {
        try {
          if (o->ppo) {
            for (const CLI::Option* opt : o->stbp_only)
              if (opt->count() > 0)
                throw std::runtime_error(opt->get_name() + " is for STBP training, not --ppo");
            return cli::train_ppo::run(o->ppo_options, o->module, o->out, o->resume, o->seed,
                                       o->jobs, joined_args(app));
          }
          for (const CLI::Option* opt : o->ppo_options.added)
            if (opt->count() > 0)
              throw std::runtime_error(opt->get_name() + " is for --ppo");
          if (o->data.empty())
            throw std::runtime_error("--data is required (or --ppo --from MODEL)");
          return run(*o, joined_args(app));
        } catch (const std::exception& e) {
          std::cerr << "neuroservo train: " << e.what() << "\n";
          return 2;
        }
      };
    }};

}  // namespace
