#pragma once
// Shared by the recording tests: a known session header, pattern frames, a small file with
// every record type, and a reader loop that keeps copies of what it read.
#include <algorithm>
#include <bit>
#include <cstdint>
#include <cstring>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <catch2/catch.hpp>

#include "core/recording/recording_reader.hpp"
#include "core/recording/recording_writer.hpp"

namespace respgate::recording::test {

// Returns at most chunk bytes per read (exercises the reader's window on every boundary), and
// remembers the largest read asked for (the reader's buffer room: how much it allocated).
class ChunkedByteSource final : public ByteSource {
 public:
  ChunkedByteSource(std::span<const std::uint8_t> bytes, std::size_t chunk) : bytes_(bytes), chunk_(chunk) {}
  std::size_t read(std::uint8_t* dst, std::size_t size) override {
    largest_request = std::max(largest_request, size);
    const std::size_t n = std::min({size, chunk_, bytes_.size() - position_});
    if (n > 0) std::memcpy(dst, bytes_.data() + position_, n);
    position_ += n;
    return n;
  }
  std::size_t largest_request = 0;

 private:
  std::span<const std::uint8_t> bytes_;
  std::size_t chunk_;
  std::size_t position_ = 0;
};

inline SessionHeader test_header() {
  SessionHeader h;
  h.created_utc = "2024-05-01T12:34:56.789Z";
  h.room_id = "room-3";
  h.source = {"sim", "phantom-2", "SN-0042", "recording test"};
  h.camera.width = 6;
  h.camera.height = 4;
  h.camera.fx = 0x1.13456789abcdfp+8;  // doubles that need all 17 digits
  h.camera.fy = 275.0 / 3.0 * 3.0 + 1e-13;
  h.camera.cx = 2.5000000000000004;
  h.camera.cy = 1.4999999999999998;
  h.camera.k1 = -0.12345678901234567;
  h.camera.k2 = 1e-300;
  h.camera.k3 = -0.0;
  h.camera.p1 = 5e-324;  // the smallest subnormal
  h.camera.p2 = -2.2250738585072014e-308;
  h.depth_unit_mm = 0.1f;  // not exact in decimal
  h.depth_kind = "radial";
  h.modulation_hz = 20e6 + 0.1;
  h.frame_rate_hz = 30000.0 / 1001.0;
  h.truth_channels = {"thorax.displacement_mm", "abdomen.volume_ml", "phase"};
  return h;
}

inline std::uint16_t depth_pattern(std::uint32_t i, std::uint64_t seq) {
  return static_cast<std::uint16_t>((i * 40503u + static_cast<std::uint32_t>(seq) * 977u) & 0xFFFFu);
}
inline std::uint16_t amplitude_pattern(std::uint32_t i, std::uint64_t seq) {
  return static_cast<std::uint16_t>(((i * 7919u + static_cast<std::uint32_t>(seq) * 31u) ^ 0xA5A5u) & 0xFFFFu);
}
inline std::uint16_t raw_pattern(std::uint32_t k, std::uint32_t i, std::uint64_t seq) {
  return static_cast<std::uint16_t>((k * 16411u + i * 2731u + 40000u + static_cast<std::uint32_t>(seq)) & 0xFFFFu);
}

inline Frame pattern_frame(std::uint64_t seq, std::int64_t t_ns, int w, int h) {
  Frame f;
  f.seq = seq;
  f.capture_ns = t_ns;
  f.resize(w, h);
  for (std::uint32_t i = 0; i < f.pixel_count(); ++i) {
    f.depth[i] = depth_pattern(i, seq);
    f.amplitude[i] = amplitude_pattern(i, seq);
  }
  f.truth_count = 3;
  f.truth[0] = 0.1f * static_cast<float>(seq % 7);
  f.truth[1] = -2.5e-3f;
  f.truth[2] = 0.75f;
  return f;
}

inline RawPhaseFrame pattern_raw(std::uint64_t seq, std::int64_t t_ns, int w, int h) {
  RawPhaseFrame r;
  r.seq = seq;
  r.capture_ns = t_ns;
  r.resize(w, h);
  for (std::uint32_t k = 0; k < 4; ++k) {
    for (std::uint32_t i = 0; i < r.pixel_count(); ++i) r.samples[k][i] = raw_pattern(k, i, seq);
  }
  return r;
}

// The writer, for records a test knows to be valid: a refusal fails the test with the writer's
// message.
inline void require_written(bool written, const std::string& error) {
  INFO(error);
  REQUIRE(written);
}
inline void must_append_file_header(Bytes& out, const SessionHeader& header) {
  std::string error;
  require_written(append_file_header(out, header, error), error);
}
inline void must_append_frame(Bytes& out, const Frame& frame) {
  std::string error;
  require_written(append_frame(out, frame, error), error);
}
inline void must_append_truth(Bytes& out, const Frame& frame) {
  std::string error;
  require_written(append_truth(out, frame, error), error);
}
inline void must_append_truth(Bytes& out, std::uint64_t seq, std::int64_t t_ns, const float* values,
                              std::uint32_t count) {
  std::string error;
  require_written(append_truth(out, seq, t_ns, values, count, error), error);
}
inline void must_append_event(Bytes& out, std::int64_t t_ns, std::string_view json) {
  std::string error;
  require_written(append_event(out, t_ns, json, error), error);
}
inline void must_append_signals(Bytes& out, std::int64_t t_ns, std::string_view json) {
  std::string error;
  require_written(append_signals(out, t_ns, json, error), error);
}
inline void must_append_raw_phase(Bytes& out, const RawPhaseFrame& raw) {
  std::string error;
  require_written(append_raw_phase(out, raw, error), error);
}
// The session header's JSON, for a header a test knows to be valid.
inline std::string must_header_json(const SessionHeader& header) {
  std::string error;
  const std::optional<std::string> json = header_to_json(header, error);
  require_written(json.has_value(), error);
  return *json;
}

// One record as the writer placed it.
struct Placed {
  std::size_t offset = 0, size = 0;
  std::uint16_t type = 0;
};

// Header, then FRAME, TRUTH, EVENT, SIGNALS, RAW_PHASE, an unknown type (77), FRAME, TRUTH.
struct SmallFile {
  Bytes bytes;
  std::size_t header_size = 0;
  std::vector<Placed> records;
};

inline SmallFile small_file(int w = 3, int h = 2) {
  SmallFile file;
  SessionHeader header = test_header();
  header.camera.width = w;
  header.camera.height = h;
  must_append_file_header(file.bytes, header);
  file.header_size = file.bytes.size();
  auto place = [&](std::uint16_t type, auto&& append) {
    const std::size_t before = file.bytes.size();
    append();
    file.records.push_back({before, file.bytes.size() - before, type});
  };
  const Frame f1 = pattern_frame(7, -5'000'000'000, w, h);  // t_ns origin is free: negative is fine
  const Frame f2 = pattern_frame(8, -4'966'666'667, w, h);
  const std::uint8_t unknown[] = {1, 2, 3, 0xff, 0, 'x'};
  place(1, [&] { must_append_frame(file.bytes, f1); });
  place(2, [&] { must_append_truth(file.bytes, f1); });
  place(3, [&] { must_append_event(file.bytes, -4'990'000'000, R"({"kind":"cough","note":"strong"})"); });
  place(4, [&] { must_append_signals(file.bytes, -4'980'000'000, R"({"seq":7,"gate":true,"signal_mm":1.25})"); });
  place(5, [&] { must_append_raw_phase(file.bytes, pattern_raw(7, -4'975'000'000, w, h)); });
  place(77, [&] { append_record(file.bytes, 77, 0, -4'970'000'000, unknown, sizeof unknown); });
  place(1, [&] { must_append_frame(file.bytes, f2); });
  place(2, [&] { must_append_truth(file.bytes, f2); });
  return file;
}

struct ReadRecord {
  std::uint64_t offset = 0;
  std::uint16_t type = 0;
  std::int64_t t_ns = 0;
  std::vector<std::uint8_t> payload;
  bool operator==(const ReadRecord&) const = default;
};

struct ReadResult {
  bool opened = false;
  std::string error;
  SessionHeader header;
  std::vector<ReadRecord> records;
  std::vector<ReadIssue> issues;
  std::uint64_t skipped = 0;
};

inline ReadResult read_from(ByteSource& source, const ReaderLimits& limits = {}) {
  ReadResult result;
  RecordingReader reader(source, limits);
  result.opened = reader.open();
  result.error = reader.error();
  result.header = reader.header();
  RecordView view;
  while (reader.next(view)) {
    result.records.push_back({view.offset, view.type, view.t_ns, {view.payload.begin(), view.payload.end()}});
  }
  result.issues = reader.issues();
  result.skipped = reader.records_skipped();
  return result;
}

// chunk 0: a MemoryByteSource.
inline ReadResult read_all(std::span<const std::uint8_t> bytes, std::size_t chunk = 0,
                           const ReaderLimits& limits = {}) {
  if (chunk == 0) {
    MemoryByteSource source(bytes);
    return read_from(source, limits);
  }
  ChunkedByteSource source(bytes, chunk);
  return read_from(source, limits);
}

// The records of the file as written (what a perfect reader returns).
inline std::vector<ReadRecord> expected_records(const SmallFile& file) {
  std::vector<ReadRecord> out;
  for (const Placed& r : file.records) {
    const std::uint8_t* p = file.bytes.data() + r.offset;
    std::int64_t t_ns = 0;
    std::memcpy(&t_ns, p + 12, 8);
    out.push_back({r.offset, r.type, t_ns, {p + kRecordHeaderBytes, p + r.size - kRecordCrcBytes}});
  }
  return out;
}

// Number of times the sync word occurs in bytes (from offset on).
inline std::size_t count_sync(std::span<const std::uint8_t> bytes, std::size_t from = 0) {
  std::size_t n = 0;
  for (std::size_t i = from; i + 4 <= bytes.size(); ++i) n += std::memcmp(bytes.data() + i, "GREC", 4) == 0;
  return n;
}

// Field by field, doubles bit for bit.
inline bool same_bits(double a, double b) { return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b); }

inline void check_same_header(const SessionHeader& a, const SessionHeader& b) {
  CHECK(a.format_version == b.format_version);
  CHECK(a.created_utc == b.created_utc);
  CHECK(a.room_id == b.room_id);
  CHECK(a.source.kind == b.source.kind);
  CHECK(a.source.model == b.source.model);
  CHECK(a.source.serial == b.source.serial);
  CHECK(a.source.notes == b.source.notes);
  CHECK(a.camera.width == b.camera.width);
  CHECK(a.camera.height == b.camera.height);
  CHECK(same_bits(a.camera.fx, b.camera.fx));
  CHECK(same_bits(a.camera.fy, b.camera.fy));
  CHECK(same_bits(a.camera.cx, b.camera.cx));
  CHECK(same_bits(a.camera.cy, b.camera.cy));
  CHECK(same_bits(a.camera.k1, b.camera.k1));
  CHECK(same_bits(a.camera.k2, b.camera.k2));
  CHECK(same_bits(a.camera.k3, b.camera.k3));
  CHECK(same_bits(a.camera.p1, b.camera.p1));
  CHECK(same_bits(a.camera.p2, b.camera.p2));
  CHECK(std::bit_cast<std::uint32_t>(a.depth_unit_mm) == std::bit_cast<std::uint32_t>(b.depth_unit_mm));
  CHECK(a.depth_kind == b.depth_kind);
  REQUIRE(a.modulation_hz.has_value() == b.modulation_hz.has_value());
  if (a.modulation_hz) CHECK(same_bits(*a.modulation_hz, *b.modulation_hz));
  CHECK(same_bits(a.frame_rate_hz, b.frame_rate_hz));
  CHECK(a.truth_channels == b.truth_channels);
}

}  // namespace respgate::recording::test
