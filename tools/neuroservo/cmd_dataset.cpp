/// `neuroservo dataset`: labelled training sets for every brain module, generated in-process from
/// the simulated rig (sim/) and the teachers (common/regions, common/control, common/geometry),
/// written as HDF5 (H5Cpp) in the layout of docs/datasets.md.
///
/// Reproducibility: every random draw comes from std::mt19937_64 seeded with --seed, mapped to
/// reals by hand ((x >> 11)·2⁻⁵³, Box–Muller for normals) because std::*_distribution differs
/// between standard libraries; HDF5 object time stamps are switched off (H5Pset_obj_track_times),
/// and no path or clock value is stored, so the same command gives byte-identical files.
#include <H5Cpp.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <memory>
#include <numbers>
#include <optional>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "command.hpp"
#include "neuroservo/control/gains.hpp"
#include "neuroservo/control/saturation.hpp"
#include "neuroservo/evaluation/exact_calibration.hpp"
#include "neuroservo/geometry/spherical.hpp"
#include "neuroservo/regions/calibration.hpp"
#include "neuroservo/regions/cerebellum.hpp"
#include "neuroservo/regions/high_visual_cortex.hpp"
#include "neuroservo/regions/planning.hpp"
#include "neuroservo/regions/prediction.hpp"
#include "neuroservo/sim/render.hpp"
#include "neuroservo/sim/rig.hpp"
#include "neuroservo/sim/scenario.hpp"
#include "neuroservo/sim/truth_distance.hpp"

namespace {

using namespace neuroservo;
namespace fs = std::filesystem;

constexpr const char* kGenerator = "neuroservo dataset 1";
const std::vector<std::string> kModules = {"v1", "vh", "pfc_predict", "plan", "cerebellum"};
constexpr int kHistory = 5;  ///< m + 1 distance vectors per pfc_predict sample (SPEC §3)
constexpr int kHorizon = 3;  ///< q predicted steps
constexpr int kMembers = 3;  ///< prediction members feeding the planner's summary
constexpr int kEpisodeSteps = 120;  ///< control steps per episode (6 s at Δt = 50 ms)
/// Samples are taken every few steps (and the cerebellum's at most a few per episode) so that a
/// set of a few hundred spans many episodes instead of a handful of strongly correlated ones.
constexpr int kPredictStride = 5;  ///< steps between pfc_predict windows (history starts overlap)
constexpr int kPlanStride = 4;     ///< steps between plan samples
constexpr int kCerebellumPerEpisode = 20;  ///< cerebellum samples per episode at most

std::string allowed_modules() {
  std::string s;
  for (const auto& m : kModules) s += m + ", ";
  return s + "all";
}

/// Seeded draws, identical on every standard library (see file comment).
class Random {
 public:
  explicit Random(std::uint64_t seed) : gen_(seed) {}
  double uniform() { return static_cast<double>(gen_() >> 11) * 0x1.0p-53; }
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  double normal() {
    const double u1 = 1.0 - uniform();  // (0, 1]
    const double u2 = uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
  }
  std::uint64_t bits() { return gen_(); }

 private:
  std::mt19937_64 gen_;
};

/// Text progress bar on stderr, redrawn only when the bar or the count's percent changes.
class Progress {
 public:
  Progress(std::string label, long total) : label_(std::move(label)), total_(total) { draw(0); }
  void update(long done) {
    const long pct = total_ > 0 ? done * 100 / total_ : 100;
    if (pct != last_pct_ || done == total_) draw(done);
  }
  void finish() { std::cerr << "\n"; }

 private:
  void draw(long done) {
    constexpr int width = 30;
    last_pct_ = total_ > 0 ? done * 100 / total_ : 100;
    const int fill = total_ > 0 ? static_cast<int>(width * done / total_) : width;
    std::string bar(width, ' ');
    for (int i = 0; i < fill; ++i) bar[i] = '=';
    if (fill < width) bar[fill] = '>';
    std::cerr << "\r" << label_ << " [" << bar << "] " << done << "/" << total_ << std::flush;
  }
  std::string label_;
  long total_;
  long last_pct_ = -1;
};

// ---------------------------------------------------------------------------------------------
// HDF5 output

/// One output file; datasets are written whole (or per sample for frames) with fixed,
/// time-stamp-free property lists.
class H5Out {
 public:
  explicit H5Out(const fs::path& path) : file_(path.string(), H5F_ACC_TRUNC, fcpl()) {}
  H5::H5File& file() { return file_; }

  void attr(const std::string& name, const std::string& value) { attr(file_, name, value); }
  static void attr(H5::H5Object& obj, const std::string& name, const std::string& value) {
    // Variable-length UTF-8, so h5py returns str (fixed-length strings come back as bytes).
    H5::StrType t(H5::PredType::C_S1, H5T_VARIABLE);
    t.setCset(H5T_CSET_UTF8);
    H5::Attribute a = obj.createAttribute(name, t, H5::DataSpace(H5S_SCALAR));
    a.write(t, value);
  }
  static void attr(H5::H5Object& obj, const std::string& name, std::int64_t value) {
    H5::Attribute a = obj.createAttribute(name, H5::PredType::STD_I64LE, H5::DataSpace(H5S_SCALAR));
    a.write(H5::PredType::NATIVE_INT64, &value);
  }
  static void attr_u64(H5::H5Object& obj, const std::string& name, std::uint64_t value) {
    H5::Attribute a = obj.createAttribute(name, H5::PredType::STD_U64LE, H5::DataSpace(H5S_SCALAR));
    a.write(H5::PredType::NATIVE_UINT64, &value);
  }
  /// Row-major double matrix attribute.
  static void attr(H5::H5Object& obj, const std::string& name, const std::vector<double>& v,
                   std::vector<hsize_t> dims) {
    H5::DataSpace sp(static_cast<int>(dims.size()), dims.data());
    H5::Attribute a = obj.createAttribute(name, H5::PredType::IEEE_F64LE, sp);
    a.write(H5::PredType::NATIVE_DOUBLE, v.data());
  }

  /// No time stamps on the root group (reproducible bytes).
  static H5::FileCreatPropList fcpl() {
    H5::FileCreatPropList p;
    H5Pset_obj_track_times(p.getId(), false);
    return p;
  }
  static H5::DSetCreatPropList dcpl(const std::vector<hsize_t>& chunk) {
    H5::DSetCreatPropList p;
    H5Pset_obj_track_times(p.getId(), false);
    if (!chunk.empty()) {
      p.setChunk(static_cast<int>(chunk.size()), chunk.data());
      p.setShuffle();
      p.setDeflate(4);
    }
    return p;
  }

  /// Doubles [dims...], gzip-chunked by sample rows; `unit` and `doc` become attributes.
  H5::DataSet write(const std::string& name, const std::vector<double>& v, std::vector<hsize_t> dims,
                    const std::string& unit, const std::string& doc) {
    return write_typed(name, v.data(), dims, H5::PredType::IEEE_F64LE, H5::PredType::NATIVE_DOUBLE,
                       unit, doc);
  }
  H5::DataSet write(const std::string& name, const std::vector<std::uint8_t>& v,
                    std::vector<hsize_t> dims, const std::string& unit, const std::string& doc) {
    return write_typed(name, v.data(), dims, H5::PredType::STD_U8LE, H5::PredType::NATIVE_UINT8,
                       unit, doc);
  }
  H5::DataSet write(const std::string& name, const std::vector<std::int64_t>& v,
                    std::vector<hsize_t> dims, const std::string& unit, const std::string& doc) {
    return write_typed(name, v.data(), dims, H5::PredType::STD_I64LE, H5::PredType::NATIVE_INT64,
                       unit, doc);
  }

 private:
  H5::DataSet write_typed(const std::string& name, const void* data, std::vector<hsize_t> dims,
                          const H5::PredType& file_type, const H5::PredType& mem_type,
                          const std::string& unit, const std::string& doc) {
    std::vector<hsize_t> chunk = dims;
    chunk[0] = std::min<hsize_t>(dims[0], 1024);
    H5::DataSpace sp(static_cast<int>(dims.size()), dims.data());
    H5::DataSet ds = file_.createDataSet(name, file_type, sp, dcpl(dims[0] > 0 ? chunk : std::vector<hsize_t>{}));
    if (dims[0] > 0) ds.write(data, mem_type);
    if (!unit.empty()) attr(ds, "unit", unit);
    attr(ds, "doc", doc);
    return ds;
  }
  H5::H5File file_;
};

template <class M>
void append(std::vector<double>& out, const M& m) {
  // Row-major flattening of an Eigen expression (rows × cols).
  for (Eigen::Index i = 0; i < m.rows(); ++i)
    for (Eigen::Index j = 0; j < m.cols(); ++j) out.push_back(m(i, j));
}

// ---------------------------------------------------------------------------------------------
// Generation context

struct Options {
  std::string module = "all";
  long count = 500;
  std::uint64_t seed = 1;
  std::string out = ".";
  double downscale = 4.0;
  std::string rig_file;
  std::string gains_file = "config/control/gains.yaml";
};

/// Everything the generators share: the rig config (and its YAML text), the exact calibration, the
/// certified distance hook and, for the control sets, the gains.
struct Context {
  Options opt;
  sim::RigConfig rig_cfg;
  std::string rig_yaml;
  regions::Calibration calibration;
  sim::ClosestDistanceFn distance = sim::certified_closest_distance();
  std::optional<control::ControlGains> gains;
  std::string gains_yaml;

  const control::ControlGains& need_gains() {
    if (!gains) {
      std::ifstream in(opt.gains_file);
      if (!in)
        throw std::runtime_error("--gains: cannot read '" + opt.gains_file +
                                 "' (run from the repository root or pass --gains FILE)");
      std::stringstream ss;
      ss << in.rdbuf();
      gains_yaml = ss.str();
      gains = control::parse_gains(gains_yaml, opt.gains_file);
    }
    return *gains;
  }
};

/// Rig config: the `rig` section of --rig (as neuroservo-rig reads it; the whole file if it has
/// none), with every camera's downscale set to --downscale. The YAML stored in each file is the
/// node that was parsed, so sim::read_rig_config of that text rebuilds the same config.
void load_rig(Context& c) {
  YAML::Node node(YAML::NodeType::Map);
  std::string section;  // key path of the rig section in --rig, for error messages
  if (!c.opt.rig_file.empty()) {
    const YAML::Node root = YAML::LoadFile(c.opt.rig_file);
    section = root["rig"] ? "rig" : "";
    node = root["rig"] ? YAML::Clone(root["rig"]) : YAML::Clone(root);
  }
  if (!node["cameras"]) {
    YAML::Node cams(YAML::NodeType::Sequence);
    for (int i = 0; i < 2; ++i) {
      YAML::Node cam(YAML::NodeType::Map);
      cams.push_back(cam);
    }
    node["cameras"] = cams;
  }
  for (std::size_t i = 0; i < node["cameras"].size(); ++i) node["cameras"][i]["downscale"] = c.opt.downscale;
  io::ConfigReader reader(node, c.opt.rig_file.empty() ? "<defaults>" : c.opt.rig_file, section);
  c.rig_cfg = sim::read_rig_config(reader);
  YAML::Emitter e;
  e << node;
  c.rig_yaml = e.c_str();

  c.calibration = evaluation::exact_calibration(sim::Rig(c.rig_cfg));
}

/// Seed of a sub-stream (module, purpose) derived from --seed, so the sets do not share draws and
/// `--module all` gives the same files as one module at a time.
std::uint64_t sub_seed(std::uint64_t seed, std::uint64_t salt) {
  std::uint64_t z = seed + 0x9E3779B97F4A7C15ull * (salt + 1);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;  // splitmix64 finaliser
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

/// The sampler's image margin, held at its default's 40 px at downscale 4 (160 sensor px), so the
/// same scenarios fit at every --downscale (a fixed 40 output px at downscale 8 is twice as wide
/// in µm and leaves no valid scenarios at the default zoom).
double margin_px(const Context& c) { return 160.0 / c.opt.downscale; }
/// The sampler's end-face clearance, held likewise at its default's 10 px at downscale 4.
double end_face_clear_px(const Context& c) { return 40.0 / c.opt.downscale; }

/// A random state of a sampled scenario: both poses at the same progress u ∈ [0, 1] along the
/// scenario's straight path (so crossing scenarios give near, touching and overlapping pairs).
struct PoseSampler {
  sim::ScenarioSampler scenarios;
  Random rnd;
  PoseSampler(const Context& c, std::uint64_t salt)
      : scenarios(c.rig_cfg, [&] {
          sim::SamplerConfig s;
          s.seed = sub_seed(c.opt.seed, salt);
          s.image_margin_px = margin_px(c);
          s.end_face_clear_px = end_face_clear_px(c);
          return s;
        }()),
        rnd(sub_seed(c.opt.seed, salt + 100)) {
    scenarios.set_closest_distance(c.distance);
  }
  std::array<sim::Pose, 2> next() {
    const sim::Scenario s = scenarios.sample();
    const double u = rnd.uniform();
    return {sim::ScenarioSampler::interpolate(s.start[0], s.goal[0], u),
            sim::ScenarioSampler::interpolate(s.start[1], s.goal[1], u)};
  }
};

void calibration_attrs(H5::H5Object& obj, const regions::Calibration& cal) {
  std::vector<double> J;
  append(J, cal.J_u);
  H5Out::attr(obj, "J_u", J, {4, 3});
  for (int o = 0; o < 2; ++o) {
    std::vector<double> Ja;
    append(Ja, cal.J_alpha[o]);
    H5Out::attr(obj, o == 0 ? "J_alpha_a" : "J_alpha_b", Ja, {2, 2});
  }
  H5Out::attr(obj, "radius_um", {cal.radius_um[0], cal.radius_um[1]}, {2});
  H5Out::attr(obj, "length_um", {cal.length_um[0], cal.length_um[1]}, {2});
}

/// The attributes every file carries (docs/datasets.md).
void base_attrs(H5Out& f, const Context& c, const std::string& module, long count,
                const std::string& labels) {
  f.attr("module", module);
  H5Out::attr_u64(f.file(), "seed", c.opt.seed);
  H5Out::attr(f.file(), "count", static_cast<std::int64_t>(count));
  f.attr("generator", kGenerator);
  f.attr("rig_config", c.rig_yaml);
  f.attr("labels", labels);
  H5Out::attr(f.file(), "downscale", std::vector<double>{c.opt.downscale}, {1});
  calibration_attrs(f.file(), c.calibration);
}

// ---------------------------------------------------------------------------------------------
// v1 and vh: independent states

void gen_v1(Context& c, const fs::path& path) {
  const long n = c.opt.count;
  PoseSampler poses(c, 1);
  sim::Rig rig(c.rig_cfg);
  sim::Renderer renderer(c.rig_cfg.render);
  const int W = rig.camera(0).width(), H = rig.camera(0).height();
  if (rig.camera(1).width() != W || rig.camera(1).height() != H)
    throw std::runtime_error("v1: both cameras must have the same image size (rig config)");

  H5Out f(path);
  base_attrs(f, c, "v1", n,
             "sim::Rig::truth() (exact projections of the true cylinders) for x, radius_px and "
             "valid; sim::Renderer for the frames");
  const std::vector<hsize_t> fdims = {static_cast<hsize_t>(n), 2, static_cast<hsize_t>(H),
                                      static_cast<hsize_t>(W)};
  H5::DataSpace fspace(4, fdims.data());
  H5::DataSet frames = f.file().createDataSet(
      "frames", H5::PredType::STD_U8LE, fspace, H5Out::dcpl({1, 1, static_cast<hsize_t>(H), static_cast<hsize_t>(W)}));
  H5Out::attr(frames, "doc", "grey frames [sample, camera (0 = camera 1, 1 = camera 2), row v, column u]");
  H5Out::attr(frames, "unit", "DN");

  std::vector<double> x, radius, poses_out;
  std::vector<std::uint8_t> valid;
  std::vector<std::int64_t> noise_seed;
  Progress bar("v1", n);
  std::vector<std::uint8_t> buf(static_cast<std::size_t>(2) * H * W);
  for (long i = 0; i < n; ++i) {
    rig.reset(poses.next());
    const sim::Truth t = rig.truth();
    const std::uint64_t fs_seed = sub_seed(c.opt.seed, 1000 + static_cast<std::uint64_t>(i));
    for (int cam = 0; cam < 2; ++cam) {
      cv::Mat img = renderer.render(rig, cam, fs_seed);
      for (int r = 0; r < H; ++r)
        std::copy(img.ptr<std::uint8_t>(r), img.ptr<std::uint8_t>(r) + W,
                  buf.begin() + (static_cast<std::size_t>(cam) * H + r) * W);
    }
    const hsize_t start[4] = {static_cast<hsize_t>(i), 0, 0, 0};
    const hsize_t cnt[4] = {1, 2, static_cast<hsize_t>(H), static_cast<hsize_t>(W)};
    H5::DataSpace sel(4, fdims.data());
    sel.selectHyperslab(H5S_SELECT_SET, cnt, start);
    H5::DataSpace mem(4, cnt);
    frames.write(buf.data(), H5::PredType::NATIVE_UINT8, mem, sel);

    append(x, t.x.transpose());
    for (int o = 0; o < 2; ++o)
      for (int cam = 0; cam < 2; ++cam) {
        radius.push_back(t.radius_px(o, cam));
        const Eigen::Vector2d uv = t.x.segment<2>(4 * o + 2 * cam);
        valid.push_back(t.alpha_defined[o][cam] && rig.camera(cam).in_image(uv) ? 1 : 0);
      }
    for (int o = 0; o < 2; ++o) {
      append(poses_out, t.pose[o].position_um.transpose());
      poses_out.push_back(t.pose[o].yaw_rad);
      poses_out.push_back(t.pose[o].pitch_rad);
    }
    noise_seed.push_back(static_cast<std::int64_t>(fs_seed));
    bar.update(i + 1);
  }
  bar.finish();
  const hsize_t N = static_cast<hsize_t>(n);
  f.write("x", x, {N, 12}, "px, rad",
          "features x = [u_a1, v_a1, u_a2, v_a2, u_b1, v_b1, u_b2, v_b2, α_a1, α_a2, α_b1, α_b2] "
          "(end-face centres and axis angles, in pixels of the stored frames)");
  f.write("radius_px", radius, {N, 4}, "px", "apparent radius R·k per view [a1, a2, b1, b2]");
  f.write("valid", valid, {N, 4}, "",
          "1 where the view's features are defined: α defined and end-face centre inside the image "
          "[a1, a2, b1, b2]");
  f.write("pose", poses_out, {N, 2, 5}, "µm, rad", "true pose per object [x, y, z, yaw, pitch]");
  f.write("noise_seed", noise_seed, {N}, "", "seed given to sim::Renderer::render for the sample");
}

void gen_vh(Context& c, const fs::path& path) {
  const long n = c.opt.count;
  PoseSampler poses(c, 2);
  sim::Rig rig(c.rig_cfg);
  rig.set_closest_distance(c.distance);
  // The classical VH pipeline on the same x (eqs. 9–11, exact calibration): the reference an SNN
  // is compared with, stored beside the truth labels.
  const regions::HighVisualCortexTeacher teacher(c.calibration, {});
  std::vector<double> x, s, sph, pa, pb, ca, cb, Ja, s_teacher;
  std::vector<std::uint8_t> overlap, teacher_valid;
  Progress bar("vh", n);
  long done = 0, skipped = 0;
  while (done < n) {
    rig.reset(poses.next());
    const sim::Truth t = rig.truth();
    if (!t.closest || !t.x.allFinite()) {  // uncertified distance or undefined α: not a label
      if (++skipped > 100 * n + 1000) throw std::runtime_error("vh: too many unusable states");
      continue;
    }
    append(x, t.x.transpose());
    const regions::DistanceEstimate est = teacher.estimate(t.x);
    append(s_teacher, (est.valid ? est.s : Eigen::Vector3d::Zero()).transpose());
    teacher_valid.push_back(est.valid ? 1 : 0);
    append(s, t.closest->s.transpose());
    const geometry::Spherical sp = geometry::to_spherical(t.closest->s);
    sph.insert(sph.end(), {t.closest->r, sp.theta, sp.phi});
    overlap.push_back(t.closest->overlap ? 1 : 0);
    append(pa, t.closest->pa.transpose());
    append(pb, t.closest->pb.transpose());
    for (int o = 0; o < 2; ++o) {
      auto& out = o == 0 ? ca : cb;
      append(out, t.cylinder[o].p.transpose());
      append(out, t.cylinder[o].d.transpose());
      append(Ja, t.J_alpha[o]);
    }
    bar.update(++done);
  }
  bar.finish();
  H5Out f(path);
  base_attrs(f, c, "vh", n,
             "sim::certified_closest_distance() (geometry::shortest_distance, certified gap <= 1e-3 "
             "µm) on the rig's true cylinders; x from sim::Rig::truth()");
  const hsize_t N = static_cast<hsize_t>(n);
  f.write("x", x, {N, 12}, "px, rad", "features x (layout as in v1.h5)");
  f.write("s", s, {N, 3}, "µm", "s = p_b* − p_a*, zero on overlap");
  f.write("sph", sph, {N, 3}, "µm, rad, rad", "[r, θ, φ] of s (geometry::to_spherical; r = |s|)");
  f.write("overlap", overlap, {N}, "", "1 when the cylinders intersect (r = 0)");
  f.write("pa", pa, {N, 3}, "µm", "closest point on a (world frame)");
  f.write("pb", pb, {N, 3}, "µm", "closest point on b (world frame)");
  f.write("cylinder_a", ca, {N, 2, 3}, "µm, -", "true cylinder a: [end-face centre p; unit axis d]");
  f.write("cylinder_b", cb, {N, 2, 3}, "µm, -", "true cylinder b: [end-face centre p; unit axis d]");
  f.write("s_teacher", s_teacher, {N, 3}, "µm",
          "regions::HighVisualCortexTeacher (eqs. 9-11) on x with the exact calibration; 0 where "
          "teacher_valid = 0 (not a label: the classical reference)");
  f.write("teacher_valid", teacher_valid, {N}, "", "1 when the teacher's estimate is valid");
  f.write("J_alpha", Ja, {N, 2, 2, 2}, "rad/rad",
          "ᶜᵅJ_w at the sample's pose [object, (α1, α2), (yaw, pitch)]");
}

// ---------------------------------------------------------------------------------------------
// Episodes: pfc_predict, plan, cerebellum

enum class Driver : std::uint8_t { teacher = 0, random_smooth = 1, attraction_cerebellum = 2 };
constexpr const char* kDriverLegend =
    "0 = teacher loop: sat(τ_p + τ_r); 1 = random smooth drive (first-order filtered Gaussian "
    "rates); 2 = attraction + cerebellum only: sat(τ_p1 + τ_r) (no prediction, so crossing "
    "episodes enter s_T)";

/// Everything known at one control step of an episode.
struct StepInfo {
  std::uint64_t k = 0;
  sim::StateX x, x_prev, x_d;
  bool s_valid = false;
  Eigen::Vector3d s = Eigen::Vector3d::Zero();
  double r = 0.0;
  regions::SummaryOut summary;
  control::PlannerOutput plan;
  regions::CerebellumOut cereb;
  Eigen::Vector3d s_prev = Eigen::Vector3d::Zero();
  bool s_prev_valid = false;
  bool inside_prev = false;
};

/// Runs one episode from a sampled scenario; `on_step` returns false to stop early.
class EpisodeRunner {
 public:
  EpisodeRunner(Context& c, std::uint64_t salt)
      : c_(c),
        sampler_(c.rig_cfg,
                 [&] {
                   sim::SamplerConfig s;
                   s.seed = sub_seed(c.opt.seed, salt);
                   s.image_margin_px = margin_px(c);
                   s.end_face_clear_px = end_face_clear_px(c);
                   s.s_T_um = c.need_gains().s_T;
                   return s;
                 }()),
        rnd_(sub_seed(c.opt.seed, salt + 100)),
        rig_(c.rig_cfg) {
    sampler_.set_closest_distance(c.distance);
    rig_.set_closest_distance(c.distance);
  }

  void run(Driver driver, const std::function<bool(const StepInfo&)>& on_step) {
    const control::ControlGains& g = c_.need_gains();
    regions::PlanningTeacher::Params pp;
    pp.gains = g;
    pp.s_T = g.s_T;
    pp.tau_max = g.tau_max;
    regions::PlanningTeacher planner(c_.calibration, pp);
    regions::CerebellumTeacher::Params cp;
    cp.repulsion = g.repulsion_params();
    regions::CerebellumTeacher cerebellum(cp);
    std::vector<regions::PredictionMember> members;
    for (int m = 0; m < kMembers; ++m) {
      regions::PredictionMember::Params mp;
      mp.member = m;
      mp.horizon = kHorizon;
      members.emplace_back(mp);
    }

    const sim::Scenario sc = sampler_.sample();
    rig_.reset(sc.goal);
    const sim::StateX x_d = rig_.state_x();
    rig_.reset(sc.start);

    // Random smooth drive: per axis a first-order filtered Gaussian rate (time constant 0.5 s),
    // scaled to a few hundred µm/s and a few tenths of rad/s.
    sim::Drive rate = sim::Drive::Zero();
    const double a = std::exp(-g.dt / 0.5), b = std::sqrt(1.0 - a * a);

    StepInfo info;
    info.x_d = x_d;
    bool have_prev = false;
    for (std::uint64_t k = 0; k < static_cast<std::uint64_t>(kEpisodeSteps); ++k) {
      const sim::Truth t = rig_.truth();
      if (!t.x.allFinite()) return;  // an axis along a view axis: features undefined
      info.k = k;
      info.x_prev = have_prev ? info.x : t.x;
      info.x = t.x;
      info.s_prev = info.s;
      info.s_prev_valid = have_prev && info.s_valid;
      info.inside_prev = have_prev && info.cereb.active;
      info.s_valid = t.closest.has_value();
      info.s = info.s_valid ? t.closest->s : Eigen::Vector3d::Zero();
      info.r = info.s_valid ? t.closest->r : 0.0;
      std::vector<std::vector<Eigen::Vector3d>> preds;
      for (auto& m : members) {
        auto p = m.step(k, info.s, info.s_valid);
        if (!p.empty()) preds.push_back(std::move(p));
      }
      info.summary = regions::PredictionSummary::summarise(k, preds, kHorizon);
      info.plan = planner.step(k, info.x, x_d, info.summary);
      info.cereb = cerebellum.step(k, info.s, info.s_valid);
      have_prev = true;
      if (!on_step(info)) return;

      sim::Drive tau;
      switch (driver) {
        case Driver::teacher:
          tau = control::saturate_norm(info.plan.tau_p + info.cereb.tau, g.tau_max);
          break;
        case Driver::attraction_cerebellum:
          tau = control::saturate_norm(info.plan.tau_p1 + info.cereb.tau, g.tau_max);
          break;
        case Driver::random_smooth:
          for (int i = 0; i < 10; ++i) {
            const double scale = i < 6 ? 400.0 : 0.15;
            rate[i] = a * rate[i] + b * scale * rnd_.normal();
          }
          tau = rate;
          break;
      }
      rig_.step(tau, g.dt);
    }
  }

 private:
  Context& c_;
  sim::ScenarioSampler sampler_;
  Random rnd_;
  sim::Rig rig_;
};

void guard_episodes(long episodes, long n, const char* module) {
  if (episodes > 50 * n + 100)
    throw std::runtime_error(std::string(module) + ": episodes yield too few samples");
}

void gen_pfc_predict(Context& c, const fs::path& path) {
  const long n = c.opt.count;
  EpisodeRunner runner(c, 3);
  std::vector<double> hist, next;
  std::vector<std::int64_t> episode, step;
  std::vector<std::uint8_t> driver;
  Progress bar("pfc_predict", n);
  long done = 0;
  for (long e = 0; done < n; ++e) {
    guard_episodes(e, n, "pfc_predict");
    const Driver d = e % 2 == 0 ? Driver::teacher : Driver::random_smooth;
    std::vector<std::optional<Eigen::Vector3d>> s;
    runner.run(d, [&](const StepInfo& i) {
      s.push_back(i.s_valid ? std::optional(i.s) : std::nullopt);
      return true;
    });
    const int T = static_cast<int>(s.size());
    for (int t = kHistory - 1; t + kHorizon < T && done < n; t += kPredictStride) {
      bool ok = true;
      for (int j = t - kHistory + 1; j <= t + kHorizon; ++j) ok = ok && s[j].has_value();
      if (!ok) continue;
      for (int j = t - kHistory + 1; j <= t; ++j) append(hist, s[j]->transpose());
      for (int j = t + 1; j <= t + kHorizon; ++j) append(next, s[j]->transpose());
      episode.push_back(e);
      step.push_back(t);
      driver.push_back(static_cast<std::uint8_t>(d));
      bar.update(++done);
    }
  }
  bar.finish();
  H5Out f(path);
  base_attrs(f, c, "pfc_predict", n,
             "rig truth: sim::certified_closest_distance() of the true cylinders at every control "
             "step of episodes (sim::ScenarioSampler starts/goals) driven as in `driver`");
  H5Out::attr(f.file(), "gains_yaml", c.gains_yaml);
  H5Out::attr(f.file(), "dt_s", {c.gains->dt}, {1});
  const hsize_t N = static_cast<hsize_t>(n);
  f.write("history", hist, {N, kHistory, 3}, "µm", "s_{t−4} … s_t (oldest first)");
  f.write("next", next, {N, kHorizon, 3}, "µm", "true s_{t+1} … s_{t+q}");
  f.write("episode", episode, {N}, "", "episode index");
  f.write("step", step, {N}, "", "control step t of the last history entry");
  f.write("driver", driver, {N}, "", kDriverLegend);
}

/// Writes the state part shared by plan and cerebellum.
struct StateColumns {
  std::vector<double> x, x_prev, x_d, s, s_prev, mean, sigma;
  std::vector<std::int64_t> members, episode, step;
  std::vector<std::uint8_t> driver, inside_prev, s_prev_valid;
  void add(const StepInfo& i, long e, Driver d) {
    append(x, i.x.transpose());
    append(x_prev, i.x_prev.transpose());
    append(x_d, i.x_d.transpose());
    append(s, i.s.transpose());
    append(s_prev, i.s_prev.transpose());
    for (int j = 0; j < kHorizon; ++j) {
      const Eigen::Vector3d m = j < static_cast<int>(i.summary.mean.size()) ? i.summary.mean[j]
                                                                            : Eigen::Vector3d::Zero();
      append(mean, m.transpose());
      sigma.push_back(j < static_cast<int>(i.summary.sigma.size()) ? i.summary.sigma[j] : 0.0);
    }
    members.push_back(i.summary.members);
    episode.push_back(e);
    step.push_back(static_cast<std::int64_t>(i.k));
    driver.push_back(static_cast<std::uint8_t>(d));
    inside_prev.push_back(i.inside_prev ? 1 : 0);
    s_prev_valid.push_back(i.s_prev_valid ? 1 : 0);
  }
  void write(H5Out& f, hsize_t N) {
    f.write("x", x, {N, 12}, "px, rad", "x_t (layout as in v1.h5)");
    f.write("x_prev", x_prev, {N, 12}, "px, rad", "x_{t−1} (x_t at an episode's first step)");
    f.write("x_d", x_d, {N, 12}, "px, rad", "goal features x_d");
    f.write("s", s, {N, 3}, "µm", "true s_t = p_b* − p_a*");
    f.write("s_prev", s_prev, {N, 3}, "µm", "true s_{t−1} (0 at an episode's first step)");
    f.write("s_prev_valid", s_prev_valid, {N}, "", "1 when s_{t−1} exists and was certified");
    f.write("inside_prev", inside_prev, {N}, "", "1 when the cerebellum was active at t−1");
    f.write("pred_mean", mean, {N, kHorizon, 3}, "µm",
            "ensemble mean s̄ of steps t+1..t+q (regions::PredictionMember 0..2 + summarise)");
    f.write("pred_sigma", sigma, {N, kHorizon}, "µm", "ensemble spread σ of steps t+1..t+q");
    f.write("pred_members", members, {N}, "", "members that contributed (0: no prediction yet)");
    f.write("episode", episode, {N}, "", "episode index");
    f.write("step", step, {N}, "", "control step t");
    f.write("driver", driver, {N}, "", kDriverLegend);
  }
};

void gen_plan(Context& c, const fs::path& path) {
  const long n = c.opt.count;
  EpisodeRunner runner(c, 4);
  StateColumns cols;
  std::vector<double> p1, p2, p;
  Progress bar("plan", n);
  long done = 0;
  for (long e = 0; done < n; ++e) {
    guard_episodes(e, n, "plan");
    const Driver d = e % 2 == 0 ? Driver::teacher : Driver::random_smooth;
    runner.run(d, [&](const StepInfo& i) {
      if (done >= n) return false;
      if (i.k % kPlanStride != 0) return true;
      cols.add(i, e, d);
      append(p1, i.plan.tau_p1.transpose());
      append(p2, i.plan.tau_p2.transpose());
      append(p, i.plan.tau_p.transpose());
      bar.update(++done);
      return true;
    });
  }
  bar.finish();
  H5Out f(path);
  base_attrs(f, c, "plan", n,
             "regions::PlanningTeacher (eqs. 16-19; gains from gains_yaml, exact calibration) on "
             "x_t, x_{t−1}, x_d and the prediction summary, along episodes driven as in `driver`");
  H5Out::attr(f.file(), "gains_yaml", c.gains_yaml);
  H5Out::attr(f.file(), "dt_s", {c.gains->dt}, {1});
  const hsize_t N = static_cast<hsize_t>(n);
  cols.write(f, N);
  f.write("tau_p1", p1, {N, 10}, "µm/s, rad/s", "attraction τ_p1 (eq. 16), SPEC τ order");
  f.write("tau_p2", p2, {N, 10}, "µm/s, rad/s", "predictive repulsion τ_p2 (eq. 17)");
  f.write("tau_p", p, {N, 10}, "µm/s, rad/s", "τ_p = sat(τ_p1 + τ_p2, τ_max) (eq. 19)");
}

void gen_cerebellum(Context& c, const fs::path& path) {
  const long n = c.opt.count;
  EpisodeRunner runner(c, 5);
  StateColumns cols;
  std::vector<double> tau, tau_tilde;
  Progress bar("cerebellum", n);
  long done = 0;
  for (long e = 0; done < n; ++e) {
    guard_episodes(e, n, "cerebellum");
    const Driver d = Driver::attraction_cerebellum;
    int taken = 0;
    runner.run(d, [&](const StepInfo& i) {
      if (done >= n || taken >= kCerebellumPerEpisode) return false;
      if (!i.cereb.active) return true;  // only states inside s_T carry a reaction to learn
      ++taken;
      cols.add(i, e, d);
      append(tau, i.cereb.tau.transpose());
      append(tau_tilde, i.cereb.tau_tilde.transpose());
      bar.update(++done);
      // The rig has no contact physics: once the pair overlaps it can stay inside the other
      // object for many steps. One contact sample (eq. 15) per episode is kept, then it ends.
      return i.r > 0.0;
    });
  }
  bar.finish();
  H5Out f(path);
  base_attrs(f, c, "cerebellum", n,
             "regions::CerebellumTeacher (eqs. 13-15, gains from gains_yaml) on the true s_t "
             "along episodes driven as in `driver`; only steps with r <= s_T");
  H5Out::attr(f.file(), "gains_yaml", c.gains_yaml);
  H5Out::attr(f.file(), "dt_s", {c.gains->dt}, {1});
  H5Out::attr(f.file(), "s_T_um", {c.gains->s_T}, {1});
  const hsize_t N = static_cast<hsize_t>(n);
  cols.write(f, N);
  f.write("tau_r", tau, {N, 10}, "µm/s", "τ_r = [−τ̃; τ̃; 0₄] (eq. 13)");
  f.write("tau_tilde", tau_tilde, {N, 3}, "µm/s", "τ̃_r, the cerebellum's 3-axis output");
}

int run(const Options& opt) {
  std::vector<std::string> modules;
  if (opt.module == "all") {
    modules = kModules;
  } else if (std::find(kModules.begin(), kModules.end(), opt.module) != kModules.end()) {
    modules = {opt.module};
  } else {
    std::cerr << "neuroservo dataset: --module: unknown module '" << opt.module
              << "' (allowed: " << allowed_modules() << ")\n";
    return 2;
  }
  std::error_code ec;
  fs::create_directories(opt.out, ec);
  const fs::path probe = fs::path(opt.out) / ".neuroservo_dataset_probe";
  {
    std::ofstream t(probe);
    if (!t) {
      std::cerr << "neuroservo dataset: --out: cannot write to directory '" << opt.out << "'"
                << (ec ? " (" + ec.message() + ")" : std::string()) << "\n";
      return 2;
    }
  }
  fs::remove(probe, ec);
  fs::path partial;
  try {
    H5::Exception::dontPrint();
    Context c;
    c.opt = opt;
    load_rig(c);
    // Fail before any work when a control set needs gains that cannot be read.
    for (const auto& m : modules)
      if (m == "pfc_predict" || m == "plan" || m == "cerebellum") c.need_gains();
    for (const auto& m : modules) {
      // Written under a temporary name and renamed when complete: a failed run leaves no
      // truncated <module>.h5 behind.
      const fs::path path = fs::path(opt.out) / (m + ".h5");
      partial = path;
      partial += ".part";
      if (m == "v1") gen_v1(c, partial);
      else if (m == "vh") gen_vh(c, partial);
      else if (m == "pfc_predict") gen_pfc_predict(c, partial);
      else if (m == "plan") gen_plan(c, partial);
      else gen_cerebellum(c, partial);
      fs::rename(partial, path);
      partial.clear();
      std::cout << "wrote " << path.string() << "\n";
    }
  } catch (const H5::Exception& e) {
    std::cerr << "\nneuroservo dataset: HDF5: " << e.getDetailMsg() << "\n";
    if (!partial.empty()) fs::remove(partial, ec);
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "\nneuroservo dataset: " << e.what() << "\n";
    if (!partial.empty()) fs::remove(partial, ec);
    return 1;
  }
  return 0;
}

}  // namespace

static neuroservo::cli::Registration reg{
    "dataset", "Labelled HDF5 training sets for every module from the simulated rig and teachers",
    [](CLI::App& app) -> neuroservo::cli::Run {
      auto opt = std::make_shared<Options>();
      app.add_option("--module", opt->module, "Set to generate: " + allowed_modules())
          ->capture_default_str();
      app.add_option("--count", opt->count, "Samples per set")
          ->capture_default_str()
          ->check(CLI::Range(1L, 100000000L));
      app.add_option("--seed", opt->seed, "Seed: same seed, same files")->capture_default_str();
      app.add_option("--out", opt->out, "Output directory (DIR/<module>.h5)")->capture_default_str();
      app.add_option("--downscale", opt->downscale,
                     "Camera binning of the rig (frames and pixel features), in [1, 64]")
          ->capture_default_str()
          ->check(CLI::Range(1.0, 64.0));
      app.add_option("--rig", opt->rig_file,
                     "Rig config YAML (its `rig` section, as neuroservo-rig reads it)")
          ->check(CLI::ExistingFile);
      app.add_option("--gains", opt->gains_file, "Teacher gains (pfc_predict, plan, cerebellum)")
          ->capture_default_str();
      return [opt] { return run(*opt); };
    }};
