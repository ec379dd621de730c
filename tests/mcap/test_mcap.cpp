// common/mcap: round trips for every compression, and the reader's answers to files that were not
// closed, truncated, corrupted (CRC) or are not MCAP at all.
#include <neuroservo/mcap/reader.hpp>
#include <neuroservo/mcap/writer.hpp>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <random>

namespace neuroservo::mcap {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

WriterOptions options_for(Compression c, std::uint64_t chunk_size = 4096) {
  WriterOptions o;
  o.compression = c;
  o.chunk_size = chunk_size;
  return o;
}

ReadFilter topics(std::set<std::string> t) {
  ReadFilter f;
  f.topics = std::move(t);
  return f;
}

ReadFilter window(std::uint64_t start, std::uint64_t end) {
  ReadFilter f;
  f.start_time = start;
  f.end_time = end;
  return f;
}

struct Sent {
  std::uint16_t channel;
  std::uint32_t sequence;
  std::uint64_t log_time, publish_time;
  std::string data;
};

class McapFile : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    std::string name = std::string(info->test_suite_name()) + "-" + info->name();
    for (auto& ch : name) {
      if (ch == '/') ch = '_';
    }
    dir_ = fs::temp_directory_path() / ("ns-mcap-" + name + "-" + std::to_string(getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string file(const std::string& name) const { return (dir_ / name).string(); }

  // Two schemas, three channels, `count` messages of varied sizes (one larger than a chunk),
  // written with `options`; returns what was written. With `close` false the writer's last
  // chunks are flushed but no footer is written (the writer is left open in `open_writer_`).
  std::vector<Sent> write_sample(const std::string& path, WriterOptions options, int count = 200,
                                 bool close = true) {
    auto w = std::make_unique<Writer>(path, options);
    const auto s1 = w->add_schema("neuroservo::msg::dds_::A_", "omgidl", "struct A_ { long x; };");
    const auto s2 = w->add_schema("neuroservo::msg::dds_::B_", "omgidl", "struct B_ { octet y; };");
    EXPECT_EQ(w->add_schema("neuroservo::msg::dds_::A_", "omgidl", "struct A_ { long x; };"), s1);
    std::vector<std::uint16_t> ch = {
        w->add_channel(s1, "rig/frames", "cdr", {{"qos_profile", "frames"}}),
        w->add_channel(s2, "vh/distance", "cdr", {{"qos_profile", "state"}}),
        w->add_channel(s1, "health", "cdr")};
    std::mt19937 rng(7);
    std::vector<Sent> sent;
    for (int i = 0; i < count; ++i) {
      Sent m;
      m.channel = ch[i % 3];
      m.sequence = static_cast<std::uint32_t>(i);
      m.log_time = 1'000'000'000ull + 1'000'000ull * i;
      m.publish_time = m.log_time - 17;
      const std::size_t size = i == 50 ? 3 * options.chunk_size : (rng() % 700);
      m.data.resize(size);
      for (auto& b : m.data) b = static_cast<char>(rng() % 16);  // compressible
      w->write(m.channel, m.sequence, m.log_time, m.publish_time, m.data.data(), m.data.size());
      sent.push_back(std::move(m));
    }
    if (close) {
      w->close();
    } else {
      w->flush();
      open_writer_ = std::move(w);
    }
    return sent;
  }

  static std::vector<Sent> read_all(const Reader& r, const ReadFilter& filter = {}) {
    std::vector<Sent> got;
    r.read(filter, [&](const Channel& c, const MessageView& m) {
      EXPECT_EQ(c.id, m.channel_id);
      got.push_back({m.channel_id, m.sequence, m.log_time, m.publish_time,
                     std::string(reinterpret_cast<const char*>(m.data), m.size)});
    });
    return got;
  }

  static void expect_same(const std::vector<Sent>& a, const std::vector<Sent>& b) {
    ASSERT_EQ(a.size(), b.size());
    for (std::size_t i = 0; i < a.size(); ++i) {
      EXPECT_EQ(a[i].channel, b[i].channel) << i;
      EXPECT_EQ(a[i].sequence, b[i].sequence) << i;
      EXPECT_EQ(a[i].log_time, b[i].log_time) << i;
      EXPECT_EQ(a[i].publish_time, b[i].publish_time) << i;
      EXPECT_EQ(a[i].data, b[i].data) << i;
    }
  }

  static void flip_byte(const std::string& path, std::uint64_t offset) {
    std::fstream f(path, std::ios::in | std::ios::out | std::ios::binary);
    f.seekg(static_cast<std::streamoff>(offset));
    char c = 0;
    f.read(&c, 1);
    c = static_cast<char>(c ^ 0x5A);
    f.seekp(static_cast<std::streamoff>(offset));
    f.write(&c, 1);
  }

  static std::string bytes_of(const std::string& path) {
    std::ifstream f(path, std::ios::binary);
    return {std::istreambuf_iterator<char>(f), {}};
  }

  fs::path dir_;
  std::unique_ptr<Writer> open_writer_;
};

class McapRoundTrip : public McapFile, public ::testing::WithParamInterface<Compression> {};

TEST_P(McapRoundTrip, ReadsBackEveryMessageSchemaAndChannel) {
  WriterOptions options;
  options.compression = GetParam();
  options.chunk_size = 4096;
  const auto path = file("round.mcap");
  const auto sent = write_sample(path, options);

  const Reader r(path);
  EXPECT_TRUE(r.closed());
  EXPECT_TRUE(r.indexed());
  EXPECT_EQ(r.end_note(), "");
  const Summary& s = r.summary();
  EXPECT_EQ(s.library, "neuroservo-mcap");
  ASSERT_EQ(s.schemas.size(), 2u);
  EXPECT_EQ(s.schemas.at(1).name, "neuroservo::msg::dds_::A_");
  EXPECT_EQ(s.schemas.at(2).data, "struct B_ { octet y; };");
  ASSERT_EQ(s.channels.size(), 3u);
  EXPECT_EQ(s.channels.at(0).topic, "rig/frames");
  EXPECT_EQ(s.channels.at(0).metadata.at("qos_profile"), "frames");
  EXPECT_EQ(s.channels.at(1).schema_id, 2);
  EXPECT_EQ(s.statistics.message_count, sent.size());
  EXPECT_EQ(s.statistics.channel_message_counts.at(0), 67u);
  EXPECT_EQ(s.statistics.message_start_time, sent.front().log_time);
  EXPECT_EQ(s.statistics.message_end_time, sent.back().log_time);
  EXPECT_GT(s.statistics.chunk_count, 10u);
  ASSERT_EQ(s.chunk_indexes.size(), s.statistics.chunk_count);
  const std::string expected_compression =
      GetParam() == Compression::none ? "" : to_string(GetParam());
  for (const auto& ci : s.chunk_indexes) {
    EXPECT_EQ(ci.compression, expected_compression);
    EXPECT_FALSE(ci.message_index_offsets.empty());
  }
  expect_same(read_all(r), sent);

  // Filters: one topic, a time window.
  std::vector<Sent> frames, windowed;
  for (const auto& m : sent) {
    if (m.channel == 0) frames.push_back(m);
    if (m.log_time >= sent[40].log_time && m.log_time <= sent[120].log_time) windowed.push_back(m);
  }
  expect_same(read_all(r, topics({"rig/frames"})), frames);
  expect_same(read_all(r, window(sent[40].log_time, sent[120].log_time)), windowed);
}

INSTANTIATE_TEST_SUITE_P(Compressions, McapRoundTrip,
                         ::testing::Values(Compression::none, Compression::zstd, Compression::lz4),
                         [](const auto& info) { return to_string(info.param); });

TEST_F(McapFile, LayoutEndsWithSummaryOffsetsFooterAndMagic) {
  const auto path = file("layout.mcap");
  write_sample(path, options_for(Compression::none), 30);
  const std::string b = bytes_of(path);
  const std::string magic("\x89MCAP0\r\n", 8);
  ASSERT_GT(b.size(), 16u + 29u);
  EXPECT_EQ(b.substr(0, 8), magic);
  EXPECT_EQ(b.substr(b.size() - 8), magic);
  auto u64 = [&b](std::size_t at) {
    std::uint64_t v = 0;
    for (int i = 7; i >= 0; --i) v = (v << 8) | static_cast<std::uint8_t>(b[at + i]);
    return v;
  };
  const std::size_t footer = b.size() - 8 - 29;
  EXPECT_EQ(static_cast<std::uint8_t>(b[footer]), 0x02);
  const std::uint64_t summary_start = u64(footer + 9);
  const std::uint64_t offsets_start = u64(footer + 17);
  // The record before the summary is Data End (9 + 4 bytes).
  EXPECT_EQ(static_cast<std::uint8_t>(b[summary_start - 13]), 0x0F);
  // Every Summary Offset points at a group of records of its opcode, in the order the
  // specification lists them: Schema, Channel, Statistics, Chunk Index.
  std::vector<int> groups;
  for (std::size_t at = offsets_start; at < footer;) {
    EXPECT_EQ(static_cast<std::uint8_t>(b[at]), 0x0E);
    const auto op = static_cast<std::uint8_t>(b[at + 9]);
    const std::uint64_t start = u64(at + 10), length = u64(at + 18);
    for (std::uint64_t r = start; r < start + length; r += 9 + u64(r + 1)) {
      EXPECT_EQ(static_cast<std::uint8_t>(b[r]), op);
    }
    groups.push_back(op);
    at += 9 + u64(at + 1);
  }
  EXPECT_EQ(groups, (std::vector<int>{0x03, 0x04, 0x0B, 0x08}));
}

TEST_F(McapFile, UnclosedFileReadsUpToItsLastChunkAndSaysItWasNotClosed) {
  const auto path = file("unclosed.mcap");
  WriterOptions options = options_for(Compression::zstd);
  const auto sent = write_sample(path, options, 120, /*close=*/false);
  // The writer is still open (as a killed recorder leaves it): every chunk is on disk, no footer.
  const Reader r(path);
  EXPECT_FALSE(r.closed());
  EXPECT_FALSE(r.indexed());
  EXPECT_THAT(r.end_note(), HasSubstr("no Data End, summary or Footer"));
  EXPECT_EQ(r.summary().statistics.message_count, sent.size());
  EXPECT_EQ(r.summary().channels.size(), 3u);
  expect_same(read_all(r), sent);
}

TEST_F(McapFile, TruncatedFileReadsItsCompleteChunksAndNamesWhereItEnds) {
  const auto path = file("cut.mcap");
  WriterOptions options = options_for(Compression::lz4);
  const auto sent = write_sample(path, options);
  const auto chunks = Reader(path).summary().chunk_indexes;
  ASSERT_GT(chunks.size(), 4u);
  const ChunkIndex& cut = chunks[3];
  fs::resize_file(path, cut.chunk_start_offset + cut.chunk_length / 2);

  const Reader r(path);
  EXPECT_FALSE(r.closed());
  EXPECT_THAT(r.end_note(), HasSubstr("inside a Chunk record at offset " +
                                      std::to_string(cut.chunk_start_offset)));
  std::vector<Sent> expected;
  for (const auto& m : sent) {
    if (m.log_time <= chunks[2].message_end_time) expected.push_back(m);
  }
  expect_same(read_all(r), expected);
}

class McapCorrupt : public McapFile, public ::testing::WithParamInterface<Compression> {};

TEST_P(McapCorrupt, FlippedByteInAChunkIsACrcOrCompressionErrorNamingTheChunk) {
  const auto path = file("flip.mcap");
  write_sample(path, options_for(GetParam()));
  const ChunkIndex ci = Reader(path).summary().chunk_indexes.at(2);
  // A byte in the middle of the chunk's records (past its fixed fields).
  flip_byte(path, ci.chunk_start_offset + ci.chunk_length - ci.compressed_size / 2 - 1);
  const Reader r(path);  // the summary is intact
  try {
    read_all(r);
    FAIL() << "no error";
  } catch (const FormatError& e) {
    EXPECT_EQ(e.record(), "Chunk");
    EXPECT_EQ(e.offset(), ci.chunk_start_offset);
    EXPECT_THAT(e.what(), HasSubstr("Chunk record at offset " + std::to_string(ci.chunk_start_offset)));
    if (GetParam() == Compression::none) {
      EXPECT_THAT(e.what(), HasSubstr("CRC mismatch"));
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Compressions, McapCorrupt,
                         ::testing::Values(Compression::none, Compression::zstd, Compression::lz4),
                         [](const auto& info) { return to_string(info.param); });

TEST_F(McapFile, FlippedByteInTheSummaryIsASummaryCrcError) {
  const auto path = file("flip-summary.mcap");
  write_sample(path, options_for(Compression::zstd));
  const auto size = fs::file_size(path);
  flip_byte(path, size - 8 - 29 - 40);  // inside the Summary Offsets
  try {
    Reader r(path);
    FAIL() << "no error";
  } catch (const FormatError& e) {
    EXPECT_EQ(e.record(), "Footer");
    EXPECT_THAT(e.what(), HasSubstr("summary CRC mismatch"));
    EXPECT_THAT(e.what(), HasSubstr("offset " + std::to_string(size - 8 - 29)));
  }
}

TEST_F(McapFile, FlippedByteInAMessageIndexIsADataSectionCrcErrorWhenScanned) {
  // Message indexes are outside every chunk's CRC; the Data End CRC covers them. Cutting the
  // trailing magic makes the reader scan the data section instead of trusting the summary.
  const auto path = file("flip-index.mcap");
  write_sample(path, options_for(Compression::none));
  const ChunkIndex ci = Reader(path).summary().chunk_indexes.at(1);
  flip_byte(path, ci.message_index_offsets.begin()->second + 12);
  fs::resize_file(path, fs::file_size(path) - 1);
  try {
    Reader r(path);
    FAIL() << "no error";
  } catch (const FormatError& e) {
    EXPECT_EQ(e.record(), "Data End");
    EXPECT_THAT(e.what(), HasSubstr("data section CRC mismatch"));
  }
}

TEST_F(McapFile, ForeignFilesAreNotMcap) {
  const auto text = file("notes.txt");
  std::ofstream(text) << "this is a text file, long enough to hold a magic and more\n";
  try {
    Reader r(text);
    FAIL() << "no error";
  } catch (const FormatError& e) {
    EXPECT_EQ(e.record(), "Magic");
    EXPECT_EQ(e.offset(), 0u);
    EXPECT_THAT(e.what(), HasSubstr("not an MCAP file"));
  }
  const auto empty = file("empty.mcap");
  std::ofstream(empty).close();
  EXPECT_THROW(Reader{empty}, FormatError);
  // The magic, then something that is not a Header.
  const auto odd = file("odd.mcap");
  std::ofstream(odd, std::ios::binary) << std::string("\x89MCAP0\r\n", 8) << std::string(20, '\x05');
  try {
    Reader r(odd);
    FAIL() << "no error";
  } catch (const FormatError& e) {
    EXPECT_EQ(e.offset(), 8u);
    EXPECT_THAT(e.what(), HasSubstr("must be a Header"));
  }
  EXPECT_THROW(Reader{file("missing.mcap")}, std::runtime_error);
}

TEST_F(McapFile, AFullDiskIsAnErrorNotAFileThatLooksComplete) {
  // /dev/full accepts the open and fails every write with ENOSPC.
  try {
    Writer w("/dev/full");
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_THAT(e.what(), HasSubstr("/dev/full"));
    EXPECT_THAT(e.what(), HasSubstr("No space left on device"));
  }
  EXPECT_THROW(Writer(file("no/such/dir/x.mcap")), std::runtime_error);
  EXPECT_THROW(Writer(file("x.mcap"), options_for(Compression::none, 0)), std::invalid_argument);
  EXPECT_THROW(parse_compression("gzip"), std::invalid_argument);
}

TEST_F(McapFile, EmptyRecordingIsClosedAndIndexed) {
  const auto path = file("empty-rec.mcap");
  Writer(path).close();
  const Reader r(path);
  EXPECT_TRUE(r.closed());
  EXPECT_EQ(r.summary().statistics.message_count, 0u);
  EXPECT_TRUE(read_all(r).empty());
}

}  // namespace
}  // namespace neuroservo::mcap
