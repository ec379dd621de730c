#include <neuroservo/mcap/reader.hpp>

#include "records.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>

namespace neuroservo::mcap {

using detail::Decoder;
using detail::op_name;

namespace {

Schema decode_schema(Decoder& d) {
  Schema s;
  s.id = d.u16();
  s.name = d.str("name");
  s.encoding = d.str("encoding");
  s.data = d.str("data");
  if (s.id == 0) d.fail("schema id 0 is not valid");
  return s;
}

Channel decode_channel(Decoder& d) {
  Channel c;
  c.id = d.u16();
  c.schema_id = d.u16();
  c.topic = d.str("topic");
  c.message_encoding = d.str("message_encoding");
  c.metadata = d.string_map("metadata");
  return c;
}

ChunkIndex decode_chunk_index(Decoder& d) {
  ChunkIndex ci;
  ci.message_start_time = d.u64();
  ci.message_end_time = d.u64();
  ci.chunk_start_offset = d.u64();
  ci.chunk_length = d.u64();
  ci.message_index_offsets = d.u16_u64_map("message_index_offsets");
  ci.message_index_length = d.u64();
  ci.compression = d.str("compression");
  ci.compressed_size = d.u64();
  ci.uncompressed_size = d.u64();
  return ci;
}

Statistics decode_statistics(Decoder& d) {
  Statistics s;
  s.message_count = d.u64();
  s.schema_count = d.u16();
  s.channel_count = d.u32();
  s.attachment_count = d.u32();
  s.metadata_count = d.u32();
  s.chunk_count = d.u32();
  s.message_start_time = d.u64();
  s.message_end_time = d.u64();
  s.channel_message_counts = d.u16_u64_map("channel_message_counts");
  return s;
}

struct Chunk {
  std::uint64_t message_start_time = 0, message_end_time = 0, uncompressed_size = 0;
  std::uint32_t crc = 0;
  std::string compression;
  const std::byte* records = nullptr;
  std::size_t size = 0;
};

Chunk decode_chunk(Decoder& d) {
  Chunk c;
  c.message_start_time = d.u64();
  c.message_end_time = d.u64();
  c.uncompressed_size = d.u64();
  c.crc = d.u32();
  c.compression = d.str("compression");
  std::tie(c.records, c.size) = d.bytes64("records");
  return c;
}

std::string hex32(std::uint32_t v) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "0x%08X", v);
  return buf;
}

}  // namespace

struct Reader::Impl {
  std::string path;
  int fd = -1;
  std::uint64_t size = 0;
  bool closed = false;
  bool indexed = false;
  std::string end_note;
  Summary summary;
  std::uint64_t scan_end = 0;  // a scan reads records in [8, scan_end)

  ~Impl() {
    if (fd >= 0) ::close(fd);
  }

  void read_at(std::uint64_t offset, std::size_t n, std::vector<std::byte>& out) const {
    out.resize(n);
    std::size_t got = 0;
    while (got < n) {
      const ssize_t r = ::pread(fd, out.data() + got, n - got, static_cast<off_t>(offset + got));
      if (r < 0 && errno == EINTR) continue;
      if (r < 0) throw std::runtime_error("mcap: cannot read " + path + ": " + std::strerror(errno));
      if (r == 0) {
        throw std::runtime_error("mcap: " + path + " changed while it was read (ends at offset " +
                                 std::to_string(offset + got) + ")");
      }
      got += static_cast<std::size_t>(r);
    }
  }

  // The chunk's records, decompressed and CRC-checked, into `out`.
  void unpack_chunk(const Chunk& c, std::uint64_t offset, std::vector<std::byte>& out) const {
    detail::decompress(c.compression, c.records, c.size, c.uncompressed_size, out, offset);
    if (c.crc != 0) {
      const std::uint32_t crc = detail::crc32(0, out.data(), out.size());
      if (crc != c.crc) {
        throw FormatError("Chunk", offset,
                          "CRC mismatch: the records' CRC-32 is " + hex32(crc) +
                              ", the chunk stores " + hex32(c.crc));
      }
    }
  }

  struct Visitor {
    std::function<void(const Schema&)> schema;
    std::function<void(const Channel&)> channel;
    // A chunk's messages (views into the decompressed records), its offset and its Chunk fields.
    std::function<void(std::vector<MessageView>&, std::uint64_t chunk_offset,
                       std::uint64_t chunk_length, const Chunk&)>
        chunk;
    std::function<void(std::vector<MessageView>&)> loose;  // messages outside chunks
  };

  // Decodes one Message record's content.
  static MessageView decode_message(Decoder& d) {
    MessageView m;
    m.channel_id = d.u16();
    m.sequence = d.u32();
    m.log_time = d.u64();
    m.publish_time = d.u64();
    std::tie(m.data, m.size) = d.rest();
    return m;
  }

  // Walks the records inside a decompressed chunk.
  void walk_chunk(const std::vector<std::byte>& records, std::uint64_t chunk_offset,
                  const Visitor& v, std::vector<MessageView>& messages) const {
    std::size_t at = 0;
    while (at < records.size()) {
      const std::string where = "its record at uncompressed offset " + std::to_string(at) + ": ";
      if (records.size() - at < detail::kRecordPrefix) {
        throw FormatError("Chunk", chunk_offset, where + "a record prefix runs past the records");
      }
      const auto op = static_cast<std::uint8_t>(records[at]);
      const std::uint64_t len = detail::load_le(records.data() + at + 1, 8);
      if (len > records.size() - at - detail::kRecordPrefix) {
        throw FormatError("Chunk", chunk_offset,
                          where + op_name(op) + " of " + std::to_string(len) +
                              " bytes runs past the records");
      }
      Decoder d(records.data() + at + detail::kRecordPrefix, len, "Chunk", chunk_offset);
      d.set_prefix("its " + op_name(op) + " record at uncompressed offset " + std::to_string(at) +
                   ": ");
      if (op == detail::kSchema) {
        if (v.schema) v.schema(decode_schema(d));
      } else if (op == detail::kChannel) {
        if (v.channel) v.channel(decode_channel(d));
      } else if (op == detail::kMessage) {
        messages.push_back(decode_message(d));
      } else if (op == 0) {
        d.fail("opcode 0x00 is not valid");
      }
      at += detail::kRecordPrefix + len;
    }
  }

  // Reads the data section from offset 8 record by record. For a file that is not closed, the end
  // of the file inside a record ends the walk (end_note says where); in a closed file it is an
  // error. Stops at Data End (checking its CRC) or at a Footer.
  void scan(const Visitor& v, bool at_open) {
    std::uint64_t offset = sizeof detail::kMagic;
    std::uint32_t data_crc = detail::crc32(0, detail::kMagic, sizeof detail::kMagic);
    std::vector<std::byte> record, records;
    std::vector<MessageView> messages;
    const std::uint64_t end = scan_end;
    auto stop = [&](const std::string& note) {
      if (closed) throw FormatError("record", offset, note);
      if (at_open) end_note = note;
    };
    bool data_end = false;
    while (true) {
      if (end - offset < detail::kRecordPrefix) {
        if (offset == end) {
          if (closed) break;  // a closed file without Data End: the records end at the summary
          stop("the file ends at offset " + std::to_string(end) +
               " after its last complete record, with no Data End, summary or Footer");
        } else {
          stop("the file ends at offset " + std::to_string(end) + " inside a record prefix at offset " +
               std::to_string(offset));
        }
        break;
      }
      read_at(offset, detail::kRecordPrefix, record);
      const auto op = static_cast<std::uint8_t>(record[0]);
      const std::uint64_t len = detail::load_le(record.data() + 1, 8);
      if (op == 0) throw FormatError("record", offset, "opcode 0x00 is not valid");
      if (len > end - offset - detail::kRecordPrefix) {
        const std::string note = "the file ends at offset " + std::to_string(end) + " inside a " +
                                 op_name(op) + " record at offset " + std::to_string(offset) +
                                 " (it declares " + std::to_string(len) + " bytes, " +
                                 std::to_string(end - offset - detail::kRecordPrefix) +
                                 " are present)";
        if (closed) throw FormatError(op_name(op), offset, note);
        if (at_open) end_note = note;
        break;
      }
      if (op == detail::kFooter) {
        if (at_open && !closed) end_note = "the file has a Footer but no trailing magic";
        break;
      }
      std::vector<std::byte> content;
      read_at(offset + detail::kRecordPrefix, len, content);
      Decoder d(content.data(), content.size(), op_name(op), offset);
      if (op == detail::kDataEnd) {
        const std::uint32_t stored = d.u32();
        if (stored != 0 && stored != data_crc) {
          throw FormatError("Data End", offset,
                            "data section CRC mismatch: the bytes before it have CRC-32 " +
                                hex32(data_crc) + ", Data End stores " + hex32(stored));
        }
        data_end = true;
        break;
      }
      data_crc = detail::crc32(data_crc, record.data(), record.size());
      data_crc = detail::crc32(data_crc, content.data(), content.size());
      if (op == detail::kHeader) {
        if (offset != sizeof detail::kMagic) d.fail("a second Header record");
      } else if (op == detail::kSchema) {
        if (v.schema) v.schema(decode_schema(d));
      } else if (op == detail::kChannel) {
        if (v.channel) v.channel(decode_channel(d));
      } else if (op == detail::kMessage) {
        messages.clear();
        messages.push_back(decode_message(d));
        if (v.loose) v.loose(messages);
      } else if (op == detail::kChunk) {
        const Chunk c = decode_chunk(d);
        unpack_chunk(c, offset, records);
        messages.clear();
        walk_chunk(records, offset, v, messages);
        if (v.chunk) v.chunk(messages, offset, detail::kRecordPrefix + len, c);
      }
      offset += detail::kRecordPrefix + len;
    }
    (void)data_end;
  }

  void open() {
    fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) throw std::runtime_error("mcap: cannot open " + path + ": " + std::strerror(errno));
    struct stat st {};
    if (::fstat(fd, &st) != 0) {
      throw std::runtime_error("mcap: cannot stat " + path + ": " + std::strerror(errno));
    }
    size = static_cast<std::uint64_t>(st.st_size);
    std::vector<std::byte> buf;
    if (size < sizeof detail::kMagic) {
      throw FormatError("Magic", 0,
                        "not an MCAP file: it has " + std::to_string(size) +
                            " bytes, fewer than the 8-byte MCAP magic");
    }
    read_at(0, sizeof detail::kMagic, buf);
    if (std::memcmp(buf.data(), detail::kMagic, sizeof detail::kMagic) != 0) {
      throw FormatError("Magic", 0, "not an MCAP file: the first 8 bytes are not the MCAP magic");
    }
    // Nothing to scan until the Header is read: a file that ends inside it holds no records (left
    // at 0, a scan's `end - offset` wrapped around and read()'s scan asked for a record of any
    // length the bytes declared: a fuzz finding, tests/fuzz).
    scan_end = sizeof detail::kMagic;
    // Header.
    if (size - sizeof detail::kMagic < detail::kRecordPrefix) {
      end_note = "the file ends at offset " + std::to_string(size) + " before its Header record";
      return;
    }
    read_at(sizeof detail::kMagic, detail::kRecordPrefix, buf);
    const auto op = static_cast<std::uint8_t>(buf[0]);
    const std::uint64_t hlen = detail::load_le(buf.data() + 1, 8);
    if (op != detail::kHeader) {
      throw FormatError(op_name(op), 8, "the first record must be a Header (opcode 0x01)");
    }
    if (hlen > size - sizeof detail::kMagic - detail::kRecordPrefix) {
      end_note = "the file ends at offset " + std::to_string(size) +
                 " inside its Header record at offset 8";
      return;
    }
    read_at(sizeof detail::kMagic + detail::kRecordPrefix, hlen, buf);
    {
      Decoder d(buf.data(), buf.size(), "Header", 8);
      summary.profile = d.str("profile");
      summary.library = d.str("library");
    }

    // Closed: Footer and trailing magic at the end.
    const std::uint64_t tail = sizeof detail::kMagic + detail::kFooterRecord;
    const std::uint64_t footer_at = size >= tail ? size - tail : 0;
    if (size >= sizeof detail::kMagic + detail::kRecordPrefix + hlen + tail) {
      read_at(footer_at, tail, buf);
      closed = std::memcmp(buf.data() + detail::kFooterRecord, detail::kMagic,
                           sizeof detail::kMagic) == 0;
    }
    scan_end = size;
    if (!closed) {
      scan_for_summary();
      return;
    }
    if (static_cast<std::uint8_t>(buf[0]) != detail::kFooter ||
        detail::load_le(buf.data() + 1, 8) != 20) {
      throw FormatError("Footer", footer_at,
                        "the file ends with the MCAP magic but the record before it is not a "
                        "20-byte Footer");
    }
    const std::uint64_t summary_start = detail::load_le(buf.data() + 9, 8);
    const std::uint64_t summary_offset_start = detail::load_le(buf.data() + 17, 8);
    const auto summary_crc = static_cast<std::uint32_t>(detail::load_le(buf.data() + 25, 4));
    scan_end = footer_at;
    if (summary_start == 0) {
      scan_for_summary();
      return;
    }
    if (summary_start < sizeof detail::kMagic || summary_start > footer_at ||
        (summary_offset_start != 0 &&
         (summary_offset_start < summary_start || summary_offset_start > footer_at))) {
      throw FormatError("Footer", footer_at,
                        "summary_start " + std::to_string(summary_start) +
                            " or summary_offset_start " + std::to_string(summary_offset_start) +
                            " lies outside the file's summary area");
    }
    read_at(summary_start, footer_at + detail::kRecordPrefix + 16 - summary_start, buf);
    if (summary_crc != 0) {
      const std::uint32_t crc = detail::crc32(0, buf.data(), buf.size());
      if (crc != summary_crc) {
        throw FormatError("Footer", footer_at,
                          "summary CRC mismatch: the summary's CRC-32 is " + hex32(crc) +
                              ", the Footer stores " + hex32(summary_crc));
      }
    }
    const std::uint64_t records_end = summary_offset_start ? summary_offset_start : footer_at;
    std::size_t at = 0;
    while (summary_start + at < records_end) {
      const std::uint64_t offset = summary_start + at;
      if (records_end - offset < detail::kRecordPrefix) {
        throw FormatError("record", offset, "a record prefix runs past the summary section");
      }
      const auto sop = static_cast<std::uint8_t>(buf[at]);
      const std::uint64_t len = detail::load_le(buf.data() + at + 1, 8);
      if (len > records_end - offset - detail::kRecordPrefix) {
        throw FormatError(op_name(sop), offset,
                          "its " + std::to_string(len) + " bytes run past the summary section");
      }
      Decoder d(buf.data() + at + detail::kRecordPrefix, len, op_name(sop), offset);
      if (sop == detail::kSchema) {
        Schema s = decode_schema(d);
        summary.schemas[s.id] = std::move(s);
      } else if (sop == detail::kChannel) {
        Channel c = decode_channel(d);
        summary.channels[c.id] = std::move(c);
      } else if (sop == detail::kStatistics) {
        summary.statistics = decode_statistics(d);
      } else if (sop == detail::kChunkIndex) {
        ChunkIndex ci = decode_chunk_index(d);
        if (ci.chunk_start_offset < sizeof detail::kMagic ||
            ci.chunk_length < detail::kRecordPrefix || ci.chunk_start_offset > summary_start ||
            ci.chunk_length > summary_start - ci.chunk_start_offset) {
          d.fail("the chunk it points to (offset " + std::to_string(ci.chunk_start_offset) +
                 ", " + std::to_string(ci.chunk_length) + " bytes) is outside the data section");
        }
        summary.chunk_indexes.push_back(std::move(ci));
      } else if (sop == 0) {
        d.fail("opcode 0x00 is not valid");
      }
      at += detail::kRecordPrefix + len;
    }
    // Indexed reading needs the chunk indexes; a summary without them (and with messages) is read
    // by a scan.
    indexed = !summary.chunk_indexes.empty() || summary.statistics.message_count == 0;
    if (!indexed) {
      Summary from_file = std::move(summary);
      summary = {};
      scan_for_summary();
      summary.profile = from_file.profile;
      summary.library = from_file.library;
    }
  }

  // Builds the summary from the data section (a file that is not closed, or has no index).
  void scan_for_summary() {
    Summary& s = summary;
    auto count = [&s](const std::vector<MessageView>& messages) {
      for (const auto& m : messages) {
        auto& st = s.statistics;
        if (st.message_count == 0) {
          st.message_start_time = st.message_end_time = m.log_time;
        } else {
          st.message_start_time = std::min(st.message_start_time, m.log_time);
          st.message_end_time = std::max(st.message_end_time, m.log_time);
        }
        ++st.message_count;
        ++st.channel_message_counts[m.channel_id];
      }
    };
    Visitor v;
    v.schema = [&s](const Schema& x) { s.schemas[x.id] = x; };
    v.channel = [&s](const Channel& x) { s.channels[x.id] = x; };
    v.loose = count;
    v.chunk = [&](std::vector<MessageView>& messages, std::uint64_t offset, std::uint64_t length,
                  const Chunk& c) {
      count(messages);
      ChunkIndex ci;
      ci.message_start_time = c.message_start_time;
      ci.message_end_time = c.message_end_time;
      ci.chunk_start_offset = offset;
      ci.chunk_length = length;
      ci.compression = c.compression;
      ci.compressed_size = c.size;
      ci.uncompressed_size = c.uncompressed_size;
      s.chunk_indexes.push_back(std::move(ci));
    };
    scan(v, true);
    s.statistics.schema_count = static_cast<std::uint16_t>(s.schemas.size());
    s.statistics.channel_count = static_cast<std::uint32_t>(s.channels.size());
    s.statistics.chunk_count = static_cast<std::uint32_t>(s.chunk_indexes.size());
  }
};

Reader::Reader(const std::string& path) : impl_(std::make_unique<Impl>()) {
  impl_->path = path;
  impl_->open();
}

Reader::~Reader() = default;

const std::string& Reader::path() const { return impl_->path; }
std::uint64_t Reader::file_size() const { return impl_->size; }
bool Reader::closed() const { return impl_->closed; }
const std::string& Reader::end_note() const { return impl_->end_note; }
bool Reader::indexed() const { return impl_->indexed; }
const Summary& Reader::summary() const { return impl_->summary; }

void Reader::read(const ReadFilter& filter, const Callback& on_message) const {
  auto& d = *impl_;
  std::map<std::uint16_t, Channel> channels = d.indexed ? d.summary.channels
                                                        : std::map<std::uint16_t, Channel>{};
  auto in_time = [&filter](std::uint64_t t) {
    return (!filter.start_time || t >= *filter.start_time) &&
           (!filter.end_time || t <= *filter.end_time);
  };
  auto deliver = [&](std::vector<MessageView>& messages, std::uint64_t offset) {
    std::stable_sort(messages.begin(), messages.end(),
                     [](const MessageView& a, const MessageView& b) { return a.log_time < b.log_time; });
    for (const auto& m : messages) {
      const auto it = channels.find(m.channel_id);
      if (it == channels.end()) {
        throw FormatError("Chunk", offset,
                          "a Message on channel " + std::to_string(m.channel_id) +
                              ", which no Channel record defines before it");
      }
      if (!in_time(m.log_time)) continue;
      if (!filter.topics.empty() && !filter.topics.count(it->second.topic)) continue;
      on_message(it->second, m);
    }
  };
  if (!d.indexed) {
    Impl::Visitor v;
    v.channel = [&channels](const Channel& c) { channels[c.id] = c; };
    v.chunk = [&](std::vector<MessageView>& messages, std::uint64_t offset, std::uint64_t,
                  const Chunk&) { deliver(messages, offset); };
    v.loose = [&](std::vector<MessageView>& messages) { deliver(messages, 0); };
    const_cast<Impl&>(d).scan(v, false);
    return;
  }
  std::vector<std::byte> record, records;
  std::vector<MessageView> messages;
  for (const auto& ci : d.summary.chunk_indexes) {
    if (ci.message_start_time != 0 || ci.message_end_time != 0) {
      if (filter.start_time && ci.message_end_time < *filter.start_time) continue;
      if (filter.end_time && ci.message_start_time > *filter.end_time) continue;
    }
    d.read_at(ci.chunk_start_offset, ci.chunk_length, record);
    const auto op = static_cast<std::uint8_t>(record[0]);
    const std::uint64_t len = detail::load_le(record.data() + 1, 8);
    if (op != detail::kChunk || len != ci.chunk_length - detail::kRecordPrefix) {
      throw FormatError(op_name(op), ci.chunk_start_offset,
                        "a Chunk Index points here, but this is not a Chunk record of " +
                            std::to_string(ci.chunk_length) + " bytes");
    }
    Decoder dec(record.data() + detail::kRecordPrefix, len, "Chunk", ci.chunk_start_offset);
    const Chunk c = decode_chunk(dec);
    d.unpack_chunk(c, ci.chunk_start_offset, records);
    messages.clear();
    d.walk_chunk(records, ci.chunk_start_offset, Impl::Visitor{}, messages);
    deliver(messages, ci.chunk_start_offset);
  }
}

}  // namespace neuroservo::mcap
