#include <neuroservo/mcap/writer.hpp>

#include "records.hpp"

#include <fcntl.h>
#include <sys/uio.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <climits>
#include <initializer_list>
#include <tuple>

namespace neuroservo::mcap {

using detail::Encoder;

struct Writer::Impl {
  std::string path;
  WriterOptions options;
  int fd = -1;
  bool closed = false;
  bool failed = false;
  std::uint64_t offset = 0;    // bytes in the file
  std::uint32_t data_crc = 0;  // CRC of every byte written before Data End
  std::vector<Schema> schemas;
  std::vector<Channel> channels;
  Statistics stats;
  std::vector<ChunkIndex> chunk_indexes;
  std::uint64_t messages_total = 0;

  // The open chunk: its uncompressed records and, per channel, (log_time, offset) of each message.
  std::vector<std::byte> records;
  std::map<std::uint16_t, std::vector<std::pair<std::uint64_t, std::uint64_t>>> index;
  std::uint64_t chunk_start = 0, chunk_end = 0;
  bool chunk_has_messages = false;
  std::vector<std::byte> scratch, compressed, indexes;

  ~Impl() {
    if (fd >= 0) ::close(fd);
  }

  void write_out(const std::vector<std::byte>& bytes, bool data_section) {
    write_out({{bytes.data(), bytes.size()}}, data_section);
  }
  /// Writes the pieces in order with as few system calls as the kernel allows (one, normally).
  void write_out(std::initializer_list<std::pair<const std::byte*, std::size_t>> pieces,
                 bool data_section) {
    if (failed) throw std::runtime_error("mcap: " + path + ": an earlier write failed");
    std::vector<iovec> iov;
    std::size_t total = 0;
    for (const auto& [p, n] : pieces) {
      if (n == 0) continue;
      iov.push_back({const_cast<std::byte*>(p), n});
      total += n;
      if (data_section) data_crc = detail::crc32(data_crc, p, n);
    }
    std::size_t first = 0;
    while (first < iov.size()) {
      const ssize_t n = ::writev(fd, iov.data() + first, static_cast<int>(std::min<std::size_t>(iov.size() - first, IOV_MAX)));
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) {
        failed = true;
        const int err = n < 0 ? errno : ENOSPC;
        throw std::runtime_error("mcap: cannot write " + path + ": " + std::strerror(err) +
                                 " (the file is left without a footer: not closed)");
      }
      // Skip what was written, possibly part of a piece.
      std::size_t done = static_cast<std::size_t>(n);
      while (first < iov.size() && done >= iov[first].iov_len) done -= iov[first++].iov_len;
      if (first < iov.size()) {
        iov[first].iov_base = static_cast<char*>(iov[first].iov_base) + done;
        iov[first].iov_len -= done;
      }
    }
    offset += total;
  }

  static void encode(Encoder& e, const Schema& s) {
    const auto at = e.begin_record(detail::kSchema);
    e.u16(s.id);
    e.str(s.name);
    e.str(s.encoding);
    e.str(s.data);
    e.end_record(at);
  }
  static void encode(Encoder& e, const Channel& c) {
    const auto at = e.begin_record(detail::kChannel);
    e.u16(c.id);
    e.u16(c.schema_id);
    e.str(c.topic);
    e.str(c.message_encoding);
    const auto m = e.begin_u32_length();
    for (const auto& [k, v] : c.metadata) {
      e.str(k);
      e.str(v);
    }
    e.end_u32_length(m);
    e.end_record(at);
  }

  void flush_chunk() {
    if (records.empty()) return;
    // Uncompressed chunks are written from the records themselves, not a copy.
    const bool raw = options.compression == Compression::none;
    if (!raw) {
      detail::compress(options.compression, options.zstd_level, records.data(), records.size(),
                       compressed);
    }
    const std::byte* body = raw ? records.data() : compressed.data();
    const std::size_t body_size = raw ? records.size() : compressed.size();
    const std::string compression = raw ? "" : to_string(options.compression);
    // The Chunk record's fields up to its records, then the records, then the message indexes.
    scratch.clear();
    Encoder e(scratch);
    e.u8(detail::kChunk);
    const std::size_t len_at = scratch.size();
    e.u64(0);
    e.u64(chunk_has_messages ? chunk_start : 0);
    e.u64(chunk_has_messages ? chunk_end : 0);
    e.u64(records.size());
    e.u32(detail::crc32(0, records.data(), records.size()));
    e.str(compression);
    e.u64(body_size);
    e.patch_u64(len_at, scratch.size() - detail::kRecordPrefix + body_size);
    const std::uint64_t chunk_length = scratch.size() + body_size;
    ChunkIndex ci;
    ci.message_start_time = chunk_has_messages ? chunk_start : 0;
    ci.message_end_time = chunk_has_messages ? chunk_end : 0;
    ci.chunk_start_offset = offset;
    ci.chunk_length = chunk_length;
    ci.compression = compression;
    ci.compressed_size = body_size;
    ci.uncompressed_size = records.size();
    indexes.clear();
    Encoder ie(indexes);
    for (auto& [channel, entries] : index) {
      std::stable_sort(entries.begin(), entries.end(),
                       [](const auto& a, const auto& b) { return a.first < b.first; });
      ci.message_index_offsets[channel] = offset + chunk_length + indexes.size();
      const auto mi = ie.begin_record(detail::kMessageIndex);
      ie.u16(channel);
      const auto arr = ie.begin_u32_length();
      for (const auto& [t, o] : entries) {
        ie.u64(t);
        ie.u64(o);
      }
      ie.end_u32_length(arr);
      ie.end_record(mi);
    }
    ci.message_index_length = indexes.size();
    // One write for the chunk and its indexes: a kill leaves whole chunks or a torn last record.
    write_out({{scratch.data(), scratch.size()}, {body, body_size}, {indexes.data(), indexes.size()}},
              true);
    chunk_indexes.push_back(std::move(ci));
    ++stats.chunk_count;
    records.clear();
    index.clear();
    chunk_has_messages = false;
  }

  void finish() {
    flush_chunk();
    scratch.clear();
    Encoder e(scratch);
    const auto de = e.begin_record(detail::kDataEnd);
    e.u32(data_crc);
    e.end_record(de);
    write_out(scratch, false);

    // Summary, grouped by opcode, then one Summary Offset per group.
    const std::uint64_t summary_start = offset;
    scratch.clear();
    std::vector<std::tuple<std::uint8_t, std::uint64_t, std::uint64_t>> groups;
    auto group = [&](std::uint8_t op, auto&& body) {
      const std::size_t begin = scratch.size();
      body();
      if (scratch.size() > begin) groups.emplace_back(op, summary_start + begin, scratch.size() - begin);
    };
    group(detail::kSchema, [&] {
      for (const auto& s : schemas) encode(e, s);
    });
    group(detail::kChannel, [&] {
      for (const auto& c : channels) encode(e, c);
    });
    group(detail::kStatistics, [&] {
      const auto at = e.begin_record(detail::kStatistics);
      e.u64(stats.message_count);
      e.u16(static_cast<std::uint16_t>(schemas.size()));
      e.u32(static_cast<std::uint32_t>(channels.size()));
      e.u32(0);
      e.u32(0);
      e.u32(stats.chunk_count);
      e.u64(stats.message_count ? stats.message_start_time : 0);
      e.u64(stats.message_count ? stats.message_end_time : 0);
      const auto m = e.begin_u32_length();
      for (const auto& [c, n] : stats.channel_message_counts) {
        e.u16(c);
        e.u64(n);
      }
      e.end_u32_length(m);
      e.end_record(at);
    });
    group(detail::kChunkIndex, [&] {
      for (const auto& ci : chunk_indexes) {
        const auto at = e.begin_record(detail::kChunkIndex);
        e.u64(ci.message_start_time);
        e.u64(ci.message_end_time);
        e.u64(ci.chunk_start_offset);
        e.u64(ci.chunk_length);
        const auto m = e.begin_u32_length();
        for (const auto& [c, o] : ci.message_index_offsets) {
          e.u16(c);
          e.u64(o);
        }
        e.end_u32_length(m);
        e.u64(ci.message_index_length);
        e.str(ci.compression);
        e.u64(ci.compressed_size);
        e.u64(ci.uncompressed_size);
        e.end_record(at);
      }
    });
    const std::uint64_t summary_offset_start = summary_start + scratch.size();
    for (const auto& [op, start, length] : groups) {
      const auto at = e.begin_record(detail::kSummaryOffset);
      e.u8(op);
      e.u64(start);
      e.u64(length);
      e.end_record(at);
    }
    // Footer; its CRC covers the summary sections and the footer up to summary_offset_start.
    e.u8(detail::kFooter);
    e.u64(8 + 8 + 4);
    e.u64(summary_start);
    e.u64(summary_offset_start);
    e.u32(detail::crc32(0, scratch.data(), scratch.size()));
    e.raw(detail::kMagic, sizeof detail::kMagic);
    write_out(scratch, false);
    if (::fsync(fd) != 0 && errno != EINVAL) {
      failed = true;
      throw std::runtime_error("mcap: cannot write " + path + ": " + std::strerror(errno));
    }
  }
};

Writer::Writer(const std::string& path, WriterOptions options) : impl_(std::make_unique<Impl>()) {
  if (options.chunk_size == 0) throw std::invalid_argument("chunk_size: must be > 0 bytes");
  if (options.zstd_level < 1 || options.zstd_level > 19) {
    throw std::invalid_argument("zstd_level: must be in [1, 19]");
  }
  impl_->path = path;
  impl_->options = std::move(options);
  impl_->fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (impl_->fd < 0) {
    throw std::runtime_error("mcap: cannot create " + path + ": " + std::strerror(errno));
  }
  std::vector<std::byte> head;
  Encoder e(head);
  e.raw(detail::kMagic, sizeof detail::kMagic);
  const auto at = e.begin_record(detail::kHeader);
  e.str(impl_->options.profile);
  e.str(impl_->options.library);
  e.end_record(at);
  impl_->write_out(head, true);
}

Writer::~Writer() {
  if (!impl_->closed && !impl_->failed) {
    try {
      close();
    } catch (...) {
    }
  }
}

std::uint16_t Writer::add_schema(const std::string& name, const std::string& encoding,
                                 const std::string& data) {
  for (const auto& s : impl_->schemas) {
    if (s.name == name && s.encoding == encoding && s.data == data) return s.id;
  }
  if (impl_->schemas.size() >= 0xFFFE) throw std::length_error("mcap: too many schemas");
  Schema s{static_cast<std::uint16_t>(impl_->schemas.size() + 1), name, encoding, data};
  // Schema and Channel records go to the data section at once, before any chunk that uses them.
  std::vector<std::byte> out;
  Encoder e(out);
  Impl::encode(e, s);
  impl_->write_out(out, true);
  impl_->schemas.push_back(std::move(s));
  return impl_->schemas.back().id;
}

std::uint16_t Writer::add_channel(std::uint16_t schema_id, const std::string& topic,
                                  const std::string& message_encoding,
                                  const std::map<std::string, std::string>& metadata) {
  if (schema_id > impl_->schemas.size()) {
    throw std::invalid_argument("mcap: channel " + topic + ": schema id " +
                                std::to_string(schema_id) + " was not added");
  }
  if (impl_->channels.size() >= 0xFFFF) throw std::length_error("mcap: too many channels");
  Channel c{static_cast<std::uint16_t>(impl_->channels.size()), schema_id, topic, message_encoding,
            metadata};
  std::vector<std::byte> out;
  Encoder e(out);
  Impl::encode(e, c);
  impl_->write_out(out, true);
  impl_->stats.channel_message_counts[c.id] = 0;
  impl_->channels.push_back(std::move(c));
  return impl_->channels.back().id;
}

void Writer::write(std::uint16_t channel_id, std::uint32_t sequence, std::uint64_t log_time,
                   std::uint64_t publish_time, const void* data, std::size_t size) {
  auto& d = *impl_;
  if (d.closed) throw std::logic_error("mcap: " + d.path + " is closed");
  if (channel_id >= d.channels.size()) {
    throw std::invalid_argument("mcap: channel id " + std::to_string(channel_id) + " was not added");
  }
  if (d.failed) throw std::runtime_error("mcap: " + d.path + ": an earlier write failed");
  Encoder e(d.records);
  const std::uint64_t at_record = d.records.size();
  e.u8(detail::kMessage);
  e.u64(2 + 4 + 8 + 8 + size);
  e.u16(channel_id);
  e.u32(sequence);
  e.u64(log_time);
  e.u64(publish_time);
  e.raw(data, size);
  d.index[channel_id].emplace_back(log_time, at_record);
  if (!d.chunk_has_messages) {
    d.chunk_start = d.chunk_end = log_time;
    d.chunk_has_messages = true;
  } else {
    d.chunk_start = std::min(d.chunk_start, log_time);
    d.chunk_end = std::max(d.chunk_end, log_time);
  }
  if (d.stats.message_count == 0) {
    d.stats.message_start_time = d.stats.message_end_time = log_time;
  } else {
    d.stats.message_start_time = std::min(d.stats.message_start_time, log_time);
    d.stats.message_end_time = std::max(d.stats.message_end_time, log_time);
  }
  ++d.stats.message_count;
  ++d.stats.channel_message_counts[channel_id];
  if (d.records.size() >= d.options.chunk_size) d.flush_chunk();
}

void Writer::flush() {
  if (impl_->closed) return;
  impl_->flush_chunk();
}

void Writer::close() {
  if (impl_->closed) return;
  if (impl_->failed) {
    impl_->closed = true;
    throw std::runtime_error("mcap: " + impl_->path +
                             ": not closed (an earlier write failed; the file has no footer)");
  }
  impl_->closed = true;
  impl_->finish();
  if (::close(impl_->fd) != 0) {
    impl_->fd = -1;
    impl_->failed = true;
    throw std::runtime_error("mcap: cannot close " + impl_->path + ": " + std::strerror(errno));
  }
  impl_->fd = -1;
}

const std::string& Writer::path() const { return impl_->path; }
std::uint64_t Writer::bytes_written() const { return impl_->offset; }
std::uint64_t Writer::message_count() const { return impl_->stats.message_count; }

}  // namespace neuroservo::mcap
