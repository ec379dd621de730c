#include "neuroservo/evaluation/report.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iomanip>
#include <ostream>
#include <stdexcept>

namespace neuroservo::evaluation {

namespace {

/// JSON has no NaN: unknown values are null.
nlohmann::json num(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

double mean(const std::vector<double>& v) {
  if (v.empty()) return NAN;
  double s = 0.0;
  for (double x : v) s += x;
  return s / static_cast<double>(v.size());
}

double median(std::vector<double> v) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

}  // namespace

ControllerSummary summarise(const std::vector<EpisodeResult>& results) {
  ControllerSummary s;
  s.episodes = static_cast<int>(results.size());
  std::vector<double> intr, rmin, inside, to_goal, err, blind;
  for (const auto& r : results) {
    if (r.collision_steps > 0) ++s.episodes_with_collision;
    s.collision_steps += r.collision_steps;
    if (r.deepest_intrusion_um > 0.0) ++s.episodes_intruding;
    intr.push_back(r.deepest_intrusion_um);
    if (std::isfinite(r.r_min)) rmin.push_back(r.r_min);
    inside.push_back(r.steps_inside);
    if (r.goal_reached) {
      ++s.goals_reached;
      to_goal.push_back(r.steps_to_goal);
    }
    if (std::isfinite(r.goal_error_px)) err.push_back(r.goal_error_px);
    blind.push_back(r.blind_steps);
    s.safe_stops += r.safe_stops;
  }
  s.mean_deepest_intrusion_um = intr.empty() ? 0.0 : mean(intr);
  s.max_deepest_intrusion_um = intr.empty() ? 0.0 : *std::max_element(intr.begin(), intr.end());
  s.mean_r_min_um = mean(rmin);
  s.min_r_min_um = rmin.empty() ? NAN : *std::min_element(rmin.begin(), rmin.end());
  s.mean_steps_inside = mean(inside);
  s.goal_reach_rate = s.episodes ? static_cast<double>(s.goals_reached) / s.episodes : NAN;
  s.mean_steps_to_goal = mean(to_goal);
  s.median_steps_to_goal = median(to_goal);
  s.mean_final_goal_error_px = mean(err);
  s.mean_blind_steps = mean(blind);
  return s;
}

int fig13_episode(const std::vector<EpisodeResult>& predictive) {
  if (predictive.empty()) return -1;
  std::vector<std::pair<double, int>> inside;
  for (const auto& r : predictive)
    if (r.deepest_intrusion_um > 0.0) inside.push_back({r.deepest_intrusion_um, r.episode});
  if (inside.empty()) return predictive.front().episode;
  std::stable_sort(inside.begin(), inside.end(),
                   [](const auto& a, const auto& b) { return a.first < b.first; });
  return inside[inside.size() / 2].second;
}

Comparison compare(const std::vector<EpisodeResult>& predictive,
                   const std::vector<EpisodeResult>& baseline) {
  std::map<int, const EpisodeResult*> base;
  for (const auto& r : baseline) base[r.episode] = &r;
  Comparison c;
  std::vector<double> p_in, b_in;
  for (const auto& p : predictive) {
    const auto it = base.find(p.episode);
    if (it == base.end()) continue;
    const EpisodeResult& b = *it->second;
    ++c.paired_episodes;
    if (p.deepest_intrusion_um < b.deepest_intrusion_um) ++c.predictive_shallower;
    if (p.deepest_intrusion_um > b.deepest_intrusion_um) ++c.predictive_deeper;
    if (p.deepest_intrusion_um > 0.0 || b.deepest_intrusion_um > 0.0) {
      p_in.push_back(p.deepest_intrusion_um);
      b_in.push_back(b.deepest_intrusion_um);
    }
  }
  c.episodes_either_intrudes = static_cast<int>(p_in.size());
  c.predictive_mean_intrusion_um = p_in.empty() ? 0.0 : mean(p_in);
  c.baseline_mean_intrusion_um = b_in.empty() ? 0.0 : mean(b_in);
  c.ratio = c.baseline_mean_intrusion_um > 0.0
                ? c.predictive_mean_intrusion_um / c.baseline_mean_intrusion_um
                : NAN;
  return c;
}

nlohmann::json to_json(const ControllerSummary& s) {
  return {{"episodes", s.episodes},
          {"episodes_with_collision", s.episodes_with_collision},
          {"collision_steps", s.collision_steps},
          {"episodes_intruding", s.episodes_intruding},
          {"mean_deepest_intrusion_um", num(s.mean_deepest_intrusion_um)},
          {"max_deepest_intrusion_um", num(s.max_deepest_intrusion_um)},
          {"mean_r_min_um", num(s.mean_r_min_um)},
          {"min_r_min_um", num(s.min_r_min_um)},
          {"mean_steps_inside", num(s.mean_steps_inside)},
          {"goals_reached", s.goals_reached},
          {"goal_reach_rate", num(s.goal_reach_rate)},
          {"mean_steps_to_goal", num(s.mean_steps_to_goal)},
          {"median_steps_to_goal", num(s.median_steps_to_goal)},
          {"mean_final_goal_error_px", num(s.mean_final_goal_error_px)},
          {"mean_blind_steps", num(s.mean_blind_steps)},
          {"safe_stops", s.safe_stops}};
}

regions::ShadowByRegion summarise_shadow(const std::vector<EpisodeResult>& results) {
  regions::ShadowByRegion sum;
  for (const EpisodeResult& r : results)
    for (const auto& [name, stats] : r.shadow) regions::add_shadow(sum, name, stats);
  return sum;
}

nlohmann::json to_json(const regions::ShadowByRegion& shadow) {
  nlohmann::json j = nlohmann::json::object();
  for (const auto& [name, stats] : shadow) {
    nlohmann::json f = nlohmann::json::array();
    for (const auto& x : stats.features())
      f.push_back({{"name", x.name}, {"n", x.n}, {"missing", x.missing}, {"mean", x.mean()},
                   {"mean_abs", x.mean_abs()}, {"rms", x.rms()}, {"max_abs", x.max_abs}});
    j[name] = {{"steps", stats.steps()}, {"features", f}};
  }
  return j;
}

nlohmann::json to_json(const Comparison& c) {
  return {{"paired_episodes", c.paired_episodes},
          {"episodes_either_intrudes", c.episodes_either_intrudes},
          {"predictive_mean_intrusion_um", num(c.predictive_mean_intrusion_um)},
          {"baseline_mean_intrusion_um", num(c.baseline_mean_intrusion_um)},
          {"ratio_predictive_to_baseline", num(c.ratio)},
          {"predictive_shallower", c.predictive_shallower},
          {"predictive_deeper", c.predictive_deeper}};
}

nlohmann::json to_json(const EpisodeResult& r) {
  return {{"episode", r.episode},
          {"controller", to_string(r.controller)},
          {"perception", to_string(r.perception)},
          {"crossing", r.crossing},
          {"straight_path_gap_um", num(r.straight_path_gap_um)},
          {"steps", r.steps},
          {"collision_steps", r.collision_steps},
          {"r_start_um", num(r.r_start)},
          {"r_min_um", num(r.r_min)},
          {"deepest_intrusion_um", num(r.deepest_intrusion_um)},
          {"steps_inside", r.steps_inside},
          {"goal_reached", r.goal_reached},
          {"steps_to_goal", r.steps_to_goal},
          {"goal_error_px_start", num(r.goal_error_px_start)},
          {"goal_error_px", num(r.goal_error_px)},
          {"goal_error_rad", num(r.goal_error_rad)},
          {"blind_steps", r.blind_steps},
          {"safe_stops", r.safe_stops}};
}

namespace {

/// The trace's columns in order: write_trace_csv writes them, read_trace_csv finds them by name.
const std::vector<std::string>& trace_columns() {
  static const std::vector<std::string> c = [] {
    std::vector<std::string> v = {"k", "r_um", "s_x_um", "s_y_um", "s_z_um", "overlap",
                                  "r_est_um", "r_pred_um", "sigma_pred_um", "goal_error_px",
                                  "goal_error_rad", "valid_a1", "valid_a2", "valid_b1",
                                  "valid_b2", "tau_attraction", "tau_predictive", "tau_reactive"};
    for (int i = 0; i < 10; ++i) v.push_back("tau_" + std::to_string(i));
    v.push_back("safe_stop");
    static const char* const kX[12] = {"u_a1", "v_a1", "u_a2", "v_a2", "u_b1", "v_b1",
                                       "u_b2", "v_b2", "alpha_a1", "alpha_a2", "alpha_b1",
                                       "alpha_b2"};
    for (const char* n : kX) v.push_back(std::string("v1_") + n);
    for (const char* n : kX) v.push_back(std::string("true_") + n);
    return v;
  }();
  return c;
}

}  // namespace

void write_trace_csv(std::ostream& out, const EpisodeResult& r) {
  const std::vector<std::string>& cols = trace_columns();
  for (std::size_t i = 0; i < cols.size(); ++i) out << (i ? "," : "") << cols[i];
  out << '\n';
  out << std::setprecision(9);
  auto f = [&](double v) -> std::ostream& {
    if (std::isfinite(v)) out << v;  // empty field = unknown
    return out;
  };
  for (const StepRecord& s : r.trace) {
    out << s.k << ',';
    f(s.r) << ',';
    f(s.s.x()) << ',';
    f(s.s.y()) << ',';
    f(s.s.z()) << ',' << (s.overlap ? 1 : 0) << ',';
    f(s.r_est) << ',';
    f(s.r_pred) << ',';
    f(s.sigma_pred) << ',';
    f(s.goal_error_px) << ',';
    f(s.goal_error_rad);
    for (bool v : s.views_valid) out << ',' << (v ? 1 : 0);
    out << ',';
    f(s.tau_attraction) << ',';
    f(s.tau_predictive) << ',';
    f(s.tau_reactive);
    for (int i = 0; i < 10; ++i) {
      out << ',';
      f(s.tau[i]);
    }
    out << ',' << (s.safe_stop ? 1 : 0);
    for (int i = 0; i < 12; ++i) {
      out << ',';
      f(s.x_est[i]);
    }
    for (int i = 0; i < 12; ++i) {
      out << ',';
      f(s.x_true[i]);
    }
    out << '\n';
  }
}

std::vector<StepRecord> read_trace_csv(std::istream& in, const std::string& where) {
  auto split = [](const std::string& line) {
    std::vector<std::string> f;
    std::size_t a = 0;
    for (;;) {
      const std::size_t b = line.find(',', a);
      f.push_back(line.substr(a, b == std::string::npos ? std::string::npos : b - a));
      if (b == std::string::npos) return f;
      a = b + 1;
    }
  };
  std::string line;
  if (!std::getline(in, line)) throw std::runtime_error(where + ": empty (no header)");
  if (!line.empty() && line.back() == '\r') line.pop_back();
  const std::vector<std::string> header = split(line);
  const std::vector<std::string>& cols = trace_columns();
  std::vector<std::size_t> at(cols.size());
  for (std::size_t c = 0; c < cols.size(); ++c) {
    const auto it = std::find(header.begin(), header.end(), cols[c]);
    if (it == header.end())
      throw std::runtime_error(where + ": not a trace of this build: no column '" + cols[c] + "'");
    at[c] = static_cast<std::size_t>(it - header.begin());
  }
  std::vector<StepRecord> rows;
  for (long n = 2; std::getline(in, line); ++n) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) continue;
    const std::vector<std::string> f = split(line);
    if (f.size() != header.size())
      throw std::runtime_error(where + ":" + std::to_string(n) + ": " + std::to_string(f.size()) +
                               " fields, the header has " + std::to_string(header.size()));
    std::size_t c = 0;
    auto num = [&]() -> double {
      const std::string& v = f[at[c]];
      const std::string& name = cols[c++];
      if (v.empty()) return NAN;
      std::size_t used = 0;
      double d = 0;
      try {
        d = std::stod(v, &used);
      } catch (const std::exception&) {
        used = 0;
      }
      if (used != v.size())
        throw std::runtime_error(where + ":" + std::to_string(n) + ": column '" + name +
                                 "' is not a number: '" + v + "'");
      return d;
    };
    StepRecord s;
    const double k = num();
    if (!(k >= 0)) throw std::runtime_error(where + ":" + std::to_string(n) + ": no step k");
    s.k = static_cast<std::uint64_t>(k);
    s.r = num();
    for (int i = 0; i < 3; ++i) s.s(i) = num();
    s.overlap = num() != 0.0;
    s.r_est = num();
    s.r_pred = num();
    s.sigma_pred = num();
    s.goal_error_px = num();
    s.goal_error_rad = num();
    for (bool& v : s.views_valid) v = num() != 0.0;
    s.tau_attraction = num();
    s.tau_predictive = num();
    s.tau_reactive = num();
    for (int i = 0; i < 10; ++i) s.tau[i] = num();
    s.safe_stop = num() != 0.0;
    for (int i = 0; i < 12; ++i) s.x_est[i] = num();
    for (int i = 0; i < 12; ++i) s.x_true[i] = num();
    rows.push_back(std::move(s));
  }
  return rows;
}

std::vector<StepRecord> load_trace_csv(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read trace '" + path + "'");
  return read_trace_csv(in, "trace '" + path + "'");
}

std::vector<TraceFile> find_traces(const std::string& dir, const std::string& controller) {
  namespace fs = std::filesystem;
  fs::path d(dir);
  if (fs::is_directory(d / "traces")) d /= "traces";
  if (!fs::is_directory(d)) throw std::runtime_error("traces: '" + dir + "' is not a directory");
  std::vector<TraceFile> out;
  for (const auto& e : fs::directory_iterator(d)) {
    // episode_NNNN_<controller>.csv; the spike files (…_spikes.csv) are not traces.
    const std::string n = e.path().filename().string();
    if (n.size() < 18 || n.rfind("episode_", 0) != 0 || e.path().extension() != ".csv" ||
        n.find("_spikes.csv") != std::string::npos || n[12] != '_')
      continue;
    const std::string digits = n.substr(8, 4);
    if (!std::all_of(digits.begin(), digits.end(), [](char c) { return c >= '0' && c <= '9'; }))
      continue;
    TraceFile t{e.path().string(), std::stoi(digits), n.substr(13, n.size() - 13 - 4)};
    if (controller.empty() || t.controller == controller) out.push_back(std::move(t));
  }
  std::sort(out.begin(), out.end(), [](const TraceFile& a, const TraceFile& b) {
    return a.episode != b.episode ? a.episode < b.episode : a.controller < b.controller;
  });
  if (out.empty())
    throw std::runtime_error("traces: '" + dir + "' has no episode_*_<controller>.csv" +
                             (controller.empty() ? "" : " of controller " + controller) +
                             " (eval avoidance writes them under its --out/traces unless --no-traces)");
  return out;
}

TraceStates load_trace_states(const std::string& dir, double max_r_um, bool v1_x) {
  const std::vector<TraceFile> files = find_traces(dir);
  TraceStates out;
  out.files = files.size();
  for (const TraceFile& file : files)
    for (StepRecord& r : load_trace_csv(file.path)) {
      if (!std::isfinite(r.r) || !r.s.allFinite() || !(v1_x ? r.x_est : r.x_true).allFinite()) {
        ++out.unknown;
        continue;
      }
      if (r.r > max_r_um) {
        ++out.beyond;
        continue;
      }
      out.states.push_back({file.episode, std::move(r)});
    }
  return out;
}

namespace {

/// `write(out)` into `path` through `path.part`, renamed when complete.
void save_through_part(const std::string& path, const std::function<void(std::ostream&)>& write) {
  const std::string part = path + ".part";
  {
    std::ofstream out(part);
    if (!out) throw std::runtime_error("cannot write " + part);
    write(out);
    out.flush();
    if (!out) throw std::runtime_error("error writing " + part);
  }
  std::error_code ec;
  std::filesystem::rename(part, path, ec);
  if (ec) throw std::runtime_error("cannot rename " + part + " to " + path + ": " + ec.message());
}

}  // namespace

void save_trace_csv(const std::string& path, const EpisodeResult& r) {
  save_through_part(path, [&](std::ostream& out) { write_trace_csv(out, r); });
}

void write_spikes_csv(std::ostream& out, const EpisodeResult& r) {
  out << "k,network,layer,neurons,T,t,neuron\n";
  for (const StepRecord& s : r.trace)
    for (const regions::NetworkSpikes& n : s.spikes) {
      const std::string head = std::to_string(s.k) + "," + n.network + "," + n.layer + "," +
                               std::to_string(n.neurons) + "," + std::to_string(n.T) + ",";
      for (const auto& sp : n.spikes) out << head << sp.t << "," << sp.neuron << "\n";
    }
}

void save_spikes_csv(const std::string& path, const EpisodeResult& r) {
  save_through_part(path, [&](std::ostream& out) { write_spikes_csv(out, r); });
}

}  // namespace neuroservo::evaluation
