// Names, errors, CRC-32 and chunk compression (zstd, LZ4 frame) shared by the writer and reader.
#include "records.hpp"

#include <lz4frame.h>
#include <zlib.h>
#include <zstd.h>

#include <cstdio>
#include <limits>

namespace neuroservo::mcap {

std::string to_string(Compression c) {
  switch (c) {
    case Compression::none: return "none";
    case Compression::zstd: return "zstd";
    case Compression::lz4: return "lz4";
  }
  return "none";
}

Compression parse_compression(const std::string& name) {
  if (name == "none") return Compression::none;
  if (name == "zstd") return Compression::zstd;
  if (name == "lz4") return Compression::lz4;
  throw std::invalid_argument("compression: '" + name + "' is not one of zstd, lz4, none");
}

FormatError::FormatError(const std::string& record, std::uint64_t offset, const std::string& what)
    : std::runtime_error(record + " record at offset " + std::to_string(offset) + ": " + what),
      record_(record),
      offset_(offset) {}

namespace detail {

std::string op_name(std::uint8_t op) {
  switch (op) {
    case kHeader: return "Header";
    case kFooter: return "Footer";
    case kSchema: return "Schema";
    case kChannel: return "Channel";
    case kMessage: return "Message";
    case kChunk: return "Chunk";
    case kMessageIndex: return "Message Index";
    case kChunkIndex: return "Chunk Index";
    case kAttachment: return "Attachment";
    case kAttachmentIndex: return "Attachment Index";
    case kStatistics: return "Statistics";
    case kMetadata: return "Metadata";
    case kMetadataIndex: return "Metadata Index";
    case kSummaryOffset: return "Summary Offset";
    case kDataEnd: return "Data End";
  }
  char buf[16];
  std::snprintf(buf, sizeof buf, "0x%02X", op);
  return std::string("opcode ") + buf;
}

std::uint32_t crc32(std::uint32_t crc, const void* data, std::size_t size) {
  const auto* p = static_cast<const Bytef*>(data);
  // zlib's crc32 takes a uInt length: feed it in pieces below 4 GiB.
  while (size > 0) {
    const std::size_t n = std::min<std::size_t>(size, std::numeric_limits<uInt>::max() / 2);
    crc = static_cast<std::uint32_t>(::crc32(crc, p, static_cast<uInt>(n)));
    p += n;
    size -= n;
  }
  return crc;
}

void compress(Compression c, int zstd_level, const std::byte* src, std::size_t n,
              std::vector<std::byte>& dst) {
  switch (c) {
    case Compression::none:
      dst.assign(src, src + n);
      return;
    case Compression::zstd: {
      dst.resize(ZSTD_compressBound(n));
      const std::size_t r = ZSTD_compress(dst.data(), dst.size(), src, n, zstd_level);
      if (ZSTD_isError(r)) {
        throw std::runtime_error(std::string("zstd compression failed: ") + ZSTD_getErrorName(r));
      }
      dst.resize(r);
      return;
    }
    case Compression::lz4: {
      LZ4F_preferences_t prefs{};
      prefs.frameInfo.contentSize = n;
      dst.resize(LZ4F_compressFrameBound(n, &prefs));
      const std::size_t r = LZ4F_compressFrame(dst.data(), dst.size(), src, n, &prefs);
      if (LZ4F_isError(r)) {
        throw std::runtime_error(std::string("lz4 compression failed: ") + LZ4F_getErrorName(r));
      }
      dst.resize(r);
      return;
    }
  }
}

void decompress(const std::string& compression, const std::byte* src, std::size_t n,
                std::uint64_t uncompressed_size, std::vector<std::byte>& dst,
                std::uint64_t chunk_offset) {
  auto fail = [&](const std::string& what) { throw FormatError("Chunk", chunk_offset, what); };
  if (compression.empty()) {
    if (n != uncompressed_size) {
      fail("uncompressed records are " + std::to_string(n) + " bytes, the chunk declares " +
           std::to_string(uncompressed_size));
    }
    dst.assign(src, src + n);
    return;
  }
  // The most a frame of n bytes can decode to: lz4's block format extends a run by at most 255
  // bytes per input byte; zstd's densest block is a 4-byte RLE block of 128 KiB. A declared size
  // beyond it is corrupt and is refused before it is allocated (a fuzz finding, tests/fuzz: a
  // 435-byte file declared a chunk of more than vector::max_size()).
  const auto refuse_beyond = [&](std::uint64_t ratio, const char* name) {
    if (uncompressed_size > static_cast<std::uint64_t>(n) * ratio + 1024) {
      fail(std::string("the chunk declares ") + std::to_string(uncompressed_size) +
           " uncompressed bytes, more than " + name + " data of " + std::to_string(n) +
           " bytes can hold");
    }
  };
  if (compression == "zstd") {
    // The frame header states its size: refuse a mismatch before allocating the declared size.
    const unsigned long long framed = ZSTD_getFrameContentSize(src, n);
    if (framed == ZSTD_CONTENTSIZE_ERROR) fail("the records are not a zstd frame");
    if (framed != ZSTD_CONTENTSIZE_UNKNOWN && framed != uncompressed_size) {
      fail("zstd frame holds " + std::to_string(framed) + " bytes, the chunk declares " +
           std::to_string(uncompressed_size));
    }
    refuse_beyond(32768, "zstd");
    dst.resize(uncompressed_size);
    const std::size_t r = ZSTD_decompress(dst.data(), dst.size(), src, n);
    if (ZSTD_isError(r)) fail(std::string("zstd data does not decompress: ") + ZSTD_getErrorName(r));
    if (r != uncompressed_size) {
      fail("zstd data decompresses to " + std::to_string(r) + " bytes, the chunk declares " +
           std::to_string(uncompressed_size));
    }
    return;
  }
  if (compression == "lz4") {
    refuse_beyond(255, "lz4");
    dst.resize(uncompressed_size);
    LZ4F_dctx* dctx = nullptr;
    if (LZ4F_isError(LZ4F_createDecompressionContext(&dctx, LZ4F_VERSION))) {
      throw std::runtime_error("lz4: cannot create a decompression context");
    }
    std::size_t in_pos = 0, out_pos = 0, r = 1;
    while (r != 0 && in_pos < n) {
      std::size_t in_n = n - in_pos, out_n = dst.size() - out_pos;
      r = LZ4F_decompress(dctx, dst.data() + out_pos, &out_n, src + in_pos, &in_n, nullptr);
      if (LZ4F_isError(r)) {
        LZ4F_freeDecompressionContext(dctx);
        fail(std::string("lz4 frame does not decompress: ") + LZ4F_getErrorName(r));
      }
      in_pos += in_n;
      out_pos += out_n;
      if (in_n == 0 && out_n == 0) break;  // no progress: the output is full
    }
    LZ4F_freeDecompressionContext(dctx);
    if (r != 0) fail("lz4 frame is incomplete or larger than the chunk declares");
    if (out_pos != uncompressed_size) {
      fail("lz4 frame decompresses to " + std::to_string(out_pos) + " bytes, the chunk declares " +
           std::to_string(uncompressed_size));
    }
    return;
  }
  fail("unknown compression '" + compression + "' (this reader knows zstd, lz4 and none)");
}

}  // namespace detail
}  // namespace neuroservo::mcap
