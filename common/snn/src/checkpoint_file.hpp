#pragma once
/// @file checkpoint_file.hpp
/// Internal: the framing the engine's checkpoints share (fit.cpp's STBP checkpoint, ppo.cpp's PPO
/// checkpoint): magic (8 bytes), version (u32), header length (u64), a JSON header, a binary
/// payload, and the CRC-32 of everything before it. Written to PATH.tmp and renamed, so a killed
/// run leaves the last complete checkpoint.
#include <cstdint>
#include <string>

#include <nlohmann/json.hpp>

namespace neuroservo::snn::detail {

/// Writes the checkpoint. `what` names the kind in errors ("checkpoint", "PPO checkpoint").
void write_checkpoint_file(const std::string& path, const char (&magic)[8], std::uint32_t version,
                           const nlohmann::json& header, const std::string& payload,
                           const std::string& what);

/// A checkpoint read back: its header and where its payload lies in `bytes`.
struct CheckpointFile {
  std::string bytes;
  nlohmann::json header;
  std::size_t payload_offset = 0, payload_size = 0;
  const char* payload() const { return bytes.data() + payload_offset; }
};

/// Reads and checks a checkpoint: errors name `what` and the path (cannot open, not a
/// `kind`, checksum, version, truncated header).
CheckpointFile read_checkpoint_file(const std::string& path, const char (&magic)[8],
                                    std::uint32_t version, const std::string& what,
                                    const std::string& kind);

}  // namespace neuroservo::snn::detail
