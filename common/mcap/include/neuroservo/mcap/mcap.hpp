#pragma once
/// @file mcap.hpp
/// MCAP recordings (mcap.dev specification, major version 0): the records NeuroServo writes and
/// reads, and the errors a reader reports. The writer and reader are ours because no MCAP library
/// is packaged in Debian 12 (nor a C++ one on any registry the project builds from); the format is
/// small, and only what `neuroservo record`, `replay` and `info` need is implemented: chunked files
/// with zstd, lz4 (frame format) or no compression, message indexes, a summary with schemas,
/// channels, statistics, chunk indexes and summary offsets, and CRC-32 (zlib's) everywhere the
/// format has one. Attachments and metadata records are neither written nor returned (a reader
/// skips them, as it skips every record it does not know).
#include <cstddef>
#include <cstdint>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

namespace neuroservo::mcap {

/// Chunk compression. `lz4` is the LZ4 *frame* format, as the specification requires.
enum class Compression { none, zstd, lz4 };

/// "none" | "zstd" | "lz4" (the Chunk record writes "" for none).
std::string to_string(Compression c);
/// Parses "none" | "zstd" | "lz4"; throws std::invalid_argument naming the allowed values.
Compression parse_compression(const std::string& name);

/// Schema record: how a channel's messages are described (`omgidl`: an IDL text).
struct Schema {
  std::uint16_t id = 0;  ///< unique in the file, never 0
  std::string name;      ///< scoped type name, e.g. neuroservo::msg::dds_::Command_
  std::string encoding;  ///< e.g. "omgidl"
  std::string data;      ///< the schema text (bytes)
  bool operator==(const Schema&) const = default;
};

/// Channel record: one topic, its message encoding and metadata (e.g. the QoS profile).
struct Channel {
  std::uint16_t id = 0;
  std::uint16_t schema_id = 0;  ///< 0: no schema
  std::string topic;
  std::string message_encoding;  ///< e.g. "cdr"
  std::map<std::string, std::string> metadata;
  bool operator==(const Channel&) const = default;
};

/// One message as a reader hands it out; `data` points into the reader's buffer and is valid only
/// during the callback that receives it.
struct MessageView {
  std::uint16_t channel_id = 0;
  std::uint32_t sequence = 0;
  std::uint64_t log_time = 0;      ///< ns; for a recording: receive time
  std::uint64_t publish_time = 0;  ///< ns; for a recording: the writer's source timestamp
  const std::byte* data = nullptr;
  std::size_t size = 0;
};

/// Statistics record.
struct Statistics {
  std::uint64_t message_count = 0;
  std::uint16_t schema_count = 0;
  std::uint32_t channel_count = 0;
  std::uint32_t attachment_count = 0;
  std::uint32_t metadata_count = 0;
  std::uint32_t chunk_count = 0;
  std::uint64_t message_start_time = 0;
  std::uint64_t message_end_time = 0;
  std::map<std::uint16_t, std::uint64_t> channel_message_counts;
};

/// Chunk Index record: where a chunk and its message indexes are.
struct ChunkIndex {
  std::uint64_t message_start_time = 0;
  std::uint64_t message_end_time = 0;
  std::uint64_t chunk_start_offset = 0;
  std::uint64_t chunk_length = 0;  ///< the whole Chunk record, opcode and length included
  std::map<std::uint16_t, std::uint64_t> message_index_offsets;
  std::uint64_t message_index_length = 0;
  std::string compression;  ///< as in the Chunk record: "", "zstd", "lz4"
  std::uint64_t compressed_size = 0;
  std::uint64_t uncompressed_size = 0;
};

/// A file that is not MCAP, or whose bytes contradict the format (a bad length, a CRC mismatch, a
/// chunk that does not decompress). The message names the record and its byte offset.
class FormatError : public std::runtime_error {
 public:
  FormatError(const std::string& record, std::uint64_t offset, const std::string& what);
  const std::string& record() const { return record_; }
  std::uint64_t offset() const { return offset_; }

 private:
  std::string record_;
  std::uint64_t offset_;
};

}  // namespace neuroservo::mcap
