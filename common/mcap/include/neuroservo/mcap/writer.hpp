#pragma once
/// @file writer.hpp
/// Writes an indexed, chunked MCAP file: Magic, Header, Schema/Channel records as they are added,
/// Chunks each followed by one Message Index per channel, Data End, then the summary (Schemas,
/// Channels, Statistics, Chunk Indexes, grouped by opcode), Summary Offsets, Footer, Magic.
///
/// Durability: a chunk and its message indexes go to the file in one write as soon as the chunk is
/// full (or flush() is called), so a process killed at any point leaves a file whose complete
/// chunks all read (it has no footer, and readers say it was not closed). Any write error (a full
/// disk, an I/O error) throws std::runtime_error naming the file and the system's reason, and the
/// writer never writes a footer afterwards: a failed recording can not look complete.
#include <neuroservo/mcap/mcap.hpp>

#include <cstdint>
#include <memory>
#include <string>

namespace neuroservo::mcap {

struct WriterOptions {
  std::string profile;                     ///< Header profile ("" = none claimed)
  std::string library = "neuroservo-mcap";  ///< Header library
  Compression compression = Compression::zstd;
  /// A chunk is written once its uncompressed records reach this many bytes (a message larger
  /// than this is a chunk of its own). Must be > 0.
  std::uint64_t chunk_size = 1u << 20;
  int zstd_level = 1;  ///< fast: a recorder must keep up with full-resolution frames
};

class Writer {
 public:
  /// Creates (truncates) `path` and writes Magic and Header. Throws std::runtime_error naming the
  /// path and the reason when it cannot be created, std::invalid_argument for bad options.
  Writer(const std::string& path, WriterOptions options = {});
  /// Closes the file when close() was not called and no error happened (errors are swallowed
  /// here: call close() to see them).
  ~Writer();
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;

  /// Adds a schema; returns its id (1, 2, ...). The same (name, encoding, data) returns the same id.
  std::uint16_t add_schema(const std::string& name, const std::string& encoding,
                           const std::string& data);
  /// Adds a channel on `schema_id` (0 or an id from add_schema); returns its id (0, 1, ...).
  std::uint16_t add_channel(std::uint16_t schema_id, const std::string& topic,
                            const std::string& message_encoding,
                            const std::map<std::string, std::string>& metadata = {});
  /// Appends one message to the current chunk (writing the chunk when it is full).
  void write(std::uint16_t channel_id, std::uint32_t sequence, std::uint64_t log_time,
             std::uint64_t publish_time, const void* data, std::size_t size);
  /// Writes the current chunk now (nothing when it is empty), so it survives a kill.
  void flush();
  /// Writes the last chunk, Data End, the summary and the Footer, and closes the file. Throws on a
  /// write error (the file then has no footer). Idempotent.
  void close();

  const std::string& path() const;
  /// Bytes written to the file so far.
  std::uint64_t bytes_written() const;
  /// Messages written so far (chunks in memory included).
  std::uint64_t message_count() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace neuroservo::mcap
