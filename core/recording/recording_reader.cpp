// Decoding of the session recording (docs/recording-format.md), record by record,
// robust against truncation, corruption and garbage: see recording_reader.hpp.
//
// The buffer is a window over the source: buffer_[begin_, end_) holds the file bytes from
// buffer_offset_ + begin_ on. fill(n) makes n bytes available from begin_, moving the window's
// bytes to the front and growing the buffer only when it is full and more bytes are needed. It
// grows at most geometrically, as bytes actually arrive, so that a length field (checked
// against the limits, but possibly lying about a file that ends early) never allocates more
// than about twice the bytes the source really delivered.
#include "core/recording/recording_reader.hpp"

#include <algorithm>
#include <bit>
#include <cinttypes>
#include <cstdio>
#include <cstring>

namespace respgate::recording {

namespace {

constexpr std::size_t kMinBuffer = 64 * 1024;
constexpr std::uint8_t kSyncBytes[4] = {'G', 'R', 'E', 'C'};
static_assert(kSyncWord ==
              (std::uint32_t{'G'} | std::uint32_t{'R'} << 8 | std::uint32_t{'E'} << 16 | std::uint32_t{'C'} << 24));
constexpr std::size_t kImageHeadBytes = 16;  // u64 seq, u32 width, u32 height
constexpr std::size_t kTruthHeadBytes = 12;  // u64 seq, u32 n

std::uint16_t get_u16(const std::uint8_t* p) { return static_cast<std::uint16_t>(p[0] | (p[1] << 8)); }
std::uint32_t get_u32(const std::uint8_t* p) {
  return std::uint32_t{p[0]} | std::uint32_t{p[1]} << 8 | std::uint32_t{p[2]} << 16 | std::uint32_t{p[3]} << 24;
}
std::uint64_t get_u64(const std::uint8_t* p) { return std::uint64_t{get_u32(p)} | std::uint64_t{get_u32(p + 4)} << 32; }
void get_u16_array(const std::uint8_t* p, std::uint16_t* values, std::size_t count) {
  if constexpr (std::endian::native == std::endian::little) {
    if (count > 0) std::memcpy(values, p, count * 2);
  } else {
    for (std::size_t i = 0; i < count; ++i) values[i] = get_u16(p + 2 * i);
  }
}

std::string hex32(std::uint32_t v) {
  char text[16];
  std::snprintf(text, sizeof text, "0x%08" PRIx32, v);
  return text;
}

std::string type_text(std::uint16_t type) {
  const char* name = record_type_name(type);
  if (std::strcmp(name, "unknown") != 0) return name;
  return "unknown " + std::to_string(type);
}

std::uint64_t limit_of(int limit) { return limit > 0 ? static_cast<std::uint64_t>(limit) : 0; }

std::uint32_t truth_limit(const ReaderLimits& limits) {
  return std::min<std::uint32_t>(limits.max_truth_values, static_cast<std::uint32_t>(TruthValues{}.values.size()));
}

std::size_t bytes_per_pixel(std::uint16_t type) {
  return type == static_cast<std::uint16_t>(RecordType::kRawPhase) ? 8 : 4;
}

// The largest payload a record of this type may have under the limits.
std::uint64_t max_payload(std::uint16_t type, const ReaderLimits& limits) {
  switch (type) {
    case static_cast<std::uint16_t>(RecordType::kFrame):
    case static_cast<std::uint16_t>(RecordType::kRawPhase):
      return kImageHeadBytes + limit_of(limits.max_width) * limit_of(limits.max_height) * bytes_per_pixel(type);
    case static_cast<std::uint16_t>(RecordType::kTruth):
      return kTruthHeadBytes + 4 * std::uint64_t{truth_limit(limits)};
    case static_cast<std::uint16_t>(RecordType::kEvent):
    case static_cast<std::uint16_t>(RecordType::kSignals): return limits.max_json_payload_bytes;
    default: return limits.max_unknown_payload_bytes;
  }
}

// The fixed head a payload of this type needs before its length can be checked.
std::size_t min_payload(std::uint16_t type) {
  switch (type) {
    case static_cast<std::uint16_t>(RecordType::kFrame):
    case static_cast<std::uint16_t>(RecordType::kRawPhase): return kImageHeadBytes;
    case static_cast<std::uint16_t>(RecordType::kTruth): return kTruthHeadBytes;
    default: return 0;
  }
}

// Checks payload_len against the fields of the payload's head (min_payload(type) bytes at
// head). Empty when they agree.
std::string check_payload_head(std::uint16_t type, const std::uint8_t* head, std::uint64_t payload_len,
                               const ReaderLimits& limits) {
  switch (type) {
    case static_cast<std::uint16_t>(RecordType::kFrame):
    case static_cast<std::uint16_t>(RecordType::kRawPhase): {
      const std::uint32_t width = get_u32(head + 8), height = get_u32(head + 12);
      if (width < 1 || height < 1 || width > limit_of(limits.max_width) || height > limit_of(limits.max_height)) {
        return type_text(type) + " size " + std::to_string(width) + "x" + std::to_string(height) +
               " is outside 1x1 .. " + std::to_string(limits.max_width) + "x" + std::to_string(limits.max_height);
      }
      const std::uint64_t expected = kImageHeadBytes + std::uint64_t{width} * height * bytes_per_pixel(type);
      if (payload_len != expected) {
        return "payload_len " + std::to_string(payload_len) + " does not match " + type_text(type) + " size " +
               std::to_string(width) + "x" + std::to_string(height) + " (expected " + std::to_string(expected) + ")";
      }
      return {};
    }
    case static_cast<std::uint16_t>(RecordType::kTruth): {
      const std::uint32_t n = get_u32(head + 8);
      if (n > truth_limit(limits)) {
        return "TRUTH n = " + std::to_string(n) + " is over the limit of " + std::to_string(truth_limit(limits));
      }
      const std::uint64_t expected = kTruthHeadBytes + 4 * std::uint64_t{n};
      if (payload_len != expected) {
        return "payload_len " + std::to_string(payload_len) + " does not match TRUTH n = " + std::to_string(n) +
               " (expected " + std::to_string(expected) + ")";
      }
      return {};
    }
    default: return {};
  }
}

// Common checks of the decoders: the record's type, then its length against its own fields.
bool check_for_decode(const RecordView& record, RecordType type, const ReaderLimits& limits, std::string& error) {
  const auto t = static_cast<std::uint16_t>(type);
  if (record.type != t) {
    error = "record type " + type_text(record.type) + " is not " + record_type_name(t);
    return false;
  }
  if (record.payload.size() < min_payload(t)) {
    error = "payload_len " + std::to_string(record.payload.size()) + " is too short for " + record_type_name(t);
    return false;
  }
  error = check_payload_head(t, record.payload.data(), record.payload.size(), limits);
  return error.empty();
}

}  // namespace

std::size_t MemoryByteSource::read(std::uint8_t* dst, std::size_t size) {
  const std::size_t n = std::min(size, bytes_.size() - position_);
  if (n > 0) std::memcpy(dst, bytes_.data() + position_, n);
  position_ += n;
  return n;
}

RecordingReader::RecordingReader(ByteSource& source, ReaderLimits limits) : source_(source), limits_(limits) {}

bool RecordingReader::fill(std::size_t bytes) {
  if (end_ - begin_ >= bytes) return true;
  if (begin_ > 0) {  // move the window to the front of the buffer
    if (end_ > begin_) std::memmove(buffer_.data(), buffer_.data() + begin_, end_ - begin_);
    buffer_offset_ += begin_;
    end_ -= begin_;
    begin_ = 0;
  }
  while (end_ < bytes) {
    if (source_ended_) return false;
    if (end_ == buffer_.size()) {
      const std::size_t wanted = std::max(bytes, kMinBuffer);
      buffer_.resize(std::min(wanted, std::max(2 * buffer_.size(), kMinBuffer)));
    }
    const std::size_t room = buffer_.size() - end_;
    const std::size_t got = source_.read(buffer_.data() + end_, room);
    if (got == 0) {
      source_ended_ = true;
      return false;
    }
    end_ += std::min(got, room);
  }
  return true;
}

void RecordingReader::report(std::uint64_t offset, std::string message) {
  ++issues_reported_;
  ReadIssue issue{offset, std::move(message)};
  if (on_issue_) {
    on_issue_(issue);
  } else if (issues_.size() < kMaxStoredIssues) {
    issues_.push_back(std::move(issue));
  }
}

bool RecordingReader::seek_sync(std::size_t skip) {
  begin_ += std::min(skip, end_ - begin_);
  for (;;) {
    const std::uint8_t* base = buffer_.data();
    std::size_t i = begin_;
    while (end_ - i >= 4) {
      const void* g = std::memchr(base + i, kSyncBytes[0], end_ - i - 3);
      if (g == nullptr) {
        i = end_ - 3;
        break;
      }
      i = static_cast<std::size_t>(static_cast<const std::uint8_t*>(g) - base);
      if (std::memcmp(base + i, kSyncBytes, 4) == 0) {
        begin_ = i;
        return true;
      }
      ++i;
    }
    begin_ = i;  // keep the last (up to 3) bytes: a sync word may start there
    if (!fill(4)) {
      begin_ = end_;
      return false;
    }
  }
}

bool RecordingReader::open() {
  if (opened_) return true;
  if (!error_.empty()) return false;
  if (!fill(kMagic.size())) {
    error_ = "not a recording: " + std::to_string(end_ - begin_) + " bytes at offset 0, shorter than the magic";
    return false;
  }
  const std::uint8_t* p = buffer_.data() + begin_;
  if (std::memcmp(p, kMagic.data(), kMagic.size()) != 0) {
    if (std::memcmp(p, kMagic.data(), 5) == 0 && p[5] != kMagic[5]) {
      std::string magic;
      for (std::size_t i = 0; i < kMagic.size(); ++i) {
        const char c = static_cast<char>(p[i]);
        magic += c == '\r'              ? std::string("\\r")
                 : c == '\n'            ? std::string("\\n")
                 : (c >= 32 && c < 127) ? std::string(1, c)
                                        : std::string("?");
      }
      error_ = "unsupported format version: magic \"" + magic + "\" at offset 0 (this reader reads \"RGREC1\\r\\n\")";
    } else {
      error_ = "bad magic at offset 0: not a respgate recording (expected \"RGREC1\\r\\n\")";
    }
    return false;
  }
  if (!fill(12)) {
    error_ = "file cut off at offset 8, inside header_len";
    return false;
  }
  const std::uint32_t len = get_u32(buffer_.data() + begin_ + 8);
  if (len > limits_.max_header_bytes) {
    error_ = "session header_len " + std::to_string(len) + " at offset 8 is over the limit of " +
             std::to_string(limits_.max_header_bytes) + " bytes";
    return false;
  }
  const std::size_t total = 12 + std::size_t{len} + 4;
  if (!fill(total)) {
    error_ = "file cut off inside the session header at offset 12 (" + std::to_string(end_ - begin_ - 12) + " of " +
             std::to_string(len + 4) + " bytes of JSON and CRC present)";
    return false;
  }
  p = buffer_.data() + begin_;
  const std::uint32_t stored = get_u32(p + 12 + len), computed = crc32(p + 12, len);
  if (stored != computed) {
    error_ = "session header CRC mismatch at offset " + std::to_string(12 + std::uint64_t{len}) + " (stored " +
             hex32(stored) + ", computed " + hex32(computed) + ")";
    return false;
  }
  std::string problem;
  auto header = header_from_json(std::string(reinterpret_cast<const char*>(p + 12), len), limits_, problem);
  if (!header) {
    error_ = "session header at offset 12: " + problem;
    return false;
  }
  header_ = std::move(*header);
  begin_ += total;
  opened_ = true;
  at_boundary_ = true;
  return true;
}

bool RecordingReader::next(RecordView& out) {
  if (!opened_) return false;
  for (;;) {
    if (!fill(4)) {  // the end of the data, or fewer than 4 bytes before it
      const std::size_t left = end_ - begin_;
      if (left == 0) return false;
      if (at_boundary_) {
        if (std::memcmp(buffer_.data() + begin_, kSyncBytes, left) == 0) {
          ++records_skipped_;
          report(position(), "record cut off at the end of the data (" + std::to_string(left) + " of its " +
                                 std::to_string(kRecordHeaderBytes) + " header bytes present)");
        } else {
          report(position(), std::to_string(left) + " bytes of garbage at the end of the data");
        }
      }
      begin_ = end_;
      at_boundary_ = false;
      return false;
    }

    const std::uint64_t offset = position();
    if (std::memcmp(buffer_.data() + begin_, kSyncBytes, 4) != 0) {
      // Garbage: reported once per run where a record should have started; after a bad record
      // the skipped bytes are part of that record's report.
      const bool after_good = at_boundary_;
      at_boundary_ = false;
      const bool found = seek_sync(1);
      if (after_good) {
        report(offset, std::to_string(position() - offset) + " bytes of garbage " +
                           (found ? "before the next sync word" : "without a sync word up to the end of the data"));
      }
      if (!found) return false;
      continue;
    }

    std::string problem;
    if (read_record(offset, out, problem)) return true;

    // A bad record: skip its sync word and resynchronise on the next one.
    ++records_skipped_;
    at_boundary_ = false;
    const bool found = seek_sync(1);
    const std::uint64_t skipped = position() - offset;
    report(offset,
           problem + (found ? "; resynchronised " + std::to_string(skipped) + " bytes later"
                            : "; no sync word in the " + std::to_string(skipped) + " bytes to the end of the data"));
    if (!found) return false;
  }
}

bool RecordingReader::read_record(std::uint64_t offset, RecordView& out, std::string& problem) {
  const auto cut_off = [&](std::uint16_t type, std::uint32_t payload_len, std::size_t total) {
    problem = "record cut off at the end of the data (type " + type_text(type) + ", payload_len " +
              std::to_string(payload_len) + ": " + std::to_string(end_ - begin_) + " of " + std::to_string(total) +
              " bytes present)";
    return false;
  };
  if (!fill(kRecordHeaderBytes)) {
    problem = "record cut off at the end of the data (" + std::to_string(end_ - begin_) + " of its " +
              std::to_string(kRecordHeaderBytes) + " header bytes present)";
    return false;
  }
  const std::uint8_t* h = buffer_.data() + begin_;
  const std::uint16_t type = get_u16(h + 4);
  const std::uint16_t flags = get_u16(h + 6);
  const std::uint32_t payload_len = get_u32(h + 8);
  const auto t_ns = static_cast<std::int64_t>(get_u64(h + 12));
  const std::size_t head = min_payload(type);
  const std::uint64_t max_len = max_payload(type, limits_);
  const std::size_t total = kRecordHeaderBytes + std::size_t{payload_len} + kRecordCrcBytes;
  if (flags != 0) {
    char text[8];
    std::snprintf(text, sizeof text, "0x%04x", static_cast<unsigned>(flags));
    problem = std::string("record flags ") + text + " are not 0 (type " + type_text(type) + ")";
    return false;
  }
  if (payload_len < head) {
    problem = "payload_len " + std::to_string(payload_len) + " is too short for " + type_text(type) + " (at least " +
              std::to_string(head) + ")";
    return false;
  }
  if (payload_len > max_len) {
    problem = "payload_len " + std::to_string(payload_len) + " of a " + type_text(type) +
              " record is over the limit of " + std::to_string(max_len) + " bytes";
    return false;
  }
  // Only a length that agrees with the payload's own fields is read in full.
  if (!fill(kRecordHeaderBytes + head)) return cut_off(type, payload_len, total);
  problem = check_payload_head(type, buffer_.data() + begin_ + kRecordHeaderBytes, payload_len, limits_);
  if (!problem.empty()) return false;
  if (!fill(total)) return cut_off(type, payload_len, total);
  h = buffer_.data() + begin_;  // fill() may have moved the window
  const std::uint32_t stored = get_u32(h + kRecordHeaderBytes + payload_len);
  const std::uint32_t computed = crc32(h + 4, kRecordHeaderBytes - 4 + std::size_t{payload_len});
  if (stored != computed) {
    problem = "record CRC mismatch (type " + type_text(type) + ", payload_len " + std::to_string(payload_len) +
              ": stored " + hex32(stored) + ", computed " + hex32(computed) + ")";
    return false;
  }
  out.offset = offset;
  out.type = type;
  out.flags = flags;
  out.t_ns = t_ns;
  out.payload = std::span<const std::uint8_t>(h + kRecordHeaderBytes, payload_len);
  begin_ += total;
  at_boundary_ = true;
  ++records_read_;
  return true;
}

bool decode_frame(const RecordView& record, const ReaderLimits& limits, float depth_unit_mm, Frame& out,
                  std::string& error) {
  if (!check_for_decode(record, RecordType::kFrame, limits, error)) return false;
  const std::uint8_t* p = record.payload.data();
  out.seq = get_u64(p);
  out.capture_ns = record.t_ns;
  out.resize(static_cast<int>(get_u32(p + 8)), static_cast<int>(get_u32(p + 12)));
  out.depth_unit_mm = depth_unit_mm;
  const std::size_t n = out.pixel_count();
  get_u16_array(p + kImageHeadBytes, out.depth.data(), n);
  get_u16_array(p + kImageHeadBytes + 2 * n, out.amplitude.data(), n);
  out.truth_count = 0;
  return true;
}

bool decode_truth(const RecordView& record, const ReaderLimits& limits, TruthValues& out, std::string& error) {
  if (!check_for_decode(record, RecordType::kTruth, limits, error)) return false;
  const std::uint8_t* p = record.payload.data();
  out.seq = get_u64(p);
  out.count = get_u32(p + 8);
  for (std::uint32_t i = 0; i < out.count; ++i)
    out.values[i] = std::bit_cast<float>(get_u32(p + kTruthHeadBytes + 4 * i));
  std::fill(out.values.begin() + out.count, out.values.end(), 0.0f);
  return true;
}

bool decode_raw_phase(const RecordView& record, const ReaderLimits& limits, RawPhaseFrame& out, std::string& error) {
  if (!check_for_decode(record, RecordType::kRawPhase, limits, error)) return false;
  const std::uint8_t* p = record.payload.data();
  out.seq = get_u64(p);
  out.capture_ns = record.t_ns;
  out.resize(static_cast<int>(get_u32(p + 8)), static_cast<int>(get_u32(p + 12)));
  const std::size_t n = out.pixel_count();
  for (std::size_t k = 0; k < 4; ++k) get_u16_array(p + kImageHeadBytes + 2 * n * k, out.samples[k].data(), n);
  return true;
}

std::string_view payload_text(const RecordView& record) {
  return {reinterpret_cast<const char*>(record.payload.data()), record.payload.size()};
}

}  // namespace respgate::recording
