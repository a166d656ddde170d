// Encoding of the session recording (docs/recording-format.md): every function grows
// the caller's vector by exactly one unit and writes it in place (no temporary buffers), so that
// a vector with enough capacity is never reallocated.
#include "core/recording/recording_writer.hpp"

#include <bit>
#include <cstring>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>

namespace respgate::recording {

namespace {

void put_u16(std::uint8_t* p, std::uint16_t v) {
  p[0] = static_cast<std::uint8_t>(v);
  p[1] = static_cast<std::uint8_t>(v >> 8);
}
void put_u32(std::uint8_t* p, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) p[i] = static_cast<std::uint8_t>(v >> (8 * i));
}
void put_u64(std::uint8_t* p, std::uint64_t v) {
  for (int i = 0; i < 8; ++i) p[i] = static_cast<std::uint8_t>(v >> (8 * i));
}
void put_u16_array(std::uint8_t* p, const std::uint16_t* values, std::size_t count) {
  if constexpr (std::endian::native == std::endian::little) {
    if (count > 0) std::memcpy(p, values, count * 2);
  } else {
    for (std::size_t i = 0; i < count; ++i) put_u16(p + 2 * i, values[i]);
  }
}

// Grows out by one whole record (header, payload_len bytes, CRC) and writes the record header;
// returns the offset of the record in out. The payload is written by the caller, then
// finish_record() adds the CRC.
std::size_t begin_record(Bytes& out, std::uint16_t type, std::uint16_t flags, std::int64_t t_ns,
                         std::uint32_t payload_len) {
  const std::size_t start = out.size();
  out.resize(start + kRecordHeaderBytes + payload_len + kRecordCrcBytes);
  std::uint8_t* p = out.data() + start;
  put_u32(p, kSyncWord);
  put_u16(p + 4, type);
  put_u16(p + 6, flags);
  put_u32(p + 8, payload_len);
  put_u64(p + 12, static_cast<std::uint64_t>(t_ns));
  return start;
}

void finish_record(Bytes& out, std::size_t start, std::uint32_t payload_len) {
  std::uint8_t* p = out.data() + start;
  const std::size_t covered = kRecordHeaderBytes - 4 + payload_len;  // type .. end of payload
  put_u32(p + kRecordHeaderBytes + payload_len, crc32(p + 4, covered));
}

// Checks an image record's size against the default reader limits (what a reader would refuse
// is not written) and sets payload_len (16-byte head, then bytes_per_pixel per pixel).
bool image_payload_len(const char* what, int width, int height, std::size_t bytes_per_pixel, std::uint32_t& payload_len,
                       std::string& error) {
  const ReaderLimits limits;
  if (width < 1 || height < 1 || width > limits.max_width || height > limits.max_height) {
    error = std::string(what) + ": image size " + std::to_string(width) + "x" + std::to_string(height) +
            " is outside 1x1 .. " + std::to_string(limits.max_width) + "x" + std::to_string(limits.max_height);
    return false;
  }
  const std::uint64_t len =
      16 + static_cast<std::uint64_t>(width) * static_cast<std::uint64_t>(height) * bytes_per_pixel;
  payload_len = static_cast<std::uint32_t>(len);  // <= 16 + 4096 * 4096 * 8 < 2^32
  return true;
}

bool plane_fits(const char* what, const char* plane, std::size_t size, int width, int height, std::string& error) {
  const std::size_t expected = static_cast<std::size_t>(width) * static_cast<std::size_t>(height);
  if (size == expected) return true;
  error = std::string(what) + ": " + plane + " has " + std::to_string(size) + " values, width*height is " +
          std::to_string(expected);
  return false;
}

bool append_json_record(Bytes& out, RecordType type, std::int64_t t_ns, std::string_view json, std::string& error) {
  const ReaderLimits limits;
  if (json.size() > limits.max_json_payload_bytes) {
    error = std::string(record_type_name(static_cast<std::uint16_t>(type))) + ": " + std::to_string(json.size()) +
            " bytes of JSON, over the reader limit of " + std::to_string(limits.max_json_payload_bytes);
    return false;
  }
  const auto len = static_cast<std::uint32_t>(json.size());
  const std::size_t start = begin_record(out, static_cast<std::uint16_t>(type), 0, t_ns, len);
  if (len > 0) std::memcpy(out.data() + start + kRecordHeaderBytes, json.data(), len);
  finish_record(out, start, len);
  return true;
}

}  // namespace

bool append_file_header(Bytes& out, const SessionHeader& header, std::string& error) {
  const std::optional<std::string> json = header_to_json(header, error);
  if (!json) return false;
  const ReaderLimits limits;
  if (json->size() > limits.max_header_bytes) {
    error = "session header: " + std::to_string(json->size()) + " bytes of JSON, over the reader limit of " +
            std::to_string(limits.max_header_bytes);
    return false;
  }
  const auto len = static_cast<std::uint32_t>(json->size());
  const std::size_t start = out.size();
  out.resize(start + kMagic.size() + 4 + len + 4);
  std::uint8_t* p = out.data() + start;
  std::memcpy(p, kMagic.data(), kMagic.size());
  put_u32(p + 8, len);
  std::memcpy(p + 12, json->data(), len);
  put_u32(p + 12 + len, crc32(p + 12, len));
  return true;
}

bool append_frame(Bytes& out, const Frame& frame, std::string& error) {
  std::uint32_t len = 0;
  if (!image_payload_len("FRAME", frame.width, frame.height, 4, len, error) ||
      !plane_fits("FRAME", "depth", frame.depth.size(), frame.width, frame.height, error) ||
      !plane_fits("FRAME", "amplitude", frame.amplitude.size(), frame.width, frame.height, error))
    return false;
  const std::size_t n = frame.depth.size();
  const std::size_t start = begin_record(out, static_cast<std::uint16_t>(RecordType::kFrame), 0, frame.capture_ns, len);
  std::uint8_t* p = out.data() + start + kRecordHeaderBytes;
  put_u64(p, frame.seq);
  put_u32(p + 8, static_cast<std::uint32_t>(frame.width));
  put_u32(p + 12, static_cast<std::uint32_t>(frame.height));
  put_u16_array(p + 16, frame.depth.data(), n);
  put_u16_array(p + 16 + 2 * n, frame.amplitude.data(), n);
  finish_record(out, start, len);
  return true;
}

bool append_truth(Bytes& out, const Frame& frame, std::string& error) {
  if (frame.truth_count < 0 || frame.truth_count > kMaxTruthChannels) {
    error = "TRUTH: truth_count " + std::to_string(frame.truth_count) + " is outside 0 .. " +
            std::to_string(kMaxTruthChannels);
    return false;
  }
  return append_truth(out, frame.seq, frame.capture_ns, frame.truth.data(),
                      static_cast<std::uint32_t>(frame.truth_count), error);
}

bool append_truth(Bytes& out, std::uint64_t seq, std::int64_t t_ns, const float* values, std::uint32_t count,
                  std::string& error) {
  const ReaderLimits limits;
  if (count > limits.max_truth_values) {
    error = "TRUTH: " + std::to_string(count) + " values, over the reader limit of " +
            std::to_string(limits.max_truth_values);
    return false;
  }
  if (count > 0 && values == nullptr) {
    error = "TRUTH: " + std::to_string(count) + " values announced, none given";
    return false;
  }
  const std::uint32_t len = 12 + 4 * count;
  const std::size_t start = begin_record(out, static_cast<std::uint16_t>(RecordType::kTruth), 0, t_ns, len);
  std::uint8_t* p = out.data() + start + kRecordHeaderBytes;
  put_u64(p, seq);
  put_u32(p + 8, count);
  for (std::uint32_t i = 0; i < count; ++i) put_u32(p + 12 + 4 * i, std::bit_cast<std::uint32_t>(values[i]));
  finish_record(out, start, len);
  return true;
}

bool append_event(Bytes& out, std::int64_t t_ns, std::string_view json, std::string& error) {
  return append_json_record(out, RecordType::kEvent, t_ns, json, error);
}

bool append_signals(Bytes& out, std::int64_t t_ns, std::string_view json, std::string& error) {
  return append_json_record(out, RecordType::kSignals, t_ns, json, error);
}

bool append_raw_phase(Bytes& out, const RawPhaseFrame& raw, std::string& error) {
  std::uint32_t len = 0;
  if (!image_payload_len("RAW_PHASE", raw.width, raw.height, 8, len, error)) return false;
  for (const auto& plane : raw.samples)
    if (!plane_fits("RAW_PHASE", "a sample plane", plane.size(), raw.width, raw.height, error)) return false;
  const std::size_t n = raw.samples[0].size();
  const std::size_t start =
      begin_record(out, static_cast<std::uint16_t>(RecordType::kRawPhase), 0, raw.capture_ns, len);
  std::uint8_t* p = out.data() + start + kRecordHeaderBytes;
  put_u64(p, raw.seq);
  put_u32(p + 8, static_cast<std::uint32_t>(raw.width));
  put_u32(p + 12, static_cast<std::uint32_t>(raw.height));
  for (std::size_t k = 0; k < 4; ++k) put_u16_array(p + 16 + 2 * n * k, raw.samples[k].data(), n);
  finish_record(out, start, len);
  return true;
}

void append_record(Bytes& out, std::uint16_t type, std::uint16_t flags, std::int64_t t_ns, const std::uint8_t* payload,
                   std::uint32_t payload_len) {
  if (payload_len > 0 && payload == nullptr) throw std::invalid_argument("append_record: no payload");
  const std::size_t start = begin_record(out, type, flags, t_ns, payload_len);
  if (payload_len > 0) std::memcpy(out.data() + start + kRecordHeaderBytes, payload, payload_len);
  finish_record(out, start, payload_len);
}

}  // namespace respgate::recording
