// The session recording format (docs/recording-format.md): the writer's bytes against the spec, round trips of
// every record type, no allocation in the writer and none per record in the reader.
// Robustness: test_recording_robustness.cpp; the header JSON and the independent Python
// implementation: test_recording_interop.cpp.
#include <catch2/catch.hpp>

#include <bit>
#include <chrono>
#include <cmath>

#include "tests/recording/recording_test_support.hpp"
#include "tests/support/allocation_counter.hpp"

using namespace respgate;
using namespace respgate::recording;
using namespace respgate::recording::test;

namespace {

std::uint32_t le32(const std::uint8_t* p) {
  return p[0] | p[1] << 8 | p[2] << 16 | static_cast<std::uint32_t>(p[3]) << 24;
}

}  // namespace

TEST_CASE("recording: CRC-32 is zlib's") {
  const char* check = "123456789";
  CHECK(crc32(reinterpret_cast<const std::uint8_t*>(check), 9) == 0xCBF43926u);  // the standard check value
  // Continued CRCs equal one CRC over the whole.
  const auto* p = reinterpret_cast<const std::uint8_t*>(check);
  CHECK(crc32(p + 4, 5, crc32(p, 4)) == 0xCBF43926u);
  CHECK(crc32(p, 0) == 0u);
}

TEST_CASE("recording: record type names") {
  CHECK(std::string(record_type_name(1)) == "FRAME");
  CHECK(std::string(record_type_name(2)) == "TRUTH");
  CHECK(std::string(record_type_name(3)) == "EVENT");
  CHECK(std::string(record_type_name(4)) == "SIGNALS");
  CHECK(std::string(record_type_name(5)) == "RAW_PHASE");
  CHECK(std::string(record_type_name(0)) == "unknown");
  CHECK(std::string(record_type_name(77)) == "unknown");
}

TEST_CASE("recording: the writer's bytes are the spec's") {
  Bytes out;
  const SessionHeader h = test_header();
  must_append_file_header(out, h);
  const std::string json = must_header_json(h);
  REQUIRE(out.size() == 8 + 4 + json.size() + 4);
  CHECK(std::memcmp(out.data(), "RGREC1\r\n", 8) == 0);
  CHECK(le32(out.data() + 8) == json.size());
  CHECK(std::memcmp(out.data() + 12, json.data(), json.size()) == 0);
  CHECK(le32(out.data() + 12 + json.size()) == crc32(reinterpret_cast<const std::uint8_t*>(json.data()), json.size()));

  SECTION("TRUTH, byte by byte") {
    Bytes r;
    const float values[2] = {1.0f, -2.5f};
    must_append_truth(r, 0x0102030405060708ull, -2, values, 2);
    const std::vector<std::uint8_t> expected_head = {
        'G',  'R',  'E',  'C',                           // sync word 0x43455247, little-endian
        2,    0,                                         // type TRUTH
        0,    0,                                         // flags
        20,   0,    0,    0,                             // payload_len = 8 + 4 + 2 * 4
        0xfe, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff,  // t_ns = -2
        8,    7,    6,    5,    4,    3,    2,    1,     // seq
        2,    0,    0,    0,                             // n
        0x00, 0x00, 0x80, 0x3f,                          // 1.0f
        0x00, 0x00, 0x20, 0xc0,                          // -2.5f
    };
    REQUIRE(r.size() == expected_head.size() + 4);
    CHECK(std::equal(expected_head.begin(), expected_head.end(), r.begin()));
    CHECK(le32(r.data() + r.size() - 4) == crc32(r.data() + 4, r.size() - 8));  // type .. end of payload
  }
  SECTION("FRAME and RAW_PHASE layout") {
    Bytes r;
    const Frame f = pattern_frame(5, 123456789, 3, 2);
    must_append_frame(r, f);
    REQUIRE(r.size() == 20 + 16 + 3 * 2 * 4 + 4);
    CHECK(le32(r.data()) == kSyncWord);
    CHECK(le32(r.data() + 8) == 16 + 24);
    CHECK(le32(r.data() + 28) == 3);
    CHECK(le32(r.data() + 32) == 2);
    for (std::size_t i = 0; i < 6; ++i) {
      CHECK((r[36 + 2 * i] | r[37 + 2 * i] << 8) == f.depth[i]);
      CHECK((r[48 + 2 * i] | r[49 + 2 * i] << 8) == f.amplitude[i]);
    }
    Bytes raw_bytes;
    const RawPhaseFrame raw = pattern_raw(5, 1, 3, 2);
    must_append_raw_phase(raw_bytes, raw);
    REQUIRE(raw_bytes.size() == 20 + 16 + 3 * 2 * 8 + 4);
    CHECK(le32(raw_bytes.data() + 4) == 5);  // type 5, flags 0
    for (std::size_t k = 0; k < 4; ++k) {
      for (std::size_t i = 0; i < 6; ++i) {
        const std::size_t at = 36 + 12 * k + 2 * i;
        CHECK((raw_bytes[at] | raw_bytes[at + 1] << 8) == raw.samples[k][i]);
      }
    }
  }
  SECTION("EVENT: the JSON bytes as given") {
    Bytes r;
    const std::string_view text = R"({"kind":"note","text":"x"})";
    must_append_event(r, 42, text);
    REQUIRE(r.size() == 20 + text.size() + 4);
    CHECK(r[4] == 3);
    CHECK(std::string_view(reinterpret_cast<const char*>(r.data() + 20), text.size()) == text);
  }
}

TEST_CASE("recording: the writer refuses what a reader would refuse, naming the record and the problem") {
  Bytes out = {1, 2, 3};
  std::string error;
  // Each refusal: false, a message naming the record and what is wrong, out unchanged.
  const auto refused = [&](bool written, const std::string& expected) {
    INFO("expected: " << expected << "; got: " << error);
    CHECK_FALSE(written);
    CHECK(error == expected);
    CHECK(out == Bytes{1, 2, 3});
    error.clear();
  };
  Frame f = pattern_frame(1, 0, 4, 4);
  f.amplitude.pop_back();
  refused(append_frame(out, f, error), "FRAME: amplitude has 15 values, width*height is 16");
  Frame empty;
  refused(append_frame(out, empty, error), "FRAME: image size 0x0 is outside 1x1 .. 4096x4096");
  Frame huge;
  huge.width = 5000;
  huge.height = 1;
  refused(append_frame(out, huge, error), "FRAME: image size 5000x1 is outside 1x1 .. 4096x4096");
  f = pattern_frame(1, 0, 4, 4);
  f.truth_count = 17;
  refused(append_truth(out, f, error), "TRUTH: truth_count 17 is outside 0 .. 16");
  const std::vector<float> many(257, 0.0f);
  refused(append_truth(out, 1, 0, many.data(), 257, error), "TRUTH: 257 values, over the reader limit of 256");
  refused(append_truth(out, 1, 0, nullptr, 3, error), "TRUTH: 3 values announced, none given");
  RawPhaseFrame raw = pattern_raw(1, 0, 2, 2);
  raw.samples[3].resize(3);
  refused(append_raw_phase(out, raw, error), "RAW_PHASE: a sample plane has 3 values, width*height is 4");
  const std::string too_long((1u << 20) + 1, ' ');
  refused(append_event(out, 0, too_long, error), "EVENT: 1048577 bytes of JSON, over the reader limit of 1048576");
  refused(append_signals(out, 0, too_long, error), "SIGNALS: 1048577 bytes of JSON, over the reader limit of 1048576");
  SessionHeader big = test_header();
  big.source.notes.assign(1u << 20, 'x');
  CHECK_FALSE(append_file_header(out, big, error));
  CHECK(error.find("session header: ") == 0);
  CHECK(error.find("over the reader limit of 1048576") != std::string::npos);
  CHECK(out == Bytes{1, 2, 3});
}

TEST_CASE("recording: what the writer accepts up to the limits is written") {
  Bytes out;
  std::string error;
  const std::vector<float> most(256, 1.0f);
  CHECK(append_truth(out, 1, 0, most.data(), 256, error));
  CHECK(append_event(out, 0, std::string(1u << 20, ' '), error));
  CHECK(error.empty());
  CHECK(out.size() == (20 + 12 + 4 * 256 + 4) + (20 + (1u << 20) + 4));
}

TEST_CASE("recording: round trip of every record type, t_ns and seq preserved") {
  const SmallFile file = small_file(5, 3);
  for (const std::size_t chunk : {std::size_t{0}, std::size_t{1}, std::size_t{7}}) {
    INFO("chunk " << chunk);
    MemoryByteSource memory(file.bytes);
    ChunkedByteSource chunked(file.bytes, chunk == 0 ? 1 : chunk);
    ByteSource& source = chunk == 0 ? static_cast<ByteSource&>(memory) : chunked;
    RecordingReader reader(source);
    REQUIRE(reader.open());
    CHECK(reader.error().empty());
    SessionHeader expected_header = test_header();
    expected_header.camera.width = 5;
    expected_header.camera.height = 3;
    check_same_header(reader.header(), expected_header);

    RecordView r;
    std::string error;
    Frame frame;
    TruthValues truth;
    RawPhaseFrame raw;
    raw.modulation_hz = 12e6;

    for (const std::uint64_t seq : {7u, 8u}) {
      const Frame expected = pattern_frame(seq, seq == 7 ? -5'000'000'000 : -4'966'666'667, 5, 3);
      REQUIRE(reader.next(r));
      CHECK(r.type == 1);
      CHECK(r.flags == 0);
      CHECK(r.t_ns == expected.capture_ns);
      REQUIRE(decode_frame(r, reader.limits(), reader.header().depth_unit_mm, frame, error));
      CHECK(frame.seq == seq);
      CHECK(frame.capture_ns == expected.capture_ns);
      CHECK(frame.width == 5);
      CHECK(frame.height == 3);
      CHECK(frame.depth == expected.depth);
      CHECK(frame.amplitude == expected.amplitude);
      CHECK(frame.depth_unit_mm == 0.1f);
      CHECK(frame.truth_count == 0);

      REQUIRE(reader.next(r));
      CHECK(r.type == 2);
      CHECK(r.t_ns == expected.capture_ns);
      REQUIRE(decode_truth(r, reader.limits(), truth, error));
      CHECK(truth.seq == seq);
      REQUIRE(truth.count == 3);
      for (std::size_t i = 0; i < 3; ++i)
        CHECK(std::bit_cast<std::uint32_t>(truth.values[i]) == std::bit_cast<std::uint32_t>(expected.truth[i]));
      CHECK(truth.values[3] == 0.0f);
      if (seq == 8) break;

      REQUIRE(reader.next(r));
      CHECK(r.type == 3);
      CHECK(r.t_ns == -4'990'000'000);
      CHECK(payload_text(r) == R"({"kind":"cough","note":"strong"})");
      CHECK_FALSE(decode_frame(r, reader.limits(), 1.0f, frame, error));  // wrong type
      CHECK(error.find("EVENT") != std::string::npos);

      REQUIRE(reader.next(r));
      CHECK(r.type == 4);
      CHECK(r.t_ns == -4'980'000'000);
      CHECK(payload_text(r) == R"({"seq":7,"gate":true,"signal_mm":1.25})");

      REQUIRE(reader.next(r));
      CHECK(r.type == 5);
      CHECK(r.t_ns == -4'975'000'000);
      REQUIRE(decode_raw_phase(r, reader.limits(), raw, error));
      const RawPhaseFrame expected_raw = pattern_raw(7, -4'975'000'000, 5, 3);
      CHECK(raw.seq == 7);
      CHECK(raw.capture_ns == -4'975'000'000);
      CHECK(raw.width == 5);
      CHECK(raw.height == 3);
      CHECK(raw.samples == expected_raw.samples);
      CHECK(raw.modulation_hz == 12e6);  // the header's, left to the caller

      REQUIRE(reader.next(r));  // unknown types come back, CRC-checked, for the caller to skip
      CHECK(r.type == 77);
      CHECK(std::string(record_type_name(r.type)) == "unknown");
      CHECK(r.payload.size() == 6);
      CHECK(r.payload[3] == 0xff);
    }
    CHECK_FALSE(reader.next(r));
    CHECK_FALSE(reader.next(r));  // stays at the end
    CHECK(reader.issues().empty());
    CHECK(reader.records_read() == 8);
    CHECK(reader.records_skipped() == 0);
    CHECK(reader.position() == file.bytes.size());
  }
}

TEST_CASE("recording: extreme t_ns and seq, empty payloads") {
  Bytes bytes;
  must_append_file_header(bytes, test_header());
  Frame f = pattern_frame(~0ull, std::numeric_limits<std::int64_t>::min(), 1, 1);
  must_append_frame(bytes, f);
  f.seq = 0;
  f.capture_ns = std::numeric_limits<std::int64_t>::max();
  must_append_frame(bytes, f);
  must_append_truth(bytes, 0x8000000000000001ull, 1, nullptr, 0);
  must_append_event(bytes, 2, "");
  append_record(bytes, 0xffff, 0, 3, nullptr, 0);
  const ReadResult result = read_all(bytes);
  REQUIRE(result.opened);
  REQUIRE(result.records.size() == 5);
  CHECK(result.issues.empty());
  CHECK(result.records[0].t_ns == std::numeric_limits<std::int64_t>::min());
  CHECK(result.records[1].t_ns == std::numeric_limits<std::int64_t>::max());
  std::string error;
  Frame back;
  RecordView view{result.records[0].offset, 1, 0, result.records[0].t_ns, result.records[0].payload};
  REQUIRE(decode_frame(view, ReaderLimits{}, 0.25f, back, error));
  CHECK(back.seq == ~0ull);
  TruthValues truth;
  truth.values.fill(9.0f);
  view = {result.records[2].offset, 2, 0, 1, result.records[2].payload};
  REQUIRE(decode_truth(view, ReaderLimits{}, truth, error));
  CHECK(truth.seq == 0x8000000000000001ull);
  CHECK(truth.count == 0);
  CHECK(truth.values[0] == 0.0f);
  CHECK(result.records[3].payload.empty());
  CHECK(result.records[4].type == 0xffff);
}

TEST_CASE("recording: decoders check the payload against its own fields") {
  std::string error;
  Frame frame;
  TruthValues truth;
  RawPhaseFrame raw;
  Bytes bytes;
  must_append_frame(bytes, pattern_frame(1, 0, 4, 4));
  std::vector<std::uint8_t> payload(bytes.begin() + 20, bytes.end() - 4);
  RecordView view{0, 1, 0, 0, payload};
  REQUIRE(decode_frame(view, ReaderLimits{}, 0.25f, frame, error));
  ReaderLimits small;
  small.max_width = 3;
  CHECK_FALSE(decode_frame(view, small, 0.25f, frame, error));
  CHECK(error.find("size 4x4") != std::string::npos);
  view.payload = view.payload.first(view.payload.size() - 2);
  CHECK_FALSE(decode_frame(view, ReaderLimits{}, 0.25f, frame, error));
  CHECK(error.find("payload_len") != std::string::npos);
  view.payload = view.payload.first(10);
  CHECK_FALSE(decode_frame(view, ReaderLimits{}, 0.25f, frame, error));
  CHECK(error.find("too short") != std::string::npos);
  view.type = 5;
  CHECK_FALSE(decode_raw_phase(view, ReaderLimits{}, raw, error));
  view.type = 2;
  CHECK_FALSE(decode_truth(view, ReaderLimits{}, truth, error));
  std::vector<std::uint8_t> truth_payload(12, 0);
  truth_payload[8] = 0x01;
  truth_payload[9] = 0x01;  // n = 257, over the 256 a TruthValues holds
  view.payload = truth_payload;
  CHECK_FALSE(decode_truth(view, ReaderLimits{}, truth, error));
  CHECK(error.find("TRUTH n") != std::string::npos);
}

TEST_CASE("recording: the writer allocates nothing once the vector has capacity") {
#ifdef RESPGATE_TEST_SANITIZED
  WARN("allocation counting is off under sanitizers");
#else
  const Frame f = pattern_frame(1, 2, 64, 48);
  const RawPhaseFrame raw = pattern_raw(1, 2, 64, 48);
  const std::uint8_t payload[3] = {1, 2, 3};
  Bytes out;
  out.reserve(1 << 20);
  t_allocations = 0;
  t_count_allocations = true;
  for (int i = 0; i < 3; ++i) {
    out.clear();
    must_append_frame(out, f);
    must_append_truth(out, f);
    must_append_event(out, 3, R"({"kind":"note"})");
    must_append_signals(out, 3, R"({"gate":false})");
    must_append_raw_phase(out, raw);
    append_record(out, 9, 0, 4, payload, 3);
  }
  t_count_allocations = false;
  CHECK(t_allocations == 0);
#endif
}

TEST_CASE("recording: the reader allocates nothing per record once its buffer has grown") {
#ifdef RESPGATE_TEST_SANITIZED
  WARN("allocation counting is off under sanitizers");
#else
  Bytes bytes;
  must_append_file_header(bytes, test_header());
  for (std::uint64_t seq = 0; seq < 40; ++seq) {
    const Frame f = pattern_frame(seq, static_cast<std::int64_t>(seq) * 50'000'000, 200, 150);
    must_append_frame(bytes, f);
    must_append_truth(bytes, f);
    must_append_signals(bytes, f.capture_ns, R"({"seq":1,"gate":true,"phase":0.25,"decision":"on"})");
    if (seq % 10 == 3) must_append_event(bytes, f.capture_ns, R"({"kind":"note"})");
    if (seq % 10 == 5) must_append_raw_phase(bytes, pattern_raw(seq, f.capture_ns, 100, 80));
  }
  for (const std::size_t chunk : {std::size_t{0}, std::size_t{4096}}) {
    MemoryByteSource memory(bytes);
    ChunkedByteSource chunked(bytes, chunk);
    RecordingReader reader(chunk == 0 ? static_cast<ByteSource&>(memory) : chunked);
    REQUIRE(reader.open());
    RecordView r;
    Frame frame;
    TruthValues truth;
    RawPhaseFrame raw;
    std::string error;
    int frames = 0, bad = 0;
    auto read_one = [&] {
      if (!reader.next(r)) return false;
      if (r.type == 1) {
        bad += !decode_frame(r, reader.limits(), 0.25f, frame, error);
        ++frames;
      }
      if (r.type == 2) bad += !decode_truth(r, reader.limits(), truth, error);
      if (r.type == 5) bad += !decode_raw_phase(r, reader.limits(), raw, error);
      return true;
    };
    for (int i = 0; i < 20; ++i) REQUIRE(read_one());  // grows the buffer, sizes frame and raw (seq 5)
    t_allocations = 0;
    t_count_allocations = true;
    while (read_one()) {
    }
    t_count_allocations = false;
    CHECK(bad == 0);
    CHECK(t_allocations == 0);
    CHECK(frames == 40);
    CHECK(reader.issues().empty());
  }
#endif
}

// Not run by ctest (hidden tag); for the figures: test_recording "[.bench]".
TEST_CASE("recording: reader and writer throughput", "[.bench]") {
  const Frame f = pattern_frame(1, 0, 320, 240);
  const char* signals = R"({"seq":1,"gate":true,"phase":0.25,"decision":"on"})";
  Bytes bytes;
  must_append_file_header(bytes, test_header());
  for (int i = 0; i < 400; ++i) {
    must_append_frame(bytes, f);
    must_append_truth(bytes, f);
    must_append_signals(bytes, 0, signals);
  }
  // The recorder's way: one vector, cleared per frame.
  Bytes out;
  std::size_t written = 0;
  const auto t0 = std::chrono::steady_clock::now();
  for (int i = 0; i < 400; ++i) {
    out.clear();
    must_append_frame(out, f);
    must_append_truth(out, f);
    must_append_signals(out, 0, signals);
    written += out.size();
  }
  const auto t1 = std::chrono::steady_clock::now();
  std::size_t n = 0;
  for (const std::size_t chunk : {std::size_t{0}, std::size_t{1} << 16}) {
    const auto r0 = std::chrono::steady_clock::now();
    MemoryByteSource memory(bytes);
    ChunkedByteSource chunked(bytes, chunk);
    RecordingReader reader(chunk == 0 ? static_cast<ByteSource&>(memory) : chunked);
    REQUIRE(reader.open());
    RecordView r;
    Frame frame;
    std::string error;
    n = 0;
    while (reader.next(r)) {
      if (r.type == 1) REQUIRE(decode_frame(r, reader.limits(), 0.25f, frame, error));
      ++n;
    }
    const double read_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - r0).count();
    WARN("read+decode of " << static_cast<double>(bytes.size()) / 1e6 << " MB, " << n << " records, "
                           << (chunk == 0 ? "memory" : "64 KiB reads") << ": "
                           << static_cast<double>(bytes.size()) / 1e6 / read_s << " MB/s");
  }
  const double write_s = std::chrono::duration<double>(t1 - t0).count();
  WARN("write (reused vector): " << static_cast<double>(written) / 1e6 / write_s << " MB/s");
  CHECK(n == 1200);
}

TEST_CASE("recording: what ran (version, configuration, digest) and the file's place in its session round-trip") {
  SessionHeader h = test_header();
  h.software_version = "respgated 9.9.9";
  h.config_toml = "[gate]\nwindow_upper = 2.5\n# \"quoted\" \\ and a tab\t\n";
  h.config_sha256 = std::string(64, 'a');
  h.session_id = "room1_20260101T000000Z";
  h.file_index = 3;
  std::string error;
  const std::optional<std::string> json = header_to_json(h, error);
  REQUIRE(json);
  const std::optional<SessionHeader> back = header_from_json(*json, ReaderLimits{}, error);
  INFO(error);
  REQUIRE(back);
  CHECK(back->software_version == h.software_version);
  CHECK(back->config_toml == h.config_toml);
  CHECK(back->config_sha256 == h.config_sha256);
  CHECK(back->session_id == h.session_id);
  CHECK(back->file_index == 3);
}

TEST_CASE("recording: a header without the new keys reads as before, and writes as before") {
  const SessionHeader h = test_header();
  std::string error;
  const std::optional<std::string> json = header_to_json(h, error);
  REQUIRE(json);
  // A writer that sets none of them writes none of them: older headers' bytes are unchanged.
  for (const char* key : {"software_version", "config_toml", "config_sha256", "session_id", "file_index"}) {
    INFO(key);
    CHECK(json->find(std::string("\"") + key + "\"") == std::string::npos);
  }
  const std::optional<SessionHeader> back = header_from_json(*json, ReaderLimits{}, error);
  REQUIRE(back);
  CHECK(back->config_toml.empty());
  CHECK(back->session_id.empty());
  CHECK(back->file_index == 0);
  // A wrong type is refused, naming the key.
  std::string bad = *json;
  bad.insert(1, "\"file_index\":-1,");
  CHECK_FALSE(header_from_json(bad, ReaderLimits{}, error));
  CHECK(error.find("file_index") != std::string::npos);
  bad = *json;
  bad.insert(1, "\"config_toml\":5,");
  CHECK_FALSE(header_from_json(bad, ReaderLimits{}, error));
  CHECK(error.find("config_toml") != std::string::npos);
}
