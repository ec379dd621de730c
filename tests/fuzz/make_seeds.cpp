/// Writes the binary seed inputs of tests/fuzz/corpus into OUT (`fuzz_make_seeds OUT`): a tiny
/// model file (its trailing CRC cut off: fuzz_model appends it) and tiny MCAP files (each
/// compression, closed and cut short). Run by hand; the files it wrote are committed.
#include <fastdds/rtps/common/SerializedPayload.h>

#include <neuroservo/mcap/writer.hpp>
#include <neuroservo/msgs/msgs.hpp>
#include <neuroservo/snn/description.hpp>
#include <neuroservo/snn/model_file.hpp>
#include <neuroservo/snn/network.hpp>

#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>

namespace fs = std::filesystem;
using namespace neuroservo;

namespace {
std::string read_all(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(f), {}};
}
void write_all(const fs::path& p, const std::string& s) {
  std::ofstream f(p, std::ios::binary);
  f.write(s.data(), static_cast<std::streamsize>(s.size()));
}

// CDR seed of message type number `index` (fuzz_cdr's order): the index byte, then the payload
// of a sample as a writer serializes it.
template <class T>
void cdr_seed(const fs::path& dir, int index, const char* name, T sample) {
  typename dds::TypeSupport<T>::type type;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(type.getSerializedSizeProvider(&sample)());
  type.serialize(&sample, &payload);
  std::string bytes(1, static_cast<char>(index));
  bytes.append(reinterpret_cast<const char*>(payload.data), payload.length);
  write_all(dir / (std::to_string(index) + "_" + name), bytes);
}

// The smallest network the format holds: 2 coded inputs, one dense layer of 2, 1 coded output.
constexpr const char* kTinyNet = R"(
name: tiny
module: cerebellum
preset: custom
T: 2
seed: 1
input:
  size: 4
  coding:
    - {name: a, lo: 0, hi: 1, neurons: 2}
    - {name: b, lo: -1, hi: 1, neurons: 2}
layers:
  - {name: h, type: dense, size: 2, from: input}
output:
  layer: h
  coding:
    - {name: y, lo: 0, hi: 1, neurons: 2}
)";
}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: fuzz_make_seeds OUT\n";
    return 2;
  }
  const fs::path out = argv[1];
  fs::create_directories(out / "model");
  fs::create_directories(out / "mcap");

  const auto desc = snn::parse_description(snn::yaml_to_json(kTinyNet), "tiny");
  snn::Network net(desc);
  snn::Provenance prov;
  prov.preset = "custom";
  prov.created_utc = "2026-01-01T00:00:00Z";
  const fs::path model = out / "model.tmp";
  snn::save_model(model.string(), net, prov);
  std::string bytes = read_all(model);
  fs::remove(model);
  write_all(out / "model" / "tiny", bytes.substr(0, bytes.size() - 4));

  for (const auto c : {mcap::Compression::none, mcap::Compression::zstd, mcap::Compression::lz4}) {
    const fs::path p = out / "mcap" / ("tiny_" + mcap::to_string(c));
    {
      mcap::WriterOptions o;
      o.profile = "ros2";
      o.compression = c;
      o.chunk_size = 64;  // two chunks
      mcap::Writer w(p.string(), o);
      const auto schema = w.add_schema("neuroservo_msgs/msg/Header", "omgidl", "struct Header { long k; };");
      const auto ch = w.add_channel(schema, "/rig/state", "cdr", {{"k", "v"}});
      const auto raw = w.add_channel(0, "/raw", "cdr");
      const char msg[] = "\x00\x01\x00\x00\x2a\x00\x00\x00";
      for (std::uint32_t i = 0; i < 4; ++i)
        w.write(i % 2 ? raw : ch, i, 1000 + i, 900 + i, msg, sizeof msg - 1);
      w.close();
    }
    if (c == mcap::Compression::zstd) {  // a recording whose writer was killed: no summary
      const std::string s = read_all(p);
      write_all(out / "mcap" / "tiny_cut", s.substr(0, s.size() * 2 / 3));
    }
  }
  const fs::path cdr = out / "cdr";
  fs::create_directories(cdr);
  namespace m = neuroservo::msg;
  m::CameraPair pair;
  pair.header(m::make_header(7, "rig"));
  pair.camera1().width(4);
  pair.camera1().height(2);
  pair.camera1().data(std::vector<std::uint8_t>(8, 200));
  cdr_seed(cdr, 0, "CameraPair", pair);
  cdr_seed(cdr, 1, "RigTruth", m::RigTruth{});
  cdr_seed(cdr, 2, "ObjectState", m::ObjectState{});
  cdr_seed(cdr, 3, "Distance", m::Distance{});
  m::MemberPrediction member;
  member.s({1.0, 2.0, 3.0});
  cdr_seed(cdr, 4, "MemberPrediction", member);
  m::PredictionSummary summary;
  summary.mean({1.0, 2.0, 3.0});
  summary.sigma({0.5});
  cdr_seed(cdr, 5, "PredictionSummary", summary);
  cdr_seed(cdr, 6, "Goal", m::Goal{});
  cdr_seed(cdr, 7, "Torque", m::Torque{});
  cdr_seed(cdr, 8, "Command", m::Command{});
  m::Health health;
  health.message("ok");
  cdr_seed(cdr, 9, "Health", health);
  m::Shadow shadow;
  shadow.region("cerebellum");
  shadow.features().resize(2);
  shadow.features()[0].name("tau_tilde_x");
  shadow.features()[1].difference(0.5);
  cdr_seed(cdr, 10, "Shadow", shadow);

  std::cout << "seeds written to " << out << "\n";
  return 0;
}
