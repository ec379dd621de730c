// bench_geometry: certified Ceres distance labels per second beside FCL 0.7 distance queries on
// the same random finite pairs (µm), and the alternating-projection oracle. Items = pairs.
#include <benchmark/benchmark.h>

#include <vector>

#include "neuroservo/geometry/distance.hpp"
#include "random_pairs.hpp"
#ifdef NEUROSERVO_HAVE_FCL
#include "fcl_peer.hpp"
#endif

namespace ng = neuroservo::geometry;

namespace {

const std::vector<std::pair<ng::Cylinder, ng::Cylinder>>& pairs(bool finite) {
  static const auto f = ng::geomtest::random_pairs(10000, 101, true);
  static const auto s = ng::geomtest::random_pairs(10000, 102, false);
  return finite ? f : s;
}

// Certified labels (solve + certificate + any re-solve). Args: finite (1) or semi-infinite (0);
// first solve with ceres::TinySolver (0) or ceres::Problem (1). Each call owns its solver
// state (one Problem per call), so threads share nothing but the read-only pairs.
void BM_CeresCertified(benchmark::State& state) {
  const auto& ps = pairs(state.range(0) != 0);
  ng::DistanceOptions o;
  o.solver = state.range(1) == 0 ? ng::CeresSolver::tiny_solver : ng::CeresSolver::problem;
  std::size_t i = state.thread_index() * 997;
  double sum = 0.0;
  for (auto _ : state) {
    const auto& [a, b] = ps[i++ % ps.size()];
    sum += ng::shortest_distance(a, b, o).r();
  }
  benchmark::DoNotOptimize(sum);
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_CeresCertified)
    ->ArgNames({"finite", "problem"})
    ->ArgsProduct({{1, 0}, {0, 1}})
    ->Threads(1)
    ->Threads(2)
    ->UseRealTime();

void BM_AlternatingProjections(benchmark::State& state) {
  const auto& ps = pairs(true);
  std::size_t i = 0;
  double sum = 0.0;
  for (auto _ : state) {
    const auto& [a, b] = ps[i++ % ps.size()];
    sum += ng::alternating_projections(a, b, 1000000, 1e-3).r();
  }
  benchmark::DoNotOptimize(sum);
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_AlternatingProjections)->UseRealTime();

#ifdef NEUROSERVO_HAVE_FCL
void BM_FclDistance(benchmark::State& state) {
  const auto& ps = pairs(true);
  std::vector<std::pair<fcl::CollisionObjectd, fcl::CollisionObjectd>> objs;
  objs.reserve(ps.size());
  for (const auto& [a, b] : ps) objs.emplace_back(ng::geomtest::fcl_object(a), ng::geomtest::fcl_object(b));
  std::size_t i = 0;
  double sum = 0.0;
  fcl::DistanceRequestd req;
  req.enable_nearest_points = true;
  for (auto _ : state) {
    const auto& [oa, ob] = objs[i++ % objs.size()];
    fcl::DistanceResultd res;
    fcl::distance(&oa, &ob, req, res);
    sum += res.min_distance;
  }
  benchmark::DoNotOptimize(sum);
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_FclDistance)->UseRealTime();
#endif

}  // namespace

BENCHMARK_MAIN();
