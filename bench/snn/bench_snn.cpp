// NeuroServo SNN benchmarks. Modes:
//   bench_snn --export DIR   write each benchmark network (model file + layout JSON) and its data
//   bench_snn --stats        per-layer firing rate, synaptic operations, cost model (eqs. 5-6)
//   bench_snn [google-benchmark flags]   BM_Infer/<net> (batch 1, T = 50, one thread) and
//                             BM_Train/<net> (STBP minibatch of 32, Adam, two threads)
#include <benchmark/benchmark.h>

#include "neuroservo/snn/model_file.hpp"
#include "neuroservo/snn/network.hpp"
#include "neuroservo/snn/trainer.hpp"

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <map>
#include <random>

using namespace neuroservo::snn;

namespace {

const std::vector<std::string> kNets = {"cerebellum_compact", "cerebellum_paper",
                                        "pfc_predict_compact", "pfc_predict_paper"};
constexpr int kInferSamples = 32, kTrainSamples = 128, kBatch = 32;

/// Inputs of the kind each module sees: the cerebellum intruding states (r < s_T, so the gate is
/// open), the predictor short smooth trajectories. Targets are random values in the output ranges.
Dataset make_data(const Network& net, int count, unsigned seed) {
  const auto& d = net.description();
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  Dataset data;
  for (int i = 0; i < count; ++i) {
    std::vector<double> v;
    if (d.module == "cerebellum") {
      v = {50 + 340 * u(rng), -3.1 + 6.2 * u(rng), 0.1 + 3.0 * u(rng), 400};
      for (int a = 0; a < 3; ++a) v.push_back(-300 + 600 * u(rng));
    } else {
      const double c = 400 + 300 * u(rng), A = 50 + 150 * u(rng), w = 0.2 + 0.3 * u(rng),
                   p = 6.28 * u(rng), th = -3 + 6 * u(rng), ph = 0.2 + 2.7 * u(rng);
      for (int k = 0; k < 5; ++k) {
        v.push_back(c + A * std::sin(w * k + p));
        v.push_back(th + 0.02 * k);
        v.push_back(ph - 0.01 * k);
      }
    }
    data.inputs.push_back(net.encode_input(v));
    Vector t(long(d.output_coding.size()));
    for (size_t j = 0; j < d.output_coding.size(); ++j)
      t[j] = Scalar(d.output_coding[j].lo + (d.output_coding[j].hi - d.output_coding[j].lo) * u(rng));
    data.targets.push_back(t);
  }
  return data;
}

struct Bench {
  Network net;
  Dataset infer, train;
};

Bench& get(const std::string& name) {
  static std::map<std::string, std::unique_ptr<Bench>> cache;
  auto& b = cache[name];
  if (!b) {
    Network net(load_description(presets_dir() + "/" + name + ".yaml"));
    Dataset infer = make_data(net, kInferSamples, 1), train = make_data(net, kTrainSamples, 2);
    b.reset(new Bench{std::move(net), std::move(infer), std::move(train)});
  }
  return *b;
}

void BM_Infer(benchmark::State& state, std::string name) {
  Bench& b = get(name);
  InferenceSession s(b.net);
  size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(s.run(b.infer.inputs[i]).data());
    i = (i + 1) % b.infer.size();
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["threads"] = 1;
}

void BM_Train(benchmark::State& state, std::string name) {
  Bench& b = get(name);
  Network net = b.net;
  TrainOptions o;
  o.batch_size = kBatch;
  o.threads = 2;
  o.chunks = 2;
  Trainer tr(net, o);
  size_t start = 0;
  for (auto _ : state) {
    std::vector<size_t> idx;
    for (int k = 0; k < kBatch; ++k) idx.push_back((start + k) % b.train.size());
    benchmark::DoNotOptimize(tr.train_batch(b.train, idx));
    start = (start + kBatch) % b.train.size();
  }
  state.SetItemsProcessed(state.iterations() * kBatch);
  state.counters["threads"] = 2;
}

void write_file(const std::string& path, const void* p, size_t n) {
  std::ofstream f(path, std::ios::binary);
  f.write(static_cast<const char*>(p), std::streamsize(n));
  if (!f) throw std::runtime_error("cannot write " + path);
}

int do_export(const std::string& dir) {
  for (const auto& name : kNets) {
    Bench& b = get(name);
    const Network& net = b.net;
    Provenance prov;
    prov.preset = net.description().preset;
    prov.dataset_hash = dataset_hash(b.train);
    prov.notes = "untrained: initial weights (benchmark)";
    save_model(dir + "/" + name + ".nsnn", net, prov);
    nlohmann::json lay;
    lay["name"] = name;
    lay["T"] = net.steps();
    lay["batch"] = kBatch;
    lay["output"] = net.description().index_of(net.description().output);
    for (size_t k = 0; k < net.nodes().size(); ++k) {
      const auto& n = net.nodes()[k];
      nlohmann::json nj = {{"name", net.description().layers[k].name},
                           {"type", to_string(n.type)},
                           {"n", n.n},
                           {"k_r", n.lif.k_r},
                           {"v_th", n.lif.v_th},
                           {"surrogate_width", n.lif.surrogate.width},
                           {"bias_offset", n.bias_offset},
                           {"rec_offset", n.rec_offset}};
      for (const auto& c : n.conns)
        nj["conns"].push_back({{"src", c.src}, {"begin", c.begin}, {"end", c.end},
                               {"sign", c.sign == Sign::free ? 0 : c.sign == Sign::excitatory ? 1 : -1},
                               {"trainable", c.trainable}, {"offset", c.offset},
                               {"rows", c.rows}, {"cols", c.cols}});
      for (const auto& [g, s] : n.gated_by) nj["gated_by"].push_back({g, s});
      lay["nodes"].push_back(nj);
    }
    for (const auto& c : net.description().output_coding)
      lay["output_coding"].push_back({c.lo, c.hi, c.neurons});
    // Data: uint8 rasters [sample][neuron][t], float32 targets [sample][value].
    for (auto [set, tag] : {std::pair{&b.infer, "infer"}, std::pair{&b.train, "train"}}) {
      std::vector<std::uint8_t> r;
      std::vector<float> t;
      for (size_t i = 0; i < set->size(); ++i) {
        const Raster& x = set->inputs[i];
        for (long j = 0; j < x.rows(); ++j)
          for (long s = 0; s < x.cols(); ++s) r.push_back(x(j, s) != 0);
        for (long j = 0; j < set->targets[i].size(); ++j) t.push_back(set->targets[i][j]);
      }
      write_file(dir + "/" + name + "." + tag + ".u8", r.data(), r.size());
      write_file(dir + "/" + name + "." + tag + ".f32", t.data(), t.size() * 4);
      lay[std::string(tag) + "_count"] = set->size();
    }
    // Our output spike counts for the inference inputs: the peers check they compute the same.
    InferenceSession s(net);
    for (size_t i = 0; i < b.infer.size(); ++i) {
      const Vector c = s.run(b.infer.inputs[i]);
      lay["reference_counts"].push_back(std::vector<float>(c.data(), c.data() + c.size()));
    }
    lay["n_in"] = net.input_size();
    lay["n_targets"] = net.description().output_coding.size();
    std::ofstream(dir + "/" + name + ".layout.json") << lay.dump();
    std::printf("exported %s\n", name.c_str());
  }
  return 0;
}

int do_stats() {
  for (const auto& name : kNets) {
    Bench& b = get(name);
    InferenceSession s(b.net);
    std::vector<LayerStats> acc;
    for (size_t i = 0; i < b.infer.size(); ++i) {
      s.run(b.infer.inputs[i]);
      if (acc.empty()) acc = s.stats();
      else
        for (size_t k = 0; k < acc.size(); ++k) {
          acc[k].spikes += s.stats()[k].spikes;
          acc[k].synops += s.stats()[k].synops;
        }
    }
    const double n = double(b.infer.size());
    std::printf("%s (T = %d, mean over %zu inputs)\n", name.c_str(), b.net.steps(), b.infer.size());
    std::printf("  %-6s %-9s %7s %9s %14s %14s %8s\n", "layer", "type", "neurons", "rate",
                "synops", "cost eq.5-6", "ratio");
    for (const auto& l : acc) {
      const double rate = double(l.spikes) / n / (double(l.neurons) * b.net.steps());
      std::printf("  %-6s %-9s %7ld %8.1f%% %14.0f %14.0f %7.1f%%\n", l.name.c_str(),
                  l.type.c_str(), l.neurons, 100 * rate, double(l.synops) / n, l.cost_model,
                  l.cost_model > 0 ? 100 * double(l.synops) / n / l.cost_model : 0.0);
    }
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc >= 3 && std::strcmp(argv[1], "--export") == 0) return do_export(argv[2]);
  if (argc >= 2 && std::strcmp(argv[1], "--stats") == 0) return do_stats();
  for (const auto& n : kNets) {
    benchmark::RegisterBenchmark(("BM_Infer/" + n).c_str(), BM_Infer, n)
        ->Unit(benchmark::kMicrosecond)
        ->UseRealTime();
    benchmark::RegisterBenchmark(("BM_Train/" + n).c_str(), BM_Train, n)
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime();
  }
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
