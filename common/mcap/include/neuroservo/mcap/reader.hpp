#pragma once
/// @file reader.hpp
/// Reads an MCAP file, indexed or streaming:
///  - a closed file (Footer and trailing Magic present) with a summary is read through its summary:
///    schemas, channels, statistics and chunk indexes come from there (its CRC checked), and
///    messages are read chunk by chunk from the chunk indexes;
///  - any other file (not closed: the writer was killed, or the file was truncated; or a closed file
///    without a summary) is scanned record by record from the start, and a summary is built from
///    what was found. Reading stops at the last complete record; `closed()` is false and
///    `end_note()` says where and why the file ends.
/// Every chunk's CRC is checked when it is read, and a scan checks the Data End CRC. Corrupt or
/// foreign bytes throw FormatError naming the record and its offset.
#include <neuroservo/mcap/mcap.hpp>

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

namespace neuroservo::mcap {

/// What a file holds, from its summary section or from a scan.
struct Summary {
  std::string profile;  ///< Header
  std::string library;  ///< Header
  std::map<std::uint16_t, Schema> schemas;
  std::map<std::uint16_t, Channel> channels;
  Statistics statistics;
  std::vector<ChunkIndex> chunk_indexes;  ///< in file order
};

/// Which messages read() hands out. Empty `topics`: all.
struct ReadFilter {
  std::set<std::string> topics;
  std::optional<std::uint64_t> start_time;  ///< log_time >= start_time
  std::optional<std::uint64_t> end_time;    ///< log_time <= end_time
};

class Reader {
 public:
  /// Opens `path` and reads its summary (or scans it). Throws std::runtime_error when the file
  /// cannot be opened, FormatError when it is not MCAP or is corrupt.
  explicit Reader(const std::string& path);
  ~Reader();
  Reader(const Reader&) = delete;
  Reader& operator=(const Reader&) = delete;

  const std::string& path() const;
  std::uint64_t file_size() const;
  /// True when the file ends with a Footer and the trailing Magic.
  bool closed() const;
  /// For a file that is not closed: where it ends and why (e.g. "the file ends at offset 1234
  /// inside a Chunk record at offset 1000 (declared 5000 bytes)"); empty for a closed file.
  const std::string& end_note() const;
  /// True when the summary came from the file's summary section (not from a scan).
  bool indexed() const;
  const Summary& summary() const;

  using Callback = std::function<void(const Channel&, const MessageView&)>;
  /// Hands out the messages that pass `filter`, chunk by chunk in file order, in log_time order
  /// within a chunk. Throws FormatError on a corrupt chunk (CRC mismatch, bad compression).
  void read(const ReadFilter& filter, const Callback& on_message) const;
  void read(const Callback& on_message) const { read(ReadFilter{}, on_message); }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace neuroservo::mcap
