#include "checkpoint_file.hpp"

#include <zlib.h>

#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace neuroservo::snn::detail {

namespace {

std::uint32_t crc_of(const char* data, std::size_t n) {
  return static_cast<std::uint32_t>(
      crc32(0L, reinterpret_cast<const Bytef*>(data), static_cast<uInt>(n)));
}

constexpr std::size_t kHeaderStart = 8 + 4 + 8;  // magic, version, header length

}  // namespace

void write_checkpoint_file(const std::string& path, const char (&magic)[8], std::uint32_t version,
                           const nlohmann::json& header, const std::string& payload,
                           const std::string& what) {
  const std::string h = header.dump();
  const std::uint64_t hl = h.size();
  std::string buf(magic, 8);
  buf.append(reinterpret_cast<const char*>(&version), 4);
  buf.append(reinterpret_cast<const char*>(&hl), 8);
  buf += h;
  buf += payload;
  const std::uint32_t crc = crc_of(buf.data(), buf.size());
  buf.append(reinterpret_cast<const char*>(&crc), 4);
  const std::string tmp = path + ".tmp";
  {
    std::ofstream f(tmp, std::ios::binary);
    f.write(buf.data(), std::streamsize(buf.size()));
    if (!f) throw std::runtime_error(what + " '" + tmp + "': write failed");
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0)
    throw std::runtime_error(what + ": cannot rename '" + tmp + "' to '" + path + "'");
}

CheckpointFile read_checkpoint_file(const std::string& path, const char (&magic)[8],
                                    std::uint32_t version, const std::string& what,
                                    const std::string& kind) {
  auto fail = [&](const std::string& m) { return std::runtime_error(what + " '" + path + "': " + m); };
  std::ifstream f(path, std::ios::binary);
  if (!f) throw fail("cannot open (nothing to resume)");
  std::stringstream ss;
  ss << f.rdbuf();
  CheckpointFile c;
  c.bytes = ss.str();
  const std::string& buf = c.bytes;
  if (buf.size() < kHeaderStart + 4 || std::memcmp(buf.data(), magic, 8) != 0)
    throw fail("not a NeuroServo " + kind);
  std::uint32_t crc_file, v;
  std::memcpy(&crc_file, buf.data() + buf.size() - 4, 4);
  if (crc_of(buf.data(), buf.size() - 4) != crc_file)
    throw fail("checksum mismatch (corrupted or truncated)");
  std::memcpy(&v, buf.data() + 8, 4);
  if (v != version) throw fail("unsupported version " + std::to_string(v));
  std::uint64_t hl;
  std::memcpy(&hl, buf.data() + 12, 8);
  if (kHeaderStart + hl + 4 > buf.size()) throw fail("truncated header");
  c.header = nlohmann::json::parse(buf.substr(kHeaderStart, hl));
  c.payload_offset = kHeaderStart + hl;
  c.payload_size = buf.size() - c.payload_offset - 4;
  return c;
}

}  // namespace neuroservo::snn::detail
