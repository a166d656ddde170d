// libFuzzer target of the recording reader (core/recording/recording_reader.hpp): any bytes as a
// .rgrec file. Besides the sanitizers' checks (ASan, UBSan) it checks what the reader promises:
// - it terminates: next() is called at most once per input byte (+2) before it says the end;
// - it never reports more records than the bytes allow, each record it returns is really in
//   the input (at its offset, with its sync word and a right CRC), in order, without overlap;
// - a record the reader accepts decodes (the reader's length checks are the decoders');
// - the result does not depend on how the source delivers the bytes (whole, or in chunks of
//   1..16 bytes), nor do the issues (offsets and messages);
// - no allocation is sized by an unchecked field: run with -malloc_limit_mb (tests/fuzz/run_fuzz.sh).
// Two sets of limits: the defaults, and small ones that inputs of a few KiB can exceed.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "core/recording/recording_reader.hpp"

using namespace respgate;
using namespace respgate::recording;

namespace {

[[noreturn]] void fail(const char* what) {
  std::fprintf(stderr, "fuzz_recording_reader: %s\n", what);
  std::abort();
}
void check(bool ok, const char* what) {
  if (!ok) fail(what);
}

// Delivers the bytes in chunks of 1..16 bytes (a pseudo-random sequence seeded by the input size).
class TrickleSource final : public ByteSource {
 public:
  TrickleSource(const std::uint8_t* data, std::size_t size)
      : data_(data), size_(size), state_(size * 2654435761u + 1) {}
  std::size_t read(std::uint8_t* dst, std::size_t want) override {
    state_ = state_ * 6364136223846793005ull + 1442695040888963407ull;
    const std::size_t chunk = 1 + (state_ >> 60);
    const std::size_t n = std::min({want, chunk, size_ - position_});
    if (n > 0) std::memcpy(dst, data_ + position_, n);
    position_ += n;
    return n;
  }

 private:
  const std::uint8_t* data_;
  std::size_t size_;
  std::size_t position_ = 0;
  std::uint64_t state_;
};

struct Outcome {
  bool opened = false;
  std::string error;
  std::vector<std::uint64_t> records;  // offset, type, payload size per record
  std::vector<std::string> issues;     // offset: message
  bool operator==(const Outcome&) const = default;
};

std::uint32_t le32(const std::uint8_t* p) {
  return std::uint32_t{p[0]} | std::uint32_t{p[1]} << 8 | std::uint32_t{p[2]} << 16 | std::uint32_t{p[3]} << 24;
}

Outcome run(ByteSource& source, const ReaderLimits& limits, const std::uint8_t* data, std::size_t size) {
  Outcome outcome;
  RecordingReader reader(source, limits);
  reader.set_issue_handler([&](const ReadIssue& issue) {
    check(issue.offset <= size, "an issue beyond the end of the input");
    check(!issue.message.empty(), "an issue without a message");
    outcome.issues.push_back(std::to_string(issue.offset) + ": " + issue.message);
  });
  outcome.opened = reader.open();
  outcome.error = reader.error();
  check(outcome.opened == outcome.error.empty(), "open() and error() disagree");
  check(reader.open() == outcome.opened, "a second open() changed its mind");

  RecordView r;
  Frame frame;
  TruthValues truth;
  RawPhaseFrame raw;
  std::string error;
  std::uint64_t calls = 0, last_end = 0;
  while (reader.next(r)) {
    check(++calls <= size + 2, "next() does not come to an end");
    check(r.flags == 0, "a record with flags");
    const std::uint64_t end = r.offset + kRecordHeaderBytes + r.payload.size() + kRecordCrcBytes;
    check(r.offset >= last_end && end <= size, "a record outside the input, or overlapping the one before");
    last_end = end;
    const std::uint8_t* at = data + r.offset;
    check(le32(at) == kSyncWord, "a record without its sync word");
    check(r.payload.empty() || std::memcmp(r.payload.data(), at + kRecordHeaderBytes, r.payload.size()) == 0,
          "a payload that is not the input's bytes");
    check(le32(at + kRecordHeaderBytes + r.payload.size()) == crc32(at + 4, kRecordHeaderBytes - 4 + r.payload.size()),
          "a record with a wrong CRC");
    switch (static_cast<RecordType>(r.type)) {
      case RecordType::kFrame:
        check(decode_frame(r, limits, 0.25f, frame, error), "an accepted FRAME does not decode");
        check(16 + 4 * frame.pixel_count() == r.payload.size(), "FRAME size");
        break;
      case RecordType::kTruth:
        check(decode_truth(r, limits, truth, error), "an accepted TRUTH does not decode");
        check(12 + 4 * std::size_t{truth.count} == r.payload.size(), "TRUTH size");
        break;
      case RecordType::kRawPhase:
        check(decode_raw_phase(r, limits, raw, error), "an accepted RAW_PHASE does not decode");
        check(16 + 8 * raw.pixel_count() == r.payload.size(), "RAW_PHASE size");
        break;
      case RecordType::kEvent:
      case RecordType::kSignals: check(r.payload.size() <= limits.max_json_payload_bytes, "JSON over the limit"); break;
      default: check(r.payload.size() <= limits.max_unknown_payload_bytes, "unknown record over the limit"); break;
    }
    outcome.records.push_back(r.offset);
    outcome.records.push_back(r.type);
    outcome.records.push_back(r.payload.size());
  }
  check(!reader.next(r), "next() after the end found more");
  const std::uint64_t n = reader.records_read();
  check(n == calls, "records_read() is not the number of records returned");
  check(outcome.opened || n == 0, "records from a file that did not open");
  // 8 magic + 4 header_len + 4 CRC before the first record; 24 bytes at least per record.
  if (n > 0) check(n * (kRecordHeaderBytes + kRecordCrcBytes) <= size - 16, "more records than the bytes allow");
  check(reader.records_skipped() <= size / 4, "more skipped records than sync words fit");
  check(reader.issues_reported() == outcome.issues.size(), "issues_reported() miscounts");
  check(reader.issues_reported() <= size, "more issues than bytes");
  check(!outcome.opened || reader.position() == size, "the reader stopped before the end of the input");
  return outcome;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  {
    MemoryByteSource source({data, size});
    run(source, ReaderLimits{}, data, size);
  }
  ReaderLimits small;
  small.max_header_bytes = 2048;
  small.max_json_payload_bytes = 64;
  small.max_width = 5;
  small.max_height = 4;
  small.max_truth_values = 4;
  small.max_unknown_payload_bytes = 32;
  MemoryByteSource whole({data, size});
  const Outcome a = run(whole, small, data, size);
  TrickleSource trickle(data, size);
  const Outcome b = run(trickle, small, data, size);
  check(a == b, "the result depends on how the source delivers the bytes");
  return 0;
}
