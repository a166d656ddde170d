// The recording reader against what power cuts, bad disks and other writers produce:
// truncation at every byte, every single-bit flip, garbage between records, absurd lengths,
// bad headers and versions, and random corruption (same result however the bytes arrive).
#include <catch2/catch.hpp>

#include <random>

#include "tests/recording/recording_test_support.hpp"

using namespace respgate;
using namespace respgate::recording;
using namespace respgate::recording::test;

namespace {

void put32(Bytes& b, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) b.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
}

// A record with any field values; the CRC is right unless good_crc is false.
Bytes raw_record(std::uint16_t type, std::uint16_t flags, std::uint32_t payload_len, std::int64_t t_ns,
                 const Bytes& payload, bool good_crc = true) {
  Bytes b;
  put32(b, kSyncWord);
  put32(b, type | static_cast<std::uint32_t>(flags) << 16);
  put32(b, payload_len);
  put32(b, static_cast<std::uint32_t>(t_ns));
  put32(b, static_cast<std::uint32_t>(static_cast<std::uint64_t>(t_ns) >> 32));
  b.insert(b.end(), payload.begin(), payload.end());
  const std::uint32_t crc = crc32(b.data() + 4, b.size() - 4);
  put32(b, good_crc ? crc : crc ^ 0x10u);
  return b;
}

Bytes image_head(std::uint64_t seq, std::uint32_t w, std::uint32_t h) {
  Bytes b;
  put32(b, static_cast<std::uint32_t>(seq));
  put32(b, static_cast<std::uint32_t>(seq >> 32));
  put32(b, w);
  put32(b, h);
  return b;
}

Bytes with_inserted(const Bytes& bytes, std::size_t at, const Bytes& inserted) {
  Bytes out(bytes.begin(), bytes.begin() + static_cast<std::ptrdiff_t>(at));
  out.insert(out.end(), inserted.begin(), inserted.end());
  out.insert(out.end(), bytes.begin() + static_cast<std::ptrdiff_t>(at), bytes.end());
  return out;
}

// The expected records after inserting n bytes at offset at.
std::vector<ReadRecord> shifted(std::vector<ReadRecord> records, std::size_t at, std::size_t n) {
  for (ReadRecord& r : records) {
    if (r.offset >= at) r.offset += n;
  }
  return records;
}

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

}  // namespace

TEST_CASE("recording robustness: the test file has sync words only where records start") {
  const SmallFile file = small_file();
  REQUIRE(count_sync(file.bytes, file.header_size) == file.records.size());  // (the magic holds one)
}

TEST_CASE("recording robustness: truncation at every byte offset") {
  const SmallFile file = small_file();
  const std::vector<ReadRecord> all = expected_records(file);
  for (std::size_t cut = 0; cut <= file.bytes.size(); ++cut) {
    const std::span<const std::uint8_t> prefix(file.bytes.data(), cut);
    const std::size_t chunk = cut % 3 == 0 ? 0 : cut % 5 + 1;
    const ReadResult result = read_all(prefix, chunk);
    INFO("cut at " << cut << " of " << file.bytes.size() << ", chunk " << chunk);
    if (cut < file.header_size) {
      CHECK_FALSE(result.opened);
      CHECK_FALSE(result.error.empty());
      CHECK(result.records.empty());
      continue;
    }
    REQUIRE(result.opened);
    std::vector<ReadRecord> expected;
    bool at_boundary = cut == file.header_size;
    std::size_t cut_record = 0;
    for (std::size_t i = 0; i < file.records.size(); ++i) {
      const Placed& r = file.records[i];
      if (r.offset + r.size <= cut) expected.push_back(all[i]);
      if (r.offset + r.size == cut) at_boundary = true;
      if (r.offset < cut && cut < r.offset + r.size) cut_record = r.offset;
    }
    CHECK(result.records == expected);
    if (at_boundary) {
      CHECK(result.issues.empty());
    } else {
      REQUIRE(result.issues.size() == 1);
      CHECK(result.issues[0].offset == cut_record);
      CHECK(contains(result.issues[0].message, "cut off"));
      CHECK(result.skipped == 1);
    }
  }
}

TEST_CASE("recording robustness: every single-bit flip") {
  const SmallFile file = small_file();
  const std::vector<ReadRecord> all = expected_records(file);
  std::size_t flips = 0;
  for (std::size_t at = 0; at < file.bytes.size(); ++at) {
    for (int bit = 0; bit < 8; ++bit) {
      Bytes bytes = file.bytes;
      bytes[at] = static_cast<std::uint8_t>(bytes[at] ^ (1u << bit));
      ++flips;
      const ReadResult result = read_all(bytes, at % 2 == 0 ? 0 : 3);
      INFO("bit " << bit << " of byte " << at);
      if (at < file.header_size) {
        CHECK_FALSE(result.opened);
        CHECK(contains(result.error, "offset"));
        continue;
      }
      REQUIRE(result.opened);
      std::size_t hit = 0;
      while (!(file.records[hit].offset <= at && at < file.records[hit].offset + file.records[hit].size)) ++hit;
      std::vector<ReadRecord> expected = all;
      expected.erase(expected.begin() + static_cast<std::ptrdiff_t>(hit));
      CHECK(result.records == expected);
      REQUIRE_FALSE(result.issues.empty());
      CHECK(result.issues[0].offset == file.records[hit].offset);
      if (count_sync(bytes, file.header_size) <= file.records.size())
        CHECK(result.issues.size() == 1);  // no new sync word made
    }
  }
  CHECK(flips == 8 * file.bytes.size());
}

TEST_CASE("recording robustness: garbage between records is reported once per run") {
  const SmallFile file = small_file();
  const std::vector<ReadRecord> all = expected_records(file);
  std::vector<std::size_t> boundaries = {file.header_size};
  for (const Placed& r : file.records) boundaries.push_back(r.offset + r.size);

  SECTION("short runs at every boundary, also at the end") {
    for (const std::size_t n : {std::size_t{1}, std::size_t{3}, std::size_t{4}, std::size_t{57}}) {
      Bytes garbage;
      for (std::size_t i = 0; i < n; ++i) garbage.push_back(static_cast<std::uint8_t>("junk\0\xff"[i % 6]));
      for (const std::size_t at : boundaries) {
        INFO(n << " bytes at " << at);
        const Bytes bytes = with_inserted(file.bytes, at, garbage);
        const ReadResult result = read_all(bytes, at % 4);
        REQUIRE(result.opened);
        CHECK(result.records == shifted(all, at, n));
        REQUIRE(result.issues.size() == 1);
        CHECK(result.issues[0].offset == at);
        CHECK(contains(result.issues[0].message, std::to_string(n) + " bytes of garbage"));
        CHECK(result.skipped == 0);
      }
    }
  }
  SECTION("a long run, longer than the reader's buffer") {
    Bytes garbage(300'000);
    std::mt19937 rng(5);
    for (auto& b : garbage) b = static_cast<std::uint8_t>(rng() % 0x40);  // never 'G' (0x47)
    const std::size_t at = file.records[3].offset;
    const ReadResult result = read_all(with_inserted(file.bytes, at, garbage), 1000);
    CHECK(result.records == shifted(all, at, garbage.size()));
    REQUIRE(result.issues.size() == 1);
    CHECK(result.issues[0].offset == at);
  }
  SECTION("garbage that looks like the start of a record") {
    // x G R E | G R E C, type 1, flags 0, payload_len 09 00 + the next record's 'G' 'R'
    const std::size_t at = file.records[2].offset;
    const Bytes garbage = {'x', 'G', 'R', 'E', 'G', 'R', 'E', 'C', 1, 0, 0, 0, 9, 0};
    const ReadResult result = read_all(with_inserted(file.bytes, at, garbage));
    CHECK(result.records == shifted(all, at, garbage.size()));
    REQUIRE(result.issues.size() == 2);
    CHECK(result.issues[0].offset == at);  // "x GRE": garbage up to the false sync word
    CHECK(contains(result.issues[0].message, "4 bytes of garbage"));
    CHECK(result.issues[1].offset == at + 4);  // the false record (payload_len 0x52470009), skipped
    CHECK(contains(result.issues[1].message, "over the limit"));
  }
  SECTION("a partial sync word at the very end") {
    const Bytes bytes = with_inserted(file.bytes, file.bytes.size(), {'G', 'R'});
    const ReadResult result = read_all(bytes);
    CHECK(result.records == all);
    REQUIRE(result.issues.size() == 1);
    CHECK(contains(result.issues[0].message, "cut off"));
  }
}

TEST_CASE("recording robustness: unknown types are skipped by their length") {
  const SmallFile file = small_file();
  const std::vector<ReadRecord> all = expected_records(file);
  const std::size_t at = file.records[1].offset;
  Bytes payload(100'000);
  for (std::size_t i = 0; i < payload.size(); ++i) payload[i] = static_cast<std::uint8_t>(i * 7 % 61);
  // Payload bytes that contain a sync word: skipped by the length, not scanned.
  const Bytes inner = raw_record(1, 0, 40, 0, image_head(1, 3, 2));
  std::copy(inner.begin(), inner.end(), payload.begin() + 1000);
  const Bytes unknown = raw_record(300, 0, static_cast<std::uint32_t>(payload.size()), 12, payload);
  const ReadResult result = read_all(with_inserted(file.bytes, at, unknown), 777);
  CHECK(result.issues.empty());
  REQUIRE(result.records.size() == all.size() + 1);
  CHECK(result.records[1].type == 300);
  CHECK(result.records[1].payload == payload);
  auto rest = shifted(all, at, unknown.size());
  rest.insert(rest.begin() + 1, result.records[1]);
  CHECK(result.records == rest);
}

TEST_CASE("recording robustness: absurd lengths, wrong fields, bad CRCs") {
  const SmallFile file = small_file();
  const std::vector<ReadRecord> all = expected_records(file);
  const ReaderLimits limits;
  auto frame_payload = [](std::uint32_t w, std::uint32_t h, std::size_t extra) {
    Bytes p = image_head(3, w, h);
    p.resize(p.size() + extra, 0x11);
    return p;
  };
  Bytes truth_head(8, 0);
  put32(truth_head, 0xffffffffu);
  Bytes truth3(8, 0);
  put32(truth3, 3);
  truth3.resize(12 + 8, 0);  // n = 3 but only 2 values
  struct Case {
    const char* name;
    Bytes record;
    const char* expected;
  };
  const std::vector<Case> cases = {
      {"FRAME payload_len 4 GiB", raw_record(1, 0, 0xffffffffu, 0, frame_payload(3, 2, 24)), "over the limit"},
      {"FRAME payload_len shorter than its head", raw_record(1, 0, 8, 0, Bytes(8, 0)), "too short"},
      {"FRAME of width 0", raw_record(1, 0, 16, 0, frame_payload(0, 2, 0)), "size 0x2"},
      {"FRAME wider than the limit", raw_record(1, 0, 16 + 5000 * 4, 0, frame_payload(5000, 1, 5000 * 4)), "5000x1"},
      {"FRAME payload_len not 16 + w*h*4", raw_record(1, 0, 16 + 26, 0, frame_payload(3, 2, 26)), "does not match"},
      {"RAW_PHASE payload_len of a FRAME", raw_record(5, 0, 16 + 24, 0, frame_payload(3, 2, 24)), "does not match"},
      {"TRUTH n = 2^32 - 1", raw_record(2, 0, 12, 0, truth_head), "TRUTH n"},
      {"TRUTH payload_len not 12 + 4n", raw_record(2, 0, 20, 0, truth3), "does not match"},
      {"EVENT over the JSON limit", raw_record(3, 0, limits.max_json_payload_bytes + 1, 0, Bytes(30, '{')),
       "over the limit"},
      {"unknown type over its limit", raw_record(9, 0, limits.max_unknown_payload_bytes + 1, 0, Bytes(30, 0)),
       "over the limit"},
      {"flags not 0", raw_record(3, 1, 15, 0, Bytes(15, ' ')), "flags 0x0001"},
      {"bad CRC", raw_record(4, 0, 2, 0, Bytes{'{', '}'}, false), "CRC mismatch"},
      // A FRAME as big as the limits allow, whose bytes never come: the reader must not
      // allocate 64 MiB for it, and the records after it are found again.
      {"FRAME 4096x4096 in a short file", raw_record(1, 0, 16 + 4096 * 4096 * 4, 0, frame_payload(4096, 4096, 100)),
       "cut off"},
  };
  for (const Case& c : cases) {
    for (const std::size_t at : {file.records[2].offset, file.bytes.size()}) {
      INFO(c.name << " at " << at);
      const Bytes bytes = with_inserted(file.bytes, at, c.record);
      ChunkedByteSource source(bytes, 1 << 20);
      const ReadResult result = read_from(source);
      REQUIRE(result.opened);
      CHECK(result.records == shifted(all, at, c.record.size()));
      REQUIRE(result.issues.size() == 1);
      INFO(result.issues[0].message);
      CHECK(result.issues[0].offset == at);
      CHECK(contains(result.issues[0].message, c.expected));
      CHECK(result.skipped == 1);
      CHECK(source.largest_request < 1u << 20);  // the buffer: about the file's size at most
    }
  }
}

TEST_CASE("recording robustness: bad magic, version, header length, header CRC") {
  const SmallFile file = small_file();
  auto open_error = [](const Bytes& bytes) {
    const ReadResult result = read_all(bytes);
    CHECK_FALSE(result.opened);
    CHECK(result.records.empty());
    return result.error;
  };
  Bytes bytes = file.bytes;
  bytes[5] = '2';
  std::string error = open_error(bytes);
  CHECK(contains(error, "version"));
  CHECK(contains(error, "RGREC2"));
  CHECK(contains(error, "offset 0"));

  bytes = file.bytes;
  bytes[0] = 'X';
  CHECK(contains(open_error(bytes), "bad magic"));
  CHECK(contains(open_error({}), "offset 0"));
  CHECK(contains(open_error(Bytes(file.bytes.begin(), file.bytes.begin() + 10)), "cut off at offset 8"));

  bytes = file.bytes;
  bytes[8] = bytes[9] = bytes[10] = bytes[11] = 0xff;
  error = open_error(bytes);
  CHECK(contains(error, "over the limit"));
  CHECK(contains(error, "offset 8"));

  bytes = file.bytes;
  bytes[20] ^= 0x01;
  error = open_error(bytes);
  CHECK(contains(error, "CRC mismatch"));
  CHECK(contains(error, "offset " + std::to_string(file.header_size - 4)));

  CHECK(contains(open_error(Bytes(file.bytes.begin(), file.bytes.begin() + 40)), "cut off inside the session header"));

  // format_version 2 with a right CRC.
  std::string json = must_header_json(test_header());
  const auto pos = json.find("\"format_version\":1");
  REQUIRE(pos != std::string::npos);
  json[pos + 17] = '2';
  bytes.assign(kMagic.begin(), kMagic.end());
  put32(bytes, static_cast<std::uint32_t>(json.size()));
  bytes.insert(bytes.end(), json.begin(), json.end());
  put32(bytes, crc32(reinterpret_cast<const std::uint8_t*>(json.data()), json.size()));
  error = open_error(bytes);
  CHECK(contains(error, "format_version 2"));
  CHECK(contains(error, "offset 12"));

  // Not JSON, with a right CRC.
  bytes.assign(kMagic.begin(), kMagic.end());
  put32(bytes, 5);
  bytes.insert(bytes.end(), {'{', '"', 'a', '"', ':'});
  put32(bytes, crc32(bytes.data() + 12, 5));
  CHECK(contains(open_error(bytes), "not valid JSON"));

  SECTION("the reader stays failed") {
    MemoryByteSource source(bytes);
    RecordingReader reader(source);
    CHECK_FALSE(reader.open());
    CHECK_FALSE(reader.open());
    RecordView view;
    CHECK_FALSE(reader.next(view));
  }
  SECTION("next() before open() reads nothing") {
    MemoryByteSource source(file.bytes);
    RecordingReader reader(source);
    RecordView view;
    CHECK_FALSE(reader.next(view));
  }
}

TEST_CASE("recording robustness: the issue handler gets the issues") {
  const SmallFile file = small_file();
  Bytes bytes = file.bytes;
  bytes[file.records[1].offset + 25] ^= 0x40;  // a payload byte of the first TRUTH
  MemoryByteSource source(bytes);
  RecordingReader reader(source);
  std::vector<ReadIssue> seen;
  reader.set_issue_handler([&](const ReadIssue& issue) { seen.push_back(issue); });
  REQUIRE(reader.open());
  RecordView view;
  std::size_t n = 0;
  while (reader.next(view)) ++n;
  CHECK(n == file.records.size() - 1);
  REQUIRE(seen.size() == 1);
  CHECK(seen[0].offset == file.records[1].offset);
  CHECK(contains(seen[0].message, "CRC mismatch (type TRUTH"));
  CHECK(reader.issues().empty());
  CHECK(reader.issues_reported() == 1);
  CHECK(reader.records_skipped() == 1);
}

TEST_CASE("recording robustness: random corruption, the same however the bytes arrive") {
  // A bigger file with frames whose pixels contain sync words (depth 0x5247 'G' 'R', amplitude
  // 0x4345 'E' 'C'): false sync words inside payloads must not matter.
  Bytes base;
  must_append_file_header(base, test_header());
  for (std::uint64_t seq = 0; seq < 6; ++seq) {
    Frame f = pattern_frame(seq, static_cast<std::int64_t>(seq) * 1000, 4, 3);
    for (std::size_t i = 0; i < f.pixel_count(); i += 3) {
      f.depth[i] = 0x5247;
      f.amplitude[i] = 0x4345;
    }
    if (seq == 2) {  // the depth plane's last value and the amplitude plane's first make "GREC"
      f.depth.back() = 0x5247;
      f.amplitude.front() = 0x4345;
    }
    must_append_frame(base, f);
    must_append_truth(base, f);
    must_append_event(base, f.capture_ns, R"({"kind":"note","text":"GREC"})");
  }
  std::mt19937_64 rng(20240501);
  for (int iteration = 0; iteration < 1500; ++iteration) {
    Bytes bytes = base;
    const int edits = 1 + static_cast<int>(rng() % 6);
    for (int e = 0; e < edits; ++e) {
      const std::size_t at = rng() % bytes.size();
      switch (rng() % 5) {
        case 0: bytes[at] = static_cast<std::uint8_t>(rng()); break;
        case 1: bytes[at] ^= static_cast<std::uint8_t>(1u << (rng() % 8)); break;
        case 2: bytes.insert(bytes.begin() + static_cast<std::ptrdiff_t>(at), static_cast<std::uint8_t>(rng())); break;
        case 3:
          bytes.erase(bytes.begin() + static_cast<std::ptrdiff_t>(at),
                      bytes.begin() + static_cast<std::ptrdiff_t>(std::min(bytes.size(), at + rng() % 40)));
          break;
        default: bytes.resize(std::max<std::size_t>(at, base.size() / 2)); break;
      }
      if (bytes.empty()) bytes.push_back(0);
    }
    const ReadResult a = read_all(bytes);
    const ReadResult b = read_all(bytes, 1 + rng() % 13);
    INFO("iteration " << iteration);
    CHECK(a.opened == b.opened);
    CHECK(a.error == b.error);
    CHECK(a.records == b.records);
    REQUIRE(a.issues.size() == b.issues.size());
    for (std::size_t i = 0; i < a.issues.size(); ++i) {
      CHECK(a.issues[i].offset == b.issues[i].offset);
      CHECK(a.issues[i].message == b.issues[i].message);
    }
    CHECK(a.records.size() * (kRecordHeaderBytes + kRecordCrcBytes) <= bytes.size());
    std::uint64_t last_end = 0;
    for (const ReadRecord& r : a.records) {  // each one is really there, in order, with its CRC
      REQUIRE(r.offset >= last_end);
      REQUIRE(r.offset + kRecordHeaderBytes + r.payload.size() + kRecordCrcBytes <= bytes.size());
      CHECK(std::equal(r.payload.begin(), r.payload.end(),
                       bytes.begin() + static_cast<std::ptrdiff_t>(r.offset + kRecordHeaderBytes)));
      last_end = r.offset + kRecordHeaderBytes + r.payload.size() + kRecordCrcBytes;
    }
  }
}
