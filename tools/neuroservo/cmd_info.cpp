/// `neuroservo info`: what an MCAP recording holds (common/mcap's reader): its topics, types,
/// message counts, duration, rates, compression, chunk count, and whether it was closed. A closed
/// file is answered from its summary section alone (fast on long recordings); one that was not
/// closed (the recorder was killed, the file was cut) is scanned up to its last complete record,
/// and info says where it ends. Corrupt or foreign files give an error naming the record and offset.
#include <neuroservo/mcap/reader.hpp>

#include <cstdio>
#include <iomanip>
#include <iostream>
#include <map>
#include <memory>
#include <sstream>

#include "command.hpp"
#include "recording.hpp"

namespace {

namespace mcap = neuroservo::mcap;
namespace rec = neuroservo::cli::recording;

std::string megabytes(std::uint64_t bytes) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.2f MB", static_cast<double>(bytes) / 1e6);
  return buf;
}

int run_info(const std::string& path) {
  const mcap::Reader r(path);
  const mcap::Summary& s = r.summary();
  const mcap::Statistics& st = s.statistics;
  std::cout << "file:        " << path << " (" << megabytes(r.file_size()) << ")\n";
  std::cout << "closed:      "
            << (r.closed() ? "yes" : "no: the file was not closed; " + r.end_note()) << "\n";
  if (!r.indexed()) std::cout << "summary:     from a scan of the data section (no usable index)\n";
  std::cout << "library:     " << (s.library.empty() ? "-" : s.library) << "\n";
  const double duration =
      st.message_count > 1 ? static_cast<double>(st.message_end_time - st.message_start_time) / 1e9
                           : 0.0;
  std::cout << "messages:    " << st.message_count << "\n";
  std::cout << std::fixed << std::setprecision(3) << "duration:    " << duration << " s";
  if (st.message_count > 0) {
    std::cout << " (log time " << st.message_start_time / 1'000'000'000ull << "."
              << std::setw(9) << std::setfill('0') << st.message_start_time % 1'000'000'000ull
              << std::setfill(' ') << " .. " << st.message_end_time / 1'000'000'000ull << "."
              << std::setw(9) << std::setfill('0') << st.message_end_time % 1'000'000'000ull
              << std::setfill(' ') << ")";
  }
  std::cout << "\n";
  std::map<std::string, std::uint64_t> by_compression;
  std::uint64_t compressed = 0, uncompressed = 0;
  for (const auto& ci : s.chunk_indexes) {
    ++by_compression[ci.compression.empty() ? "none" : ci.compression];
    compressed += ci.compressed_size;
    uncompressed += ci.uncompressed_size;
  }
  std::cout << "chunks:      " << s.chunk_indexes.size() << "\n";
  std::cout << "compression:";
  if (by_compression.empty()) std::cout << " -";
  for (const auto& [name, n] : by_compression) std::cout << " " << name << " (" << n << " chunks)";
  if (uncompressed > 0) {
    std::cout << "; " << megabytes(compressed) << " of " << megabytes(uncompressed) << " ("
              << std::setprecision(1) << 100.0 * static_cast<double>(compressed) / uncompressed
              << " %)";
  }
  std::cout << "\n" << std::setprecision(2);
  std::cout << "topics:      " << s.channels.size() << "\n";
  for (const auto& [id, c] : s.channels) {
    const auto n = st.channel_message_counts.count(id) ? st.channel_message_counts.at(id) : 0;
    const auto schema = s.schemas.find(c.schema_id);
    const auto qos = c.metadata.find(rec::kQosKey);
    std::cout << "  " << std::left << std::setw(24) << c.topic << std::right << std::setw(9) << n
              << " msgs";
    // n messages at a steady rate over the file's span are n - 1 intervals (the span is the
    // whole file's, so a topic that started late reads low); one message has no rate.
    if (duration > 0 && n >= 2) {
      std::cout << std::setw(10) << static_cast<double>(n - 1) / duration << " Hz";
    } else if (duration > 0) {
      std::cout << std::setw(13) << "- Hz";
    }
    std::cout << "  " << (schema != s.schemas.end() ? schema->second.name : "(no schema)")
              << " [" << c.message_encoding;
    if (schema != s.schemas.end()) std::cout << "/" << schema->second.encoding;
    std::cout << "]";
    if (qos != c.metadata.end()) std::cout << "  qos " << qos->second;
    std::cout << "\n";
  }
  return 0;
}

neuroservo::cli::Registration reg{
    "info", "Summarise an MCAP recording: topics, types, counts, duration, rates, compression",
    [](CLI::App& app) -> neuroservo::cli::Run {
      auto path = std::make_shared<std::string>();
      app.add_option("file", *path, "MCAP file")->required()->check(CLI::ExistingFile);
      app.footer(
          "Reads the summary of a closed file (fast), or scans one that was not closed up to its\n"
          "last complete record. Exit status 0; 1 with an error naming the record and offset for\n"
          "a corrupt, truncated-inside-the-summary or foreign file.");
      return [path]() -> int { return run_info(*path); };
    }};

}  // namespace
