#include "neuroservo/snn/model_file.hpp"

#include <zlib.h>

#include <chrono>
#include <cstring>
#include <ctime>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace neuroservo::snn {

using nlohmann::json;

namespace {
constexpr char kMagic[8] = {'N', 'S', 'N', 'N', 'M', 'O', 'D', 'L'};

template <class T>
void put(std::string& s, T v) {
  s.append(reinterpret_cast<const char*>(&v), sizeof v);
}

std::string now_utc() {
  const std::time_t t = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}
}  // namespace

void save_model(const std::string& path, const Network& net, const Provenance& prov) {
  const auto& d = net.description();
  json h;
  h["module"] = d.module;
  h["description"] = d.source;
  h["provenance"] = {{"preset", prov.preset.empty() ? d.preset : prov.preset},
                     {"seed", prov.seed},
                     {"dataset_hash", prov.dataset_hash},
                     {"epochs", prov.epochs},
                     {"created_utc", prov.created_utc.empty() ? now_utc() : prov.created_utc},
                     {"notes", prov.notes},
                     {"metrics", prov.metrics}};
  h["parameters"] = net.parameters().size();
  h["fixed"] = net.fixed_weights().size();
  h["scalar"] = "float32";
  const std::string header = h.dump();
  std::string buf(kMagic, 8);
  put<std::uint32_t>(buf, kModelFormatVersion);
  put<std::uint64_t>(buf, header.size());
  buf += header;
  buf.append(reinterpret_cast<const char*>(net.parameters().data()),
             sizeof(Scalar) * net.parameters().size());
  buf.append(reinterpret_cast<const char*>(net.fixed_weights().data()),
             sizeof(Scalar) * net.fixed_weights().size());
  const std::uint32_t crc =
      crc32(0L, reinterpret_cast<const Bytef*>(buf.data()), static_cast<uInt>(buf.size()));
  put(buf, crc);
  const std::string tmp = path + ".tmp";
  {
    std::ofstream f(tmp, std::ios::binary);
    if (!f) throw std::runtime_error("save_model: cannot write '" + tmp + "'");
    f.write(buf.data(), std::streamsize(buf.size()));
    if (!f) throw std::runtime_error("save_model: write failed for '" + tmp + "'");
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0)
    throw std::runtime_error("save_model: cannot rename '" + tmp + "' to '" + path + "'");
}

namespace {
template <class Fail>
Model read_model(const json& h, const std::string& buf, std::uint64_t hlen,
                 const std::string& expected_module, const Fail& fail);
}  // namespace

Model load_model(const std::string& path, const std::string& expected_module) {
  auto fail = [&](const std::string& m) -> std::runtime_error {
    return std::runtime_error("model file '" + path + "': " + m);
  };
  std::ifstream f(path, std::ios::binary);
  if (!f) throw fail("cannot open");
  std::stringstream ss;
  ss << f.rdbuf();
  const std::string buf = ss.str();
  if (buf.size() < 8 || std::memcmp(buf.data(), kMagic, 8) != 0)
    throw fail("not a NeuroServo SNN model file (bad magic)");
  if (buf.size() < 8 + 4 + 8 + 4) throw fail("truncated");
  std::uint32_t version;
  std::memcpy(&version, buf.data() + 8, 4);
  if (version != kModelFormatVersion)
    throw fail("format version " + std::to_string(version) + " is not supported (this build reads "
               "version " + std::to_string(kModelFormatVersion) + ")");
  std::uint32_t crc_file;
  std::memcpy(&crc_file, buf.data() + buf.size() - 4, 4);
  const std::uint32_t crc = crc32(0L, reinterpret_cast<const Bytef*>(buf.data()),
                                  static_cast<uInt>(buf.size() - 4));
  if (crc != crc_file) throw fail("checksum mismatch (file corrupted or truncated)");
  std::uint64_t hlen;
  std::memcpy(&hlen, buf.data() + 12, 8);
  if (hlen > buf.size() - 24) throw fail("truncated header");  // not 20 + hlen + 4: it wraps
  json h;
  try {
    h = json::parse(buf.substr(20, hlen));
  } catch (const json::exception& e) {
    throw fail(std::string("bad header: ") + e.what());
  }
  if (!h.is_object()) throw fail("bad header: not a JSON object");
  // A key of the wrong type (e.g. "parameters": "x") is a bad header, named as such.
  try {
    return read_model(h, buf, hlen, expected_module, fail);
  } catch (const json::exception& e) {
    throw fail(std::string("bad header: ") + e.what());
  }
}

namespace {
// What load_model reads from a checked file: the header `h` (a JSON object), the weights after it.
template <class Fail>
Model read_model(const json& h, const std::string& buf, std::uint64_t hlen,
                 const std::string& expected_module, const Fail& fail) {
  const std::string module = h.value("module", "");
  if (!expected_module.empty() && module != expected_module)
    throw fail("is for module '" + module + "', expected '" + expected_module + "'");
  NetworkDesc desc;
  try {
    desc = parse_description(h.at("description"));
  } catch (const std::exception& e) {
    throw fail(std::string("bad description: ") + e.what());
  }
  Network net(desc);
  const long np = h.value("parameters", -1L), nf = h.value("fixed", -1L);
  if (np != net.parameters().size() || nf != net.fixed_weights().size())
    throw fail("weight counts (" + std::to_string(np) + ", " + std::to_string(nf) +
               ") do not fit the description (" + std::to_string(net.parameters().size()) + ", " +
               std::to_string(net.fixed_weights().size()) + ")");
  const size_t need = 20 + hlen + sizeof(Scalar) * size_t(np + nf) + 4;
  if (buf.size() != need) throw fail("size does not match its header");
  Vector p(np), fx(nf);
  // An empty Eigen vector has no data pointer, and memcpy's must not be null even for 0 bytes
  // (UBSan, tests/fuzz: a network without fixed weights).
  if (np > 0) std::memcpy(p.data(), buf.data() + 20 + hlen, sizeof(Scalar) * np);
  if (nf > 0) std::memcpy(fx.data(), buf.data() + 20 + hlen + sizeof(Scalar) * np, sizeof(Scalar) * nf);
  net.set_parameters(p);
  net.set_fixed_weights(fx);
  Provenance prov;
  const json& pj = h.value("provenance", json::object());
  prov.preset = pj.value("preset", "");
  prov.seed = pj.value("seed", std::uint64_t(0));
  prov.dataset_hash = pj.value("dataset_hash", "");
  prov.epochs = pj.value("epochs", 0L);
  prov.created_utc = pj.value("created_utc", "");
  prov.notes = pj.value("notes", "");
  prov.metrics = pj.value("metrics", json::object());
  return Model{std::move(net), prov};
}
}  // namespace

}  // namespace neuroservo::snn
