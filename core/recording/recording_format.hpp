#pragma once
// The session recording format, version 1 (".rgrec"), as docs/recording-format.md
// describes it: constants, the session header, and the limits a reader enforces before it
// trusts any length field. Encoding: recording_writer.hpp; decoding: recording_reader.hpp.
// Pure computation on bytes: the file itself is opened by drivers/ (replay) and daemon/
// (recorder) behind ByteSource / byte vectors.
#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "core/camera/camera_model.hpp"

namespace respgate::recording {

inline constexpr std::array<char, 8> kMagic = {'R', 'G', 'R', 'E', 'C', '1', '\r', '\n'};
inline constexpr std::uint32_t kSyncWord = 0x43455247;  // the bytes "G R E C" little-endian
inline constexpr int kFormatVersion = 1;
// sync (4) + type (2) + flags (2) + payload_len (4) + t_ns (8)
inline constexpr std::size_t kRecordHeaderBytes = 20;
inline constexpr std::size_t kRecordCrcBytes = 4;

enum class RecordType : std::uint16_t {
  kFrame = 1,     // u64 seq, u32 width, u32 height, w*h u16 depth, w*h u16 amplitude
  kTruth = 2,     // u64 seq, u32 n, n f32 (order of SessionHeader::truth_channels)
  kEvent = 3,     // UTF-8 JSON object with at least "kind"
  kSignals = 4,   // UTF-8 JSON object: the daemon's per-frame output
  kRawPhase = 5,  // u64 seq, u32 width, u32 height, 4 planes of w*h u16 (c0..c3)
};

// What a reader accepts before it allocates or reads anything a field asks for. A length over
// a limit is reported with its byte offset and the reader resynchronises; it never allocates
// by an unchecked field.
struct ReaderLimits {
  std::uint32_t max_header_bytes = 1u << 20;        // session header JSON
  std::uint32_t max_json_payload_bytes = 1u << 20;  // EVENT and SIGNALS
  int max_width = 4096;                             // FRAME / RAW_PHASE dimensions
  int max_height = 4096;
  std::uint32_t max_truth_values = 256;
  // Records of unknown types are skipped by their length, up to this size.
  std::uint32_t max_unknown_payload_bytes = 16u << 20;
};

struct SourceInfo {
  std::string kind = "sim";  // "sim", "usb", "replay", ...
  std::string model;
  std::string serial;
  std::string notes;
};

struct SessionHeader {
  int format_version = kFormatVersion;
  std::string created_utc;  // ISO 8601
  std::string room_id;
  SourceInfo source;
  CameraIntrinsics camera;            // width, height, fx, fy, cx, cy, k1, k2, k3, p1, p2
  float depth_unit_mm = 0.25f;        // camera.depth_unit_mm in the JSON
  std::string depth_kind = "radial";  // "radial" or "z"
  std::optional<double> modulation_hz;
  double frame_rate_hz = 20.0;
  std::vector<std::string> truth_channels;
  // What respgated ran with; each optional (other writers and older files have none: "").
  std::string software_version;
  std::string config_toml;    // the effective configuration, TOML (daemon/respgated/effective_config.hpp)
  std::string config_sha256;  // lower-case hex SHA-256 of config_toml's bytes
  // A session recorded into several files (recording.max_file_minutes): every file has the
  // session's id and its place in it, 0, 1, 2 ...; "" : a session of one file.
  std::string session_id;
  int file_index = 0;
};

// The session header as the JSON object the spec lists (keys in a fixed order, so that equal
// headers give equal bytes; doubles in the shortest form that reads back bit for bit). A
// non-finite number (JSON cannot hold it) gives nullopt, with error naming its key.
[[nodiscard]] std::optional<std::string> header_to_json(const SessionHeader& header, std::string& error);
// Parses and checks a session header (format_version 1, camera size within limits, positive
// focal lengths, depth_unit_mm > 0, depth_kind known). Required: format_version, frame_rate_hz
// and every camera key but modulation_hz (absent or null: nullopt); created_utc, room_id,
// source and truth_channels may be absent (defaults). Unknown keys are ignored. On failure
// returns nullopt and sets error to a message naming the key.
[[nodiscard]] std::optional<SessionHeader> header_from_json(const std::string& json, const ReaderLimits& limits,
                                                            std::string& error);

// CRC-32 as in zlib (zlib.crc32 in Python), continued from crc (0 to start).
[[nodiscard]] std::uint32_t crc32(const std::uint8_t* data, std::size_t size, std::uint32_t crc = 0);

[[nodiscard]] const char* record_type_name(std::uint16_t type);  // "FRAME", ..., "unknown"

}  // namespace respgate::recording
