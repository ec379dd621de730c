// Render cost of the simulated rig's frames (render.hpp): both cameras of one step, at full
// resolution and binned by 4, with the default scene (two 6 mm cylinders, noise, defocus).
#include <benchmark/benchmark.h>

#include "neuroservo/sim/render.hpp"

using namespace neuroservo::sim;

namespace {

RigConfig scene(double downscale, bool noise, bool defocus, int supersample = 0) {
  RigConfig cfg;
  if (supersample > 0) cfg.render.supersample = supersample;
  for (auto& c : cfg.cameras) {
    c.downscale = downscale;
    if (!defocus) c.depth_of_field_um = std::numeric_limits<double>::infinity();
  }
  if (!noise) cfg.render.noise_sigma_dn = 0.0;
  // A tilted pose: the bodies recede from the cameras, so the blur varies along them.
  cfg.objects[0].initial.pitch_rad = 0.2;
  cfg.objects[1].initial.pitch_rad = -0.15;
  return cfg;
}

void two_frames(benchmark::State& state, double downscale, bool noise, bool defocus,
                int supersample = 0) {
  const RigConfig cfg = scene(downscale, noise, defocus, supersample);
  Rig rig(cfg);
  Renderer r(cfg.render);
  std::uint64_t seed = 0;
  for (int c = 0; c < 2; ++c) benchmark::DoNotOptimize(r.render(rig, c, seed));  // warm caches
  cv::Mat a, b;
  for (auto _ : state) {
    ++seed;
    r.render(rig, 0, seed, a);
    r.render(rig, 1, seed, b);
    benchmark::DoNotOptimize(a.data);
    benchmark::DoNotOptimize(b.data);
  }
  state.counters["frames_per_s"] =
      benchmark::Counter(2.0 * state.iterations(), benchmark::Counter::kIsRate);
}

void BM_TwoFramesFull(benchmark::State& s) { two_frames(s, 1.0, true, true); }
void BM_TwoFramesFullNoNoise(benchmark::State& s) { two_frames(s, 1.0, false, true); }
void BM_TwoFramesFullSharpNoNoise(benchmark::State& s) { two_frames(s, 1.0, false, false); }
void BM_TwoFramesDownscale4(benchmark::State& s) { two_frames(s, 4.0, true, true); }
void BM_TwoFramesFullSupersample(benchmark::State& s) {
  two_frames(s, 1.0, true, true, int(s.range(0)));
}

void BM_RigStepAndTruth(benchmark::State& state) {
  Rig rig;
  Drive u = Drive::Constant(1.0);
  for (auto _ : state) {
    rig.step(u, 1e-3);
    benchmark::DoNotOptimize(rig.truth());
  }
}

}  // namespace

BENCHMARK(BM_TwoFramesFull)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_TwoFramesFullNoNoise)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_TwoFramesFullSharpNoNoise)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_TwoFramesDownscale4)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_TwoFramesFullSupersample)->Arg(4)->Arg(8)->Arg(16)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_RigStepAndTruth)->Unit(benchmark::kMicrosecond);
BENCHMARK_MAIN();
