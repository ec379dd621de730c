/// `neuroservo dataset`: labelled training sets for every brain module, generated in-process from
/// the simulated rig (sim/) and the teachers (common/regions, common/control, common/geometry),
/// written as HDF5 (H5Cpp) in the layout of docs/datasets.md.
///
/// Reproducibility: every random draw comes from std::mt19937_64 seeded with --seed, mapped to
/// reals by hand ((x >> 11)·2⁻⁵³, Box–Muller for normals) because std::*_distribution differs
/// between standard libraries; HDF5 object time stamps are switched off (H5Pset_obj_track_times),
/// and no path or clock value is stored, so the same command gives byte-identical files.
/// --jobs threads change nothing in them (run_ordered): workers compute samples or episodes whose
/// draws depend on their index only, and the calling thread writes them in index order.
#include <H5Cpp.h>
#include <yaml-cpp/yaml.h>
#include <nlohmann/json.hpp>
#include <zlib.h>

#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <condition_variable>
#include <cstdint>
#include <exception>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <limits>
#include <memory>
#include <mutex>
#include <numbers>
#include <optional>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <type_traits>
#include <utility>
#include <vector>

#include "command.hpp"
#include "neuroservo/control/gains.hpp"
#include "neuroservo/evaluation/cerebellum_reaction.hpp"
#include "neuroservo/regions/cerebellum.hpp"
#include "neuroservo/evaluation/closed_loop.hpp"
#include "neuroservo/evaluation/exact_calibration.hpp"
#include "neuroservo/evaluation/report.hpp"
#include "neuroservo/gateway/config.hpp"
#include "neuroservo/geometry/spherical.hpp"
#include "neuroservo/io/config.hpp"
#include "neuroservo/io/home.hpp"
#include "neuroservo/regions/backends.hpp"
#include "neuroservo/regions/calibration.hpp"
#include "neuroservo/regions/planning.hpp"
#include "neuroservo/regions/prediction.hpp"
#include "neuroservo/sim/render.hpp"
#include "neuroservo/sim/rig.hpp"
#include "neuroservo/sim/scenario.hpp"
#include "neuroservo/sim/truth_distance.hpp"
#include "neuroservo/task/task.hpp"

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
    // A log file (not a terminal) gets a line every 10 %, not a redrawn bar every 1 %.
    if (tty_ ? pct != last_pct_ : pct / 10 != last_pct_ / 10) draw(done);
  }
  void finish() {
    if (tty_) std::cerr << "\n";
  }

 private:
  void draw(long done) {
    if (!tty_) {
      last_pct_ = total_ > 0 ? done * 100 / total_ : 100;
      std::cerr << label_ << ": " << done << "/" << total_ << "\n";
      return;
    }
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
  bool tty_ = isatty(STDERR_FILENO) != 0;
};

// ---------------------------------------------------------------------------------------------
// --jobs: items computed on worker threads, consumed in index order

/// Items i = 0, 1, ... < limit are computed on `jobs` threads and handed to `consume(i, result)`
/// on the calling thread in index order, so a file never depends on which thread computed an item
/// or when it finished. An item's random draws must therefore come from its index alone
/// (item_seed) or from `prepare(i)`, which runs in index order, one item at a time, before the
/// item's `work`. `make_worker()` runs once in each thread and returns that thread's `work(i,
/// input)` with its own objects (rig, renderer, loop: none is thread-safe). At most 2 × jobs items
/// are ahead of the consumer: enough to keep every thread busy, few to drop when the set is full,
/// and a bound on memory. `consume` returning false stops the run (items already started are
/// finished and dropped); the first exception in index order is rethrown.
/// jobs = 1 runs everything on the calling thread, in the order of the sequential generator.
template <class Prepare, class MakeWorker, class Consume>
void run_ordered(int jobs, long limit, Prepare prepare, MakeWorker make_worker, Consume consume) {
  using Input = std::invoke_result_t<Prepare&, long>;
  using Work = std::invoke_result_t<MakeWorker&>;
  using Result = std::invoke_result_t<Work&, long, Input&&>;
  if (jobs <= 1) {
    Work work = make_worker();
    for (long i = 0; i < limit; ++i)
      if (!consume(i, work(i, prepare(i)))) return;
    return;
  }
  struct Slot {
    bool ready = false;
    std::optional<Result> result;
    std::exception_ptr error;
  };
  const long window = 2L * jobs;
  std::vector<Slot> slots(static_cast<std::size_t>(window));  // item i in slots[i % window]
  std::mutex m, prepare_m;
  std::condition_variable ready_cv, space_cv;
  long next = 0, consumed = 0;
  bool stop = false;
  std::exception_ptr setup_error;  // a make_worker() that threw: no item of its thread to own it

  auto body = [&] {
    std::optional<Work> work;
    try {
      work.emplace(make_worker());
    } catch (...) {
      std::lock_guard lk(m);
      if (!setup_error) setup_error = std::current_exception();
      stop = true;
      ready_cv.notify_all();
      space_cv.notify_all();
      return;
    }
    for (;;) {
      long i = 0;
      std::optional<Input> in;
      std::exception_ptr error;
      {
        // prepare_m is held from claiming i until prepare(i) returns: inputs are drawn in index
        // order while the other threads keep computing.
        std::lock_guard plk(prepare_m);
        {
          std::unique_lock lk(m);
          space_cv.wait(lk, [&] { return stop || next >= limit || next < consumed + window; });
          if (stop || next >= limit) return;
          i = next++;
        }
        try {
          in.emplace(prepare(i));
        } catch (...) {
          error = std::current_exception();
        }
      }
      std::optional<Result> out;
      if (!error) {
        try {
          out.emplace((*work)(i, std::move(*in)));
        } catch (...) {
          error = std::current_exception();
        }
      }
      {
        std::lock_guard lk(m);
        Slot& s = slots[static_cast<std::size_t>(i % window)];
        s.result = std::move(out);
        s.error = error;
        s.ready = true;
      }
      ready_cv.notify_all();
    }
  };

  std::vector<std::thread> pool;
  // Stops and joins the threads on every way out, an exception from consume included.
  struct Join {
    std::vector<std::thread>& pool;
    std::mutex& m;
    bool& stop;
    std::condition_variable& space_cv;
    ~Join() {
      {
        std::lock_guard lk(m);
        stop = true;
      }
      space_cv.notify_all();
      for (auto& t : pool) t.join();
    }
  } join{pool, m, stop, space_cv};
  for (int j = 0; j < jobs; ++j) pool.emplace_back(body);

  for (long i = 0; i < limit; ++i) {
    Slot s;
    {
      std::unique_lock lk(m);
      Slot& slot = slots[static_cast<std::size_t>(i % window)];
      ready_cv.wait(lk, [&] { return slot.ready || setup_error; });
      if (!slot.ready) std::rethrow_exception(setup_error);
      s = std::move(slot);
      slot = Slot{};
      consumed = i + 1;
    }
    space_cv.notify_all();
    if (s.error) std::rethrow_exception(s.error);
    if (!consume(i, std::move(*s.result))) return;
  }
}

/// No per-item input: the item's index is all its draws depend on.
constexpr auto no_input = [](long) { return 0; };

// ---------------------------------------------------------------------------------------------
// HDF5 output

/// One output file; datasets are written whole (or per sample for frames) with fixed,
/// time-stamp-free property lists.
class H5Out {
 public:
  static constexpr int kDeflateLevel = 4;  ///< gzip level of every chunked dataset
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
      p.setDeflate(kDeflateLevel);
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

/// The defaults of --gains and --gateway, in the neuroservo home's layout.
constexpr const char* kGainsDefault = "config/control/gains.yaml";
constexpr const char* kGatewayDefault = "deploy/config/teacher/gateway.yaml";

struct Options {
  std::string module = "all";
  long count = 500;
  std::uint64_t seed = 1;
  std::string out = ".";
  double downscale = 4.0;
  std::string rig_file;
  std::string gains_file = io::resolve_data(kGainsDefault);
  std::string gateway_file = io::resolve_data(kGatewayDefault);
  int jobs = 0;  ///< worker threads, 0 = one per core
  /// Share of cerebellum.h5 drawn from random intrusions on the axis model (driver 3), the rest
  /// from loop episodes: the loop enters s_T at its boundary, so alone it never shows the deep
  /// entries and fast approaches the cerebellum must also answer.
  double cerebellum_intrusions = 0.5;
  /// v1, vh: a share of the states (wide_share) comes from scenarios whose pitch is drawn in
  /// ±wide_pitch_rad instead of the sampler's default range (0: off). The closed loop turns the
  /// objects beyond the scenarios' start and goal pitches (avoidance), and a network fails where
  /// it never saw such states (docs/snn.md, "V1's training states").
  double wide_pitch_rad = 0.0;
  double wide_share = 0.5;
  /// vh: share of the states taken along loop episodes (vh_driver) instead of the sampler.
  double vh_episodes = 0.0;
  /// vh: instead of generating, the states an eval avoidance run visited (its --out),
  /// those with true r <= traces_max_r_um.
  std::string from_traces;
  double traces_max_r_um = 1500.0;
};

/// `what` about a file option, saying for a default where it was looked for.
std::string file_error(const std::string& option, const std::string& path, const char* fallback,
                       const std::string& what) {
  return option + ": " + what +
         (path == io::resolve_data(fallback)
              ? " (" + io::default_hint("pass " + option + " FILE") + ")"
              : "");
}

/// Everything the generators share: the rig config (and its YAML text), the exact calibration, the
/// certified distance hook and, for the control sets, the gains.
struct Context {
  Options opt;
  int jobs = 1;  ///< --jobs resolved (0 → one per core)
  sim::RigConfig rig_cfg;
  std::string rig_yaml;
  /// s_T and τ_max of the episodes: --rig's `task` section (defaults when absent), as
  /// neuroservo-rig reads it and publishes it on task/goal.
  task::TaskParams task;
  regions::Calibration calibration;
  sim::ClosestDistanceFn distance = sim::certified_closest_distance();
  std::optional<control::ControlGains> gains;
  std::string gains_yaml;

  /// The gateway's per-axis bound of the teacher loop (--gateway), which every loop applies.
  const gateway::Drive& need_axis_max() {
    if (!axis_max) {
      if (!std::ifstream(opt.gateway_file))
        throw std::runtime_error(file_error("--gateway", opt.gateway_file, kGatewayDefault,
                                            "cannot read '" + opt.gateway_file + "'"));
      io::ConfigReader r = io::ConfigReader::from_file(opt.gateway_file);
      axis_max = gateway::load_params(r).axis_max;
    }
    return *axis_max;
  }
  std::optional<gateway::Drive> axis_max;

  const control::ControlGains& need_gains() {
    if (!gains) {
      std::ifstream in(opt.gains_file);
      if (!in)
        throw std::runtime_error(file_error("--gains", opt.gains_file, kGainsDefault,
                                            "cannot read '" + opt.gains_file + "'"));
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
    if (root["task"]) {
      io::ConfigReader task_cfg(root["task"], c.opt.rig_file, "task");
      task::TaskParams::table().read(task_cfg, c.task);
      task_cfg.finish();
    }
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

/// Seed of item `index` (a vh candidate state, an episode) of sub-stream `salt`: each item draws
/// from its own stream, so items can be made on any thread, in any order, with the same result.
std::uint64_t item_seed(std::uint64_t seed, std::uint64_t salt, std::uint64_t index) {
  return sub_seed(sub_seed(seed, salt), index);
}

/// A random state of a sampled scenario: both poses at the same progress u ∈ [0, 1] along the
/// scenario's straight start→goal path. With --wide-pitch, a draw of `wide_share` takes the
/// scenario from a second sampler (its own seed) whose pitch range is ±wide_pitch_rad.
struct PoseSampler {
  sim::ScenarioSampler scenarios;
  std::optional<sim::ScenarioSampler> wide;
  Random rnd;
  double wide_share = 0.0;
  PoseSampler(const Context& c, std::uint64_t scenario_seed, std::uint64_t progress_seed)
      : scenarios(c.rig_cfg, config(c, scenario_seed, 0.0)), rnd(progress_seed) {
    scenarios.set_closest_distance(c.distance);
    if (c.opt.wide_pitch_rad > 0.0) {
      try {
        wide.emplace(c.rig_cfg, config(c, sub_seed(scenario_seed, 7), c.opt.wide_pitch_rad));
      } catch (const std::invalid_argument& e) {
        throw std::invalid_argument("--wide-pitch " + io::format_number(c.opt.wide_pitch_rad) +
                                    ": " + e.what());
      }
      wide->set_closest_distance(c.distance);
      wide_share = c.opt.wide_share;
    }
  }
  std::array<sim::Pose, 2> next() {
    // The share's draw is taken only with --wide-pitch, so the default stream is unchanged.
    const bool from_wide = wide && rnd.uniform() < wide_share;
    const sim::Scenario s = (from_wide ? *wide : scenarios).sample();
    const double u = rnd.uniform();
    return {sim::ScenarioSampler::interpolate(s.start[0], s.goal[0], u),
            sim::ScenarioSampler::interpolate(s.start[1], s.goal[1], u)};
  }

 private:
  static sim::SamplerConfig config(const Context& c, std::uint64_t seed, double pitch_rad) {
    sim::SamplerConfig s;
    s.seed = seed;
    s.image_margin_px = margin_px(c);
    s.end_face_clear_px = end_face_clear_px(c);
    if (pitch_rad > 0.0) {
      s.pitch_min_rad = -pitch_rad;
      s.pitch_max_rad = pitch_rad;
    }
    return s;
  }
};

/// --wide-pitch's values, on a file whose states PoseSampler drew with it.
void wide_attrs(H5Out& f, const Context& c) {
  if (!(c.opt.wide_pitch_rad > 0.0)) return;
  H5Out::attr(f.file(), "wide_pitch_rad", {c.opt.wide_pitch_rad}, {1});
  H5Out::attr(f.file(), "wide_share", {c.opt.wide_share}, {1});
}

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

/// HDF5's deflate filter on one chunk (H5Zdeflate: compress2 at the dataset's level), run on a
/// worker so that compression, half of v1's cost, runs on every core; the shuffle filter before it
/// leaves 1-byte elements as they are. The bytes are those HDF5 would have written.
std::vector<std::uint8_t> deflate_chunk(const std::vector<std::uint8_t>& raw, int level) {
  uLongf size = compressBound(static_cast<uLong>(raw.size()));
  std::vector<std::uint8_t> out(size);
  if (compress2(out.data(), &size, raw.data(), static_cast<uLong>(raw.size()), level) != Z_OK)
    throw std::runtime_error("v1: zlib compress2 failed");
  out.resize(size);
  return out;
}

/// v1's `frames`, one chunk per frame, stored with the bytes of the sequential generator, which
/// wrote each sample with H5Dwrite through HDF5's chunk cache. Chunks deflated on the workers are
/// stored raw (H5Dwrite_chunk) in the order that cache stored them: it (the library's default size
/// and slots) held the last `cached_` frames until `frames` closed, after the other datasets. When
/// every frame fits in it, the frames go through H5Dwrite as before (the chunk index is created
/// at the first H5Dwrite; at most 1 MiB is then deflated on this thread).
class FrameWriter {
 public:
  FrameWriter(H5::DataSet& frames, long n, int H, int W) : frames_(frames), n_(n), H_(H), W_(W) {
    const H5::DSetAccPropList dapl = frames.getAccessPlist();
    std::size_t slots = 0, bytes = 0;
    double w0 = 0.0;
    dapl.getChunkCache(slots, bytes, w0);
    const std::size_t frame_bytes = static_cast<std::size_t>(H) * W;
    cached_ = std::min<long>(
        {2 * n, static_cast<long>(slots), static_cast<long>(bytes / frame_bytes)});
  }
  /// Whether the workers hand over deflated chunks (else raw frames).
  bool deflated() const { return cached_ < 2 * n_; }

  /// Sample i's frames (camera 1, camera 2), in sample order.
  void add(long i, std::array<std::vector<std::uint8_t>, 2>& frame) {
    if (!deflated()) {
      const hsize_t start[4] = {static_cast<hsize_t>(i), 0, 0, 0};
      const hsize_t cnt[4] = {1, 2, static_cast<hsize_t>(H_), static_cast<hsize_t>(W_)};
      H5::DataSpace sel = frames_.getSpace();
      sel.selectHyperslab(H5S_SELECT_SET, cnt, start);
      H5::DataSpace mem(4, cnt);
      std::vector<std::uint8_t> both = std::move(frame[0]);
      both.insert(both.end(), frame[1].begin(), frame[1].end());
      frames_.write(both.data(), H5::PredType::NATIVE_UINT8, mem, sel);
      return;
    }
    for (int cam = 0; cam < 2; ++cam) {
      if (2 * i + cam < 2 * n_ - cached_) write_chunk(2 * i + cam, frame[cam]);
      else last_.push_back(std::move(frame[cam]));
    }
  }
  /// After the other datasets, before `frames` closes.
  void finish() {
    if (!deflated()) return;
    for (long j = 0; j < static_cast<long>(last_.size()); ++j)
      write_chunk(2 * n_ - cached_ + j, last_[static_cast<std::size_t>(j)]);
    last_.clear();
  }

 private:
  void write_chunk(long k, const std::vector<std::uint8_t>& chunk) {  // k = 2·sample + camera
    const hsize_t offset[4] = {static_cast<hsize_t>(k / 2), static_cast<hsize_t>(k % 2), 0, 0};
    if (H5Dwrite_chunk(frames_.getId(), H5P_DEFAULT, 0, offset, chunk.size(), chunk.data()) < 0)
      throw std::runtime_error("v1: HDF5 could not write frame " + std::to_string(k % 2) +
                               " of sample " + std::to_string(k / 2));
  }
  H5::DataSet& frames_;
  long n_;
  int H_, W_;
  long cached_ = 0;
  std::vector<std::vector<std::uint8_t>> last_;  // the cache's last frames, in sample order
};

/// One v1 sample as a worker leaves it.
struct V1Sample {
  std::array<std::vector<std::uint8_t>, 2> frame;  ///< per camera [v, u]; deflated or raw
  sim::Truth truth;
  std::array<std::uint8_t, 4> valid{};
  std::uint64_t noise_seed = 0;
};

void gen_v1(Context& c, const fs::path& path) {
  const long n = c.opt.count;
  // The states are one sequential stream, drawn in sample order by run_ordered's prepare (the
  // sampler is a few % of a v1 sample's cost); rendering, noise and compression run on workers.
  PoseSampler poses(c, sub_seed(c.opt.seed, 1), sub_seed(c.opt.seed, 101));
  const sim::Rig probe(c.rig_cfg);
  const int W = probe.camera(0).width(), H = probe.camera(0).height();
  if (probe.camera(1).width() != W || probe.camera(1).height() != H)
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
  FrameWriter writer(frames, n, H, W);
  const bool deflate = writer.deflated();
  wide_attrs(f, c);

  std::vector<double> x, radius, poses_out;
  std::vector<std::uint8_t> valid;
  std::vector<std::int64_t> noise_seed;
  Progress bar("v1", n);
  run_ordered(
      c.jobs, n, [&](long) { return poses.next(); },
      [&] {
        return [&c, W, H, deflate, rig = sim::Rig(c.rig_cfg),
                renderer = sim::Renderer(c.rig_cfg.render)](long i,
                                                            std::array<sim::Pose, 2> pose) mutable {
          rig.reset(pose);
          V1Sample out;
          out.truth = rig.truth();
          out.noise_seed = sub_seed(c.opt.seed, 1000 + static_cast<std::uint64_t>(i));
          std::vector<std::uint8_t> buf(static_cast<std::size_t>(H) * W);
          for (int cam = 0; cam < 2; ++cam) {
            const cv::Mat img = renderer.render(rig, cam, out.noise_seed);
            for (int r = 0; r < H; ++r)
              std::copy(img.ptr<std::uint8_t>(r), img.ptr<std::uint8_t>(r) + W,
                        buf.begin() + static_cast<std::size_t>(r) * W);
            out.frame[cam] = deflate ? deflate_chunk(buf, H5Out::kDeflateLevel) : buf;
          }
          for (int o = 0; o < 2; ++o)
            for (int cam = 0; cam < 2; ++cam) {
              const Eigen::Vector2d uv = out.truth.x.uv(o, cam);
              out.valid[2 * o + cam] =
                  out.truth.alpha_defined[o][cam] && rig.camera(cam).in_image(uv) ? 1 : 0;
            }
          return out;
        };
      },
      [&](long i, V1Sample s) {
        writer.add(i, s.frame);
        const sim::Truth& t = s.truth;
        append(x, t.x.transpose());
        for (int o = 0; o < 2; ++o)
          for (int cam = 0; cam < 2; ++cam) radius.push_back(t.radius_px(o, cam));
        valid.insert(valid.end(), s.valid.begin(), s.valid.end());
        for (int o = 0; o < 2; ++o) {
          append(poses_out, t.pose[o].position_um.transpose());
          poses_out.push_back(t.pose[o].yaw_rad);
          poses_out.push_back(t.pose[o].pitch_rad);
        }
        noise_seed.push_back(static_cast<std::int64_t>(s.noise_seed));
        bar.update(i + 1);
        return true;
      });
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
  writer.finish();
}

/// One labelled vh state.
// ---------------------------------------------------------------------------------------------
// Episodes: pfc_predict, plan, cerebellum

enum class Driver : std::uint8_t {
  teacher = 0,
  random_smooth = 1,
  attraction_cerebellum = 2,
  random_intrusion = 3
};
constexpr const char* kDriverLegend =
    "0 = teacher loop: sat(τ_p + τ_r); 1 = random smooth drive (first-order filtered Gaussian "
    "rates); 2 = attraction + cerebellum only: sat(τ_p1 + τ_r) (no prediction, so crossing "
    "episodes enter s_T); 3 = random intrusion on the manipulator axis model, the cerebellum "
    "teacher reacting (control::random_intrusions; no rig: x, x_prev, x_d and pred_* are 0)";

/// pfc_predict's and plan's episodes: teacher-driven and randomly driven in turn.
Driver alternating_driver(long episode) {
  return episode % 2 == 0 ? Driver::teacher : Driver::random_smooth;
}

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
  const sim::Truth* truth = nullptr;  ///< the step's rig truth; valid during on_step only
};

/// Runs episodes on the declared loop (evaluation::InProcessLoop, exact features and true
/// distances: the labelled state). Episode e draws its scenario and its random drive from its own
/// streams (item_seed), so any thread may run it; `on_step` returns false to stop early. Built on
/// the calling thread (gains and gateway read there) and then only read: one runner serves every
/// thread, each running its episodes on its own loop.
class EpisodeRunner {
 public:
  EpisodeRunner(Context& c, std::uint64_t salt) : c_(c), salt_(salt) {
    const control::ControlGains& g = c.need_gains();
    sampler_.image_margin_px = margin_px(c);
    sampler_.end_face_clear_px = end_face_clear_px(c);
    sampler_.s_T_um = c.task.s_T;
    lc_.rig = c.rig_cfg;
    lc_.calibration = c.calibration;
    lc_.gains = g;
    lc_.period_s = g.dt;
    lc_.task = c.task;
    lc_.axis_max = c.need_axis_max();
    lc_.predictor.horizon = kHorizon;
    lc_.summary.horizon = kHorizon;
    lc_.summary.expected_members = kMembers;
    lc_.record_trace = false;
  }

  void run(long episode, Driver driver, const std::function<bool(const StepInfo&)>& on_step) const {
    const double dt = lc_.period_s;
    sim::SamplerConfig sc_cfg = sampler_;
    sc_cfg.seed = item_seed(c_.opt.seed, salt_, static_cast<std::uint64_t>(episode));
    sim::ScenarioSampler sampler(c_.rig_cfg, sc_cfg);
    sampler.set_closest_distance(c_.distance);
    Random rnd(item_seed(c_.opt.seed, salt_ + 100, static_cast<std::uint64_t>(episode)));
    evaluation::InProcessLoop loop(lc_,
                                   driver == Driver::attraction_cerebellum
                                       ? evaluation::Controller::attraction_cerebellum
                                       : evaluation::Controller::predictive,
                                   evaluation::Perception::truth);

    const sim::Scenario sc = sampler.sample();
    loop.start(sc);
    const sim::StateX x_d = loop.goal();

    // Random smooth drive: per axis a first-order filtered Gaussian rate (time constant 0.5 s),
    // scaled to a few hundred µm/s and a few tenths of rad/s.
    sim::Drive rate = sim::Drive::Zero();
    const double a = std::exp(-dt / 0.5), b = std::sqrt(1.0 - a * a);

    StepInfo info;
    info.x_d = x_d;
    bool have_prev = false;
    for (std::uint64_t k = 0; k < static_cast<std::uint64_t>(kEpisodeSteps); ++k) {
      const evaluation::LoopStep& st = loop.decide();
      const sim::Truth& t = st.truth;
      if (!t.x.allFinite()) return;  // an axis along a view axis: features undefined
      info.k = k;
      info.truth = &t;
      info.x_prev = have_prev ? info.x : t.x;
      info.x = t.x;
      info.s_prev = info.s;
      info.s_prev_valid = have_prev && info.s_valid;
      info.inside_prev = have_prev && info.cereb.active;
      info.s_valid = st.distance.valid;
      info.s = info.s_valid ? st.distance.s : Eigen::Vector3d::Zero();
      info.r = info.s_valid ? st.distance.sph.r : 0.0;
      info.summary = *st.summary;
      info.plan = st.plan;
      info.cereb = st.cerebellum;
      have_prev = true;
      if (!on_step(info)) return;

      // The loop's own command (teacher: sat(τ_p + τ_r); attraction_cerebellum: sat(τ_p1 + τ_r),
      // each through the gateway's per-axis clamp first), or a random drive in the planner's
      // place, through the same gateway rules.
      if (driver == Driver::random_smooth) {
        for (int i = 0; i < 10; ++i) {
          const double scale = i < 6 ? 400.0 : 0.15;
          rate[i] = a * rate[i] + b * scale * rnd.normal();
        }
        loop.advance_with(rate);
      } else {
        loop.advance();
      }
    }
  }

 private:
  const Context& c_;
  std::uint64_t salt_;
  sim::SamplerConfig sampler_;  ///< seed set per episode
  evaluation::LoopConfig lc_;
};

void guard_episodes(long episodes, long n, const char* module) {
  if (episodes > 50 * n + 100)
    throw std::runtime_error(std::string(module) + ": episodes yield too few samples");
}

// ---- vh ------------------------------------------------------------------------------------

struct VhSample {
  sim::Truth truth;
  regions::DistanceEstimate teacher;
};

/// vh's loop episodes: the teacher's loop, a random drive and the attraction + cerebellum loop
/// (no predictive term: it goes on into s_T, as an imperfect controller does) in turn.
Driver vh_driver(long episode) {
  constexpr std::array<Driver, 3> kDrivers{Driver::teacher, Driver::random_smooth,
                                           Driver::attraction_cerebellum};
  return kDrivers[static_cast<std::size_t>(episode % 3)];
}

/// Steps between the vh states an episode gives: kVhEpisodeStride, and kVhNearStride near contact
/// (r < 2 s_T), where the loop acts on VH's distance. Sparse enough that a set spans many
/// episodes (their states are strongly correlated), dense enough near contact to show approaches.
constexpr int kVhEpisodeStride = 6;
constexpr int kVhNearStride = 2;

/// The classical VH pipeline (eqs. 9–11, backend teacher with its defaults, the exact
/// calibration): the reference an SNN is compared with, stored beside vh.h5's truth labels.
/// Stateless: any thread may run it.
std::shared_ptr<regions::HighVisualCortex> vh_teacher(const Context& c) {
  regions::HighVisualCortexServiceConfig cfg;
  cfg.calibration = c.calibration;
  return regions::make_high_visual_cortex(cfg);
}

/// The columns every vh.h5 has (gen_vh's and gen_vh_traces'): a state's features x, its certified
/// distance, the classical teacher's estimate on x, and where the state comes from.
struct VhColumns {
  std::vector<double> x, s, sph, s_teacher;
  std::vector<std::uint8_t> overlap, teacher_valid;
  std::vector<std::int64_t> episode, step;

  void add(const task::StateX& x_true, const Eigen::Vector3d& s_true, double r, bool overlaps,
           const regions::DistanceEstimate& teacher, std::int64_t ep, std::int64_t k) {
    append(x, x_true.transpose());
    append(s, s_true.transpose());
    const geometry::Spherical sp = geometry::to_spherical(s_true);
    sph.insert(sph.end(), {r, sp.theta, sp.phi});
    overlap.push_back(overlaps ? 1 : 0);
    append(s_teacher, (teacher.valid ? teacher.s : Eigen::Vector3d::Zero()).transpose());
    teacher_valid.push_back(teacher.valid ? 1 : 0);
    episode.push_back(ep);
    step.push_back(k);
  }
  long size() const { return static_cast<long>(episode.size()); }
  /// Writes them, `episode_what` and `step_what` saying what the set's episode and step are.
  void write(H5Out& f, const std::string& episode_what, const std::string& step_what) const {
    const hsize_t N = static_cast<hsize_t>(size());
    f.write("x", x, {N, 12}, "px, rad", "features x (layout as in v1.h5)");
    f.write("s", s, {N, 3}, "µm", "s = p_b* − p_a*, zero on overlap");
    f.write("sph", sph, {N, 3}, "µm, rad, rad", "[r, θ, φ] of s (geometry::to_spherical; r = |s|)");
    f.write("overlap", overlap, {N}, "", "1 when the cylinders intersect (r = 0)");
    f.write("s_teacher", s_teacher, {N, 3}, "µm",
            "regions::HighVisualCortexTeacher (eqs. 9-11) on x with the exact calibration; 0 where "
            "teacher_valid = 0 (not a label: the classical reference)");
    f.write("teacher_valid", teacher_valid, {N}, "", "1 when the teacher's estimate is valid");
    f.write("episode", episode, {N}, "", episode_what);
    f.write("step", step, {N}, "", step_what);
  }
};

/// vh.h5: (1 - vh_episodes) n independent sampler states (PoseSampler), then vh_episodes n states
/// along loop episodes (vh_driver). The sampler alone is not the loop's distribution: the VH
/// trained on it erred +137 / 148 um (mean / std) within s_T on the states an all-SNN loop
/// visited, against 6 / 44 um on sampler states (docs/snn.md, "VH's training states").
void gen_vh(Context& c, const fs::path& path) {
  const long n = c.opt.count;
  const long n_episode = std::lround(c.opt.vh_episodes * static_cast<double>(n));
  const long n_sampler = n - n_episode;
  VhColumns cols;
  std::vector<double> pa, pb, ca, cb, Ja;  // what only a state of this rig's truth has
  Progress bar("vh", n);
  long done = 0, skipped = 0;
  auto make_teacher = [&c] { return vh_teacher(c); };
  auto add = [&](const VhSample& sample, std::int64_t ep, std::int64_t k) {
    const sim::Truth& t = sample.truth;
    cols.add(t.x, t.closest->s, t.closest->r, t.closest->overlap, sample.teacher, ep, k);
    append(pa, t.closest->pa.transpose());
    append(pb, t.closest->pb.transpose());
    for (int o = 0; o < 2; ++o) {
      auto& out = o == 0 ? ca : cb;
      append(out, t.cylinder[o].p.transpose());
      append(out, t.cylinder[o].d.transpose());
      append(Ja, t.J_alpha[o]);
    }
    bar.update(++done);
  };
  // Candidate j is a state of its own scenario stream (item_seed): the sampler is nearly all of
  // vh's cost, so it runs on the workers too; candidates without a label are skipped in order.
  if (n_sampler > 0) {
    run_ordered(
        c.jobs, std::numeric_limits<long>::max(), no_input,
        [&] {
          sim::Rig rig(c.rig_cfg);
          rig.set_closest_distance(c.distance);
          return [&c, rig = std::move(rig), teacher = make_teacher()](
                     long j, int) mutable -> std::optional<VhSample> {
            PoseSampler poses(c, item_seed(c.opt.seed, 2, j), item_seed(c.opt.seed, 102, j));
            rig.reset(poses.next());
            VhSample out;
            out.truth = rig.truth();
            // An uncertified distance or an undefined α is not a label.
            if (!out.truth.closest || !out.truth.x.allFinite()) return std::nullopt;
            out.teacher = teacher->step(static_cast<std::uint64_t>(j), out.truth.x);
            return out;
          };
        },
        [&](long, std::optional<VhSample> sample) {
          if (!sample) {
            if (++skipped > 100 * n + 1000) throw std::runtime_error("vh: too many unusable states");
            return true;
          }
          add(*sample, done, -1);
          return done < n_sampler;
        });
  }
  if (n_episode > 0) {
    const EpisodeRunner runner(c, 8);
    const double near_um = 2.0 * c.task.s_T;
    run_ordered(
        c.jobs, std::numeric_limits<long>::max(), no_input,
        [&] {
          return [&, teacher = make_teacher()](long e, int) {
            std::vector<std::pair<std::int64_t, VhSample>> out;
            runner.run(e, vh_driver(e), [&](const StepInfo& i) {
              const sim::Truth& t = *i.truth;
              if (!t.closest) return true;  // uncertified: not a label
              const int stride = t.closest->r < near_um ? kVhNearStride : kVhEpisodeStride;
              if (i.k % stride != 0) return true;
              VhSample v;
              v.truth = t;
              v.teacher = teacher->step(i.k, t.x);
              out.emplace_back(static_cast<std::int64_t>(i.k), std::move(v));
              return true;
            });
            return out;
          };
        },
        [&](long e, std::vector<std::pair<std::int64_t, VhSample>> states) {
          guard_episodes(e, n_episode, "vh");
          for (const auto& [k, v] : states) {
            if (done >= n) break;
            add(v, n_sampler + e, k);
          }
          return done < n;
        });
  }
  bar.finish();
  H5Out f(path);
  base_attrs(f, c, "vh", n,
             "sim::certified_closest_distance() (geometry::shortest_distance, certified gap <= 1e-3 "
             "µm) on the rig's true cylinders; x from sim::Rig::truth()");
  wide_attrs(f, c);
  if (n_episode > 0) H5Out::attr(f.file(), "vh_episodes", {c.opt.vh_episodes}, {1});
  cols.write(f,
             "the state's episode: its own index for a sampler state, n_sampler + e for a state "
             "of loop episode e (training holds out whole episodes)",
             "control step within the episode (-1: a sampler state)");
  const hsize_t N = static_cast<hsize_t>(n);
  f.write("pa", pa, {N, 3}, "µm", "closest point on a (world frame)");
  f.write("pb", pb, {N, 3}, "µm", "closest point on b (world frame)");
  f.write("cylinder_a", ca, {N, 2, 3}, "µm, -", "true cylinder a: [end-face centre p; unit axis d]");
  f.write("cylinder_b", cb, {N, 2, 3}, "µm, -", "true cylinder b: [end-face centre p; unit axis d]");
  f.write("J_alpha", Ja, {N, 2, 2, 2}, "rad/rad",
          "ᶜᵅJ_w at the sample's pose [object, (α1, α2), (yaw, pitch)]");
}

/// vh.h5 from an eval run's traces (--from-traces): the states the loop itself visited, with
/// the rig's true features x and the certified distance the evaluation recorded, e.g. of a loop
/// on its SNNs, whose errors take it where no teacher-driven episode goes (near contact with VH
/// reading high). A trace keeps neither the cylinders nor the closest points, so this set has no
/// pa, pb, cylinder_a/b, J_alpha; what train vh and eval perception read is all there. The traces
/// must come from this rig (--rig, as the eval's): their x were rendered by it.
void gen_vh_traces(Context& c, const fs::path& path) {
  const evaluation::TraceStates visited =
      evaluation::load_trace_states(c.opt.from_traces, c.opt.traces_max_r_um, false);
  const auto teacher = vh_teacher(c);
  VhColumns cols;
  for (const auto& [e, r] : visited.states)
    cols.add(r.x_true, r.s, r.r, r.overlap, teacher->step(r.k, r.x_true), e,
             static_cast<std::int64_t>(r.k));
  const long n = cols.size();
  if (n == 0)
    throw std::runtime_error("--from-traces '" + c.opt.from_traces + "': no state with true r <= " +
                             std::to_string(c.opt.traces_max_r_um) + " um and known features");
  std::cerr << "vh: " << n << " states of " << visited.files << " traces (" << visited.beyond
            << " beyond --traces-max-r, " << visited.unknown << " without truth)\n";
  // The set's seed is the eval's (its scenarios'), from the run's summary when there.
  if (std::ifstream sum(fs::path(c.opt.from_traces) / "summary.json"); sum) {
    const nlohmann::json j = nlohmann::json::parse(sum, nullptr, false);
    if (j.is_object() && j.contains("seed") && j["seed"].is_number_unsigned())
      c.opt.seed = j["seed"].get<std::uint64_t>();
  }
  H5Out f(path);
  base_attrs(f, c, "vh", n,
             "the certified distance an eval run recorded on the rig's true cylinders (trace "
             "columns r_um, s_*_um, overlap); x the rig's true features (true_*)");
  f.attr("from_traces", fs::absolute(c.opt.from_traces).string());
  H5Out::attr(f.file(), "traces_max_r_um", {c.opt.traces_max_r_um}, {1});
  cols.write(f, "the trace's episode (training holds out whole episodes)",
             "control step k within the episode");
}

/// One pfc_predict window: s_{t−4} … s_t and s_{t+1} … s_{t+3}, row-major.
struct PredictWindow {
  std::int64_t t = 0;
  std::array<double, kHistory * 3> history{};
  std::array<double, kHorizon * 3> next{};
};

void gen_pfc_predict(Context& c, const fs::path& path) {
  const long n = c.opt.count;
  const EpisodeRunner runner(c, 3);
  std::vector<double> hist, next;
  std::vector<std::int64_t> episode, step;
  std::vector<std::uint8_t> driver;
  Progress bar("pfc_predict", n);
  long done = 0;
  run_ordered(
      c.jobs, std::numeric_limits<long>::max(), no_input,
      [&] {
        return [&](long e, int) {
          std::vector<std::optional<Eigen::Vector3d>> s;
          runner.run(e, alternating_driver(e), [&](const StepInfo& i) {
            s.push_back(i.s_valid ? std::optional(i.s) : std::nullopt);
            return true;
          });
          std::vector<PredictWindow> out;
          const int T = static_cast<int>(s.size());
          for (int t = kHistory - 1; t + kHorizon < T; t += kPredictStride) {
            bool ok = true;
            for (int j = t - kHistory + 1; j <= t + kHorizon; ++j) ok = ok && s[j].has_value();
            if (!ok) continue;
            PredictWindow w;
            w.t = t;
            for (int j = 0; j < kHistory; ++j)
              for (int a = 0; a < 3; ++a) w.history[3 * j + a] = (*s[t - kHistory + 1 + j])[a];
            for (int j = 0; j < kHorizon; ++j)
              for (int a = 0; a < 3; ++a) w.next[3 * j + a] = (*s[t + 1 + j])[a];
            out.push_back(w);
          }
          return out;
        };
      },
      [&](long e, std::vector<PredictWindow> windows) {
        guard_episodes(e, n, "pfc_predict");
        for (const PredictWindow& w : windows) {
          if (done >= n) break;
          hist.insert(hist.end(), w.history.begin(), w.history.end());
          next.insert(next.end(), w.next.begin(), w.next.end());
          episode.push_back(e);
          step.push_back(w.t);
          driver.push_back(static_cast<std::uint8_t>(alternating_driver(e)));
          bar.update(++done);
        }
        return done < n;
      });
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
            "ensemble mean s̄ of steps t+1..t+q (regions::PredictionMemberTeacher 0..2 + summarise)");
    f.write("pred_sigma", sigma, {N, kHorizon}, "µm", "ensemble spread σ of steps t+1..t+q");
    f.write("pred_members", members, {N}, "", "members that contributed (0: no prediction yet)");
    f.write("episode", episode, {N}, "", "episode index");
    f.write("step", step, {N}, "", "control step t");
    f.write("driver", driver, {N}, "", kDriverLegend);
  }
};

void gen_plan(Context& c, const fs::path& path) {
  const long n = c.opt.count;
  const EpisodeRunner runner(c, 4);
  StateColumns cols;
  std::vector<double> p1, p2, p;
  Progress bar("plan", n);
  long done = 0;
  run_ordered(
      c.jobs, std::numeric_limits<long>::max(), no_input,
      [&] {
        return [&](long e, int) {
          std::vector<StepInfo> out;
          runner.run(e, alternating_driver(e), [&](const StepInfo& i) {
            if (static_cast<long>(out.size()) >= n) return false;  // more than the set needs
            if (i.k % kPlanStride == 0) out.push_back(i);
            return true;
          });
          return out;
        };
      },
      [&](long e, std::vector<StepInfo> steps) {
        guard_episodes(e, n, "plan");
        for (const StepInfo& i : steps) {
          if (done >= n) break;
          cols.add(i, e, alternating_driver(e));
          append(p1, i.plan.tau_p1.transpose());
          append(p2, i.plan.tau_p2.transpose());
          append(p, i.plan.tau_p.transpose());
          bar.update(++done);
        }
        return done < n;
      });
  bar.finish();
  H5Out f(path);
  base_attrs(f, c, "plan", n,
             "regions::PlanningTeacher (eqs. 16-19; gains from gains_yaml, exact calibration) on "
             "x_t, x_{t−1}, x_d and the prediction summary, along episodes driven as in `driver`");
  H5Out::attr(f.file(), "gains_yaml", c.gains_yaml);
  H5Out::attr(f.file(), "dt_s", {c.gains->dt}, {1});
  // The task the labels were made for: pfc_plan's networks learn eq. 17's gate at s_T and
  // eq. 19's bound τ_max, so `neuroservo train pfc_plan` records them in the model.
  H5Out::attr(f.file(), "s_T_um", {c.task.s_T}, {1});
  H5Out::attr(f.file(), "tau_max", {c.task.tau_max}, {1});
  const hsize_t N = static_cast<hsize_t>(n);
  cols.write(f, N);
  f.write("tau_p1", p1, {N, 10}, "µm/s, rad/s", "attraction τ_p1 (eq. 16), SPEC τ order");
  f.write("tau_p2", p2, {N, 10}, "µm/s, rad/s", "predictive repulsion τ_p2 (eq. 17)");
  f.write("tau_p", p, {N, 10}, "µm/s, rad/s", "τ_p = sat(τ_p1 + τ_p2, τ_max) (eq. 19)");
}

/// The cerebellum teacher's inside steps on random intrusions (control::random_intrusions, seeded
/// from the set's seed; the kind the repulsion gains were tuned on): the pair starts anywhere in
/// s_T, closing at up to 400 µm/s, and the teacher drives it out on the axis model, its drive
/// bounded to τ_max as the gateway bounds it. Episodes are numbered from `first_episode`.
std::vector<std::pair<long, StepInfo>> intrusion_steps(const Context& c, long n,
                                                        long first_episode) {
  const control::ControlGains& g = *c.gains;
  const task::TaskParams& task = c.task;
  regions::CerebellumTeacher::Params tp;
  tp.repulsion = g.repulsion_params(task);
  evaluation::ReactionOptions ro;
  ro.dt = g.dt;
  ro.tau_max = task.tau_max;
  std::vector<std::pair<long, StepInfo>> out;
  for (std::uint64_t round = 0; static_cast<long>(out.size()) < n; ++round) {
    control::RepulsionTuningOptions io;
    io.seed = item_seed(c.opt.seed, 6, round);
    io.episodes = 256;
    io.s_T = task.s_T;
    io.dt = g.dt;
    io.tau_max = task.tau_max;
    const auto eps = control::random_intrusions(io);
    for (std::size_t e = 0; e < eps.size() && static_cast<long>(out.size()) < n; ++e) {
      regions::CerebellumTeacher driver(tp), labeller(tp);
      const auto path = evaluation::run_reaction(driver, nullptr, eps[e], task.s_T, ro);
      bool inside_prev = false;
      for (std::size_t t = 0; t + 1 < path.s.size() && static_cast<long>(out.size()) < n; ++t) {
        StepInfo i;
        i.x.setZero();  // no rig: no image features
        i.x_prev.setZero();
        i.x_d.setZero();
        i.k = t;
        i.s = path.s[t];
        i.r = i.s.norm();
        i.s_valid = true;
        i.cereb = labeller.step(t, i.s, true);
        i.s_prev = t > 0 ? path.s[t - 1] : Eigen::Vector3d::Zero();
        i.s_prev_valid = t > 0;
        i.inside_prev = inside_prev;
        inside_prev = i.cereb.active;
        if (!i.cereb.active) continue;
        out.emplace_back(first_episode + static_cast<long>(round * eps.size() + e), i);
      }
    }
  }
  return out;
}

void gen_cerebellum(Context& c, const fs::path& path) {
  const long n_all = c.opt.count;
  const long n_intrusions = std::lround(c.opt.cerebellum_intrusions * double(n_all));
  const long n = n_all - n_intrusions;
  const EpisodeRunner runner(c, 5);
  StateColumns cols;
  std::vector<double> tau, tau_tilde;
  Progress bar("cerebellum", n_all);
  long done = 0;
  const Driver d = Driver::attraction_cerebellum;
  if (n > 0)
  run_ordered(
      c.jobs, std::numeric_limits<long>::max(), no_input,
      [&] {
        return [&](long e, int) {
          std::vector<StepInfo> out;
          runner.run(e, d, [&](const StepInfo& i) {
            if (static_cast<long>(out.size()) >= std::min<long>(n, kCerebellumPerEpisode))
              return false;
            if (!i.cereb.active) return true;  // only states inside s_T carry a reaction to learn
            out.push_back(i);
            // The rig has no contact physics: once the pair overlaps it can stay inside the other
            // object for many steps. One contact sample (eq. 15) per episode is kept, then it ends.
            return i.r > 0.0;
          });
          return out;
        };
      },
      [&](long e, std::vector<StepInfo> steps) {
        guard_episodes(e, n, "cerebellum");
        for (const StepInfo& i : steps) {
          if (done >= n) break;
          cols.add(i, e, d);
          append(tau, i.cereb.tau.transpose());
          append(tau_tilde, i.cereb.tau_tilde.transpose());
          bar.update(++done);
        }
        return done < n;
      });
  // Loop episodes are numbered 0, 1, ...; the intrusions after the last of them.
  long last_episode = -1;
  for (long e : cols.episode) last_episode = std::max(last_episode, e);
  for (const auto& [e, i] : intrusion_steps(c, n_intrusions, last_episode + 1)) {
    cols.add(i, e, Driver::random_intrusion);
    append(tau, i.cereb.tau.transpose());
    append(tau_tilde, i.cereb.tau_tilde.transpose());
    bar.update(++done);
  }
  bar.finish();
  H5Out f(path);
  base_attrs(f, c, "cerebellum", n_all,
             "regions::CerebellumTeacher (eqs. 13-15, gains from gains_yaml) on the true s_t "
             "along episodes driven as in `driver` (loop episodes, then random intrusions on the "
             "axis model); only steps with r <= s_T");
  H5Out::attr(f.file(), "intrusion_share", {c.opt.cerebellum_intrusions}, {1});
  H5Out::attr(f.file(), "gains_yaml", c.gains_yaml);
  H5Out::attr(f.file(), "dt_s", {c.gains->dt}, {1});
  H5Out::attr(f.file(), "s_T_um", {c.task.s_T}, {1});
  const hsize_t N = static_cast<hsize_t>(n_all);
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
  auto has = [&](const char* m) { return std::find(modules.begin(), modules.end(), m) != modules.end(); };
  if (opt.wide_pitch_rad > 0.0 && !has("v1") && !has("vh")) {
    std::cerr << "neuroservo dataset: --wide-pitch applies to --module v1 and vh only (got '"
              << opt.module << "')\n";
    return 2;
  }
  if (!opt.from_traces.empty() && opt.module != "vh") {
    std::cerr << "neuroservo dataset: --from-traces makes a vh set only (--module vh; got '"
              << opt.module << "')\n";
    return 2;
  }
  if (!opt.from_traces.empty() && (opt.vh_episodes > 0.0 || opt.wide_pitch_rad > 0.0)) {
    std::cerr << "neuroservo dataset: --from-traces takes the traces' states; --vh-episodes and "
                 "--wide-pitch generate states and do not apply\n";
    return 2;
  }
  if (opt.vh_episodes > 0.0 && !has("vh")) {
    std::cerr << "neuroservo dataset: --vh-episodes applies to --module vh only (got '"
              << opt.module << "')\n";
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
    c.jobs = opt.jobs > 0 ? opt.jobs
                          : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
    // Parallelism is over samples; OpenCV's own pool inside each render would only oversubscribe.
    if (c.jobs > 1) cv::setNumThreads(1);
    load_rig(c);
    // Fail before any work when a control set needs gains that cannot be read.
    for (const auto& m : modules)
      if (m == "pfc_predict" || m == "plan" || m == "cerebellum" ||
          (m == "vh" && opt.vh_episodes > 0.0))
        c.need_gains();
    for (const auto& m : modules) {
      // Written under a temporary name and renamed when complete: a failed run leaves no
      // truncated <module>.h5 behind.
      const fs::path path = fs::path(opt.out) / (m + ".h5");
      partial = path;
      partial += ".part";
      if (m == "v1") gen_v1(c, partial);
      else if (m == "vh" && !opt.from_traces.empty()) gen_vh_traces(c, partial);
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
                     "Rig config YAML (its `rig` section, as neuroservo-rig reads it; its `task` "
                     "section gives s_T and tau_max, default 400 um and 2000)")
          ->check(CLI::ExistingFile);
      app.add_option("--gains", opt->gains_file, "Teacher gains (pfc_predict, plan, cerebellum)")
          ->capture_default_str();
      app.add_option("--cerebellum-intrusions", opt->cerebellum_intrusions,
                     "Share of cerebellum.h5 from random intrusions on the axis model (driver 3); "
                     "the rest from loop episodes (driver 2)")
          ->capture_default_str()
          ->check(CLI::Range(0.0, 1.0));
      app.add_option("--wide-pitch", opt->wide_pitch_rad,
                     "v1, vh: draw --wide-share of the states from scenarios with pitch in +-RAD "
                     "(within the rig's pitch travel) instead of the sampler's +-0.25 rad; 0: off")
          ->capture_default_str()
          ->check(CLI::Range(0.0, 1.5));
      app.add_option("--wide-share", opt->wide_share,
                     "v1, vh: share of the states drawn with --wide-pitch, in [0, 1]")
          ->capture_default_str()
          ->check(CLI::Range(0.0, 1.0));
      app.add_option("--vh-episodes", opt->vh_episodes,
                     "vh: share of the states taken along loop episodes (the teacher's loop, a "
                     "random drive and attraction + cerebellum in turn; every 6th step, every "
                     "2nd within 2 s_T), the rest from the scenario sampler, in [0, 1]")
          ->capture_default_str()
          ->check(CLI::Range(0.0, 1.0));
      app.add_option("--from-traces", opt->from_traces,
                     "vh: instead of generating, the states an `eval avoidance` run "
                     "visited (DIR its --out): true features, the recorded certified distance; "
                     "--count and --seed do not apply, --rig must be the eval's")
          ->check(CLI::ExistingDirectory);
      app.add_option("--traces-max-r", opt->traces_max_r_um,
                     "vh with --from-traces: only states with true r up to this [um]")
          ->capture_default_str()
          ->check(CLI::Range(0.0, 1e6));
      app.add_option("--jobs,-j", opt->jobs,
                     "Threads (0: one per core); the files are the same for every value")
          ->capture_default_str()
          ->check(CLI::Range(0, 1024));
      app.add_option("--gateway", opt->gateway_file,
                     "Gateway config whose per-axis bound (axis_max) the episode loop applies")
          ->capture_default_str();
      return [opt] { return run(*opt); };
    }};
