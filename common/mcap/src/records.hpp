#pragma once
// Record layout shared by writer.cpp and reader.cpp: opcodes, little-endian encoding, a bounds-
// checked decoder whose errors name the record and offset, CRC-32 and chunk (de)compression.
#include <neuroservo/mcap/mcap.hpp>

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace neuroservo::mcap::detail {

inline constexpr std::uint8_t kMagic[8] = {0x89, 'M', 'C', 'A', 'P', 0x30, '\r', '\n'};
inline constexpr std::size_t kRecordPrefix = 9;  // opcode u8 + length u64
inline constexpr std::size_t kFooterRecord = kRecordPrefix + 8 + 8 + 4;

enum Op : std::uint8_t {
  kHeader = 0x01,
  kFooter = 0x02,
  kSchema = 0x03,
  kChannel = 0x04,
  kMessage = 0x05,
  kChunk = 0x06,
  kMessageIndex = 0x07,
  kChunkIndex = 0x08,
  kAttachment = 0x09,
  kAttachmentIndex = 0x0A,
  kStatistics = 0x0B,
  kMetadata = 0x0C,
  kMetadataIndex = 0x0D,
  kSummaryOffset = 0x0E,
  kDataEnd = 0x0F,
};

/// "Chunk", "Message", ... or "record 0xNN" for an opcode the specification does not name.
std::string op_name(std::uint8_t op);

std::uint32_t crc32(std::uint32_t crc, const void* data, std::size_t size);

/// Little-endian encoder into a growing byte buffer.
class Encoder {
 public:
  explicit Encoder(std::vector<std::byte>& out) : out_(out) {}
  void u8(std::uint8_t v) { raw(&v, 1); }
  void u16(std::uint16_t v) { le(v, 2); }
  void u32(std::uint32_t v) { le(v, 4); }
  void u64(std::uint64_t v) { le(v, 8); }
  void raw(const void* p, std::size_t n) {
    const auto* b = static_cast<const std::byte*>(p);
    out_.insert(out_.end(), b, b + n);
  }
  void str(std::string_view s) {
    u32(static_cast<std::uint32_t>(s.size()));
    raw(s.data(), s.size());
  }
  /// Starts a record: opcode and a length placeholder; end_record() fills the length.
  std::size_t begin_record(std::uint8_t op) {
    u8(op);
    const std::size_t at = out_.size();
    u64(0);
    return at;
  }
  void end_record(std::size_t at) { patch_u64(at, out_.size() - at - 8); }
  std::size_t begin_u32_length() {
    const std::size_t at = out_.size();
    u32(0);
    return at;
  }
  void end_u32_length(std::size_t at) {
    const auto n = static_cast<std::uint32_t>(out_.size() - at - 4);
    for (int i = 0; i < 4; ++i) out_[at + i] = static_cast<std::byte>((n >> (8 * i)) & 0xFF);
  }
  void patch_u64(std::size_t at, std::uint64_t v) {
    for (int i = 0; i < 8; ++i) out_[at + i] = static_cast<std::byte>((v >> (8 * i)) & 0xFF);
  }
  std::size_t size() const { return out_.size(); }

 private:
  void le(std::uint64_t v, int n) {
    for (int i = 0; i < n; ++i) out_.push_back(static_cast<std::byte>((v >> (8 * i)) & 0xFF));
  }
  std::vector<std::byte>& out_;
};

inline std::uint64_t load_le(const std::byte* p, int n) {
  std::uint64_t v = 0;
  for (int i = n - 1; i >= 0; --i) v = (v << 8) | static_cast<std::uint8_t>(p[i]);
  return v;
}

/// Bounds-checked decoder of one record's content; errors name the record and its file offset.
class Decoder {
 public:
  Decoder(const std::byte* p, std::size_t n, std::string record, std::uint64_t offset)
      : p_(p), end_(p + n), record_(std::move(record)), offset_(offset) {}
  std::uint8_t u8() { return static_cast<std::uint8_t>(load(1, "u8")); }
  std::uint16_t u16() { return static_cast<std::uint16_t>(load(2, "u16")); }
  std::uint32_t u32() { return static_cast<std::uint32_t>(load(4, "u32")); }
  std::uint64_t u64() { return load(8, "u64"); }
  std::string str(const char* field) {
    const std::uint32_t n = u32();
    need(n, field);
    std::string s(reinterpret_cast<const char*>(p_), n);
    p_ += n;
    return s;
  }
  /// A u32-length-prefixed span (maps, arrays); returns a decoder over it.
  Decoder sub32(const char* field) {
    const std::uint32_t n = u32();
    need(n, field);
    Decoder d(p_, n, record_, offset_);
    d.prefix_ = prefix_;
    p_ += n;
    return d;
  }
  /// A u64-length-prefixed span of bytes.
  std::pair<const std::byte*, std::size_t> bytes64(const char* field) {
    const std::uint64_t n = u64();
    need(n, field);
    const std::byte* at = p_;
    p_ += n;
    return {at, static_cast<std::size_t>(n)};
  }
  /// The rest of the record.
  std::pair<const std::byte*, std::size_t> rest() {
    auto r = std::make_pair(p_, static_cast<std::size_t>(end_ - p_));
    p_ = end_;
    return r;
  }
  bool done() const { return p_ >= end_; }
  std::map<std::string, std::string> string_map(const char* field) {
    Decoder d = sub32(field);
    std::map<std::string, std::string> m;
    while (!d.done()) {
      std::string k = d.str(field);
      m[k] = d.str(field);
    }
    return m;
  }
  std::map<std::uint16_t, std::uint64_t> u16_u64_map(const char* field) {
    Decoder d = sub32(field);
    std::map<std::uint16_t, std::uint64_t> m;
    while (!d.done()) {
      const std::uint16_t k = d.u16();
      m[k] = d.u64();
    }
    return m;
  }
  [[noreturn]] void fail(const std::string& what) const {
    throw FormatError(record_, offset_, prefix_ + what);
  }
  /// Prepended to every error (a record inside a chunk: "its Message record at ...: ").
  void set_prefix(std::string prefix) { prefix_ = std::move(prefix); }

 private:
  void need(std::uint64_t n, const char* field) {
    if (n > static_cast<std::uint64_t>(end_ - p_)) {
      fail(std::string("field ") + field + " (" + std::to_string(n) +
           " bytes) runs past the end of the record");
    }
  }
  std::uint64_t load(int n, const char* type) {
    if (end_ - p_ < n) fail(std::string("a ") + type + " field runs past the end of the record");
    const std::uint64_t v = load_le(p_, n);
    p_ += n;
    return v;
  }
  const std::byte* p_;
  const std::byte* end_;
  std::string record_;
  std::uint64_t offset_;
  std::string prefix_;
};

/// Compresses `src` as a chunk's records ("" for none: a copy).
void compress(Compression c, int zstd_level, const std::byte* src, std::size_t n,
              std::vector<std::byte>& dst);
/// Decompresses a chunk's records into `dst` (exactly `uncompressed_size` bytes); throws
/// FormatError naming the chunk's offset when the data does not decompress to that size, or when
/// the compression is not one of "", "zstd", "lz4".
void decompress(const std::string& compression, const std::byte* src, std::size_t n,
                std::uint64_t uncompressed_size, std::vector<std::byte>& dst,
                std::uint64_t chunk_offset);

}  // namespace neuroservo::mcap::detail
