// The session header JSON (round trip bit for bit, the checks), and the recording format
// against an independent implementation: tests/recording/independent_writer.py,
// written from the spec with the Python standard library and numpy, run as Debian's
// /usr/bin/python3. Python writes, C++ reads; C++ writes, Python reads. (One translation unit
// for everything that needs nlohmann/json.hpp: it is slow to compile.)
#include <catch2/catch.hpp>

#include <unistd.h>
#include <bit>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>

#include "core/recording/camera_json.hpp"
#include "tests/recording/recording_test_support.hpp"

using namespace respgate;
using namespace respgate::recording;
using namespace respgate::recording::test;
using Json = nlohmann::json;

namespace {

constexpr const char* kPython = "/usr/bin/python3";
constexpr std::int64_t kT0 = 1'700'000'000'123'456'789;
constexpr std::int64_t kDt = 33'366'667;

std::string script_path() {
  const char* source_dir = std::getenv("RESPGATE_SOURCE_DIR");
  REQUIRE(source_dir != nullptr);
  return std::string(source_dir) + "/tests/recording/independent_writer.py";
}

struct TempDir {
  std::filesystem::path path;
  TempDir() {
    path = std::filesystem::temp_directory_path() / ("respgate_test_recording_" + std::to_string(::getpid()));
    std::filesystem::create_directories(path);
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path, ec);
  }
};

// Runs the script and returns what it printed (a JSON document).
Json run_script(const std::string& mode, const std::filesystem::path& file) {
  const std::string command = std::string(kPython) + " '" + script_path() + "' " + mode + " '" + file.string() + "'";
  INFO(command);
  FILE* pipe = ::popen(command.c_str(), "r");
  REQUIRE(pipe != nullptr);
  std::string out;
  char chunk[4096];
  std::size_t n = 0;
  while ((n = std::fread(chunk, 1, sizeof chunk, pipe)) > 0) out.append(chunk, n);
  const int status = ::pclose(pipe);
  INFO(out);
  REQUIRE(status == 0);
  return Json::parse(out);
}

Bytes read_file(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return Bytes(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

bool same_bits(float a, float b) { return std::bit_cast<std::uint32_t>(a) == std::bit_cast<std::uint32_t>(b); }

}  // namespace

TEST_CASE("recording: header JSON round trip, bit for bit") {
  const SessionHeader h = test_header();
  const std::string json = must_header_json(h);
  std::string error;
  const auto back = header_from_json(json, ReaderLimits{}, error);
  INFO(json << "\n" << error);
  REQUIRE(back);
  check_same_header(h, *back);
  CHECK(std::signbit(back->camera.k3));    // -0.0 stays negative
  CHECK(must_header_json(*back) == json);  // equal headers give equal bytes

  // The keys the spec lists, in the camera object.
  const auto j = nlohmann::json::parse(json);
  for (const char* key : {"width", "height", "fx", "fy", "cx", "cy", "k1", "k2", "k3", "p1", "p2", "depth_unit_mm",
                          "depth_kind", "modulation_hz"}) {
    INFO(key);
    CHECK(j.at("camera").contains(key));
  }
  for (const char* key :
       {"format_version", "created_utc", "room_id", "source", "camera", "frame_rate_hz", "truth_channels"}) {
    INFO(key);
    CHECK(j.contains(key));
  }
  CHECK(j.at("format_version") == 1);

  SECTION("modulation_hz is optional") {
    SessionHeader no_mod = h;
    no_mod.modulation_hz.reset();
    const std::string text = must_header_json(no_mod);
    CHECK(text.find("modulation_hz") == std::string::npos);
    const auto parsed = header_from_json(text, ReaderLimits{}, error);
    REQUIRE(parsed);
    CHECK_FALSE(parsed->modulation_hz);
  }
  SECTION("UTF-8 strings") {
    SessionHeader u = h;
    u.room_id = "Bestrahlungsraum \xc3\xbc \xe2\x9c\x93";
    u.source.notes = "line 1\nline \"2\"\t\\";
    const auto parsed = header_from_json(must_header_json(u), ReaderLimits{}, error);
    REQUIRE(parsed);
    CHECK(parsed->room_id == u.room_id);
    CHECK(parsed->source.notes == u.source.notes);
  }
  SECTION("a non-finite number is not written, and the error names its key") {
    struct Spoiled {
      const char* key;
      void (*spoil)(SessionHeader&);
    };
    const Spoiled cases[] = {
        {"camera.fx", [](SessionHeader& b) { b.camera.fx = std::numeric_limits<double>::infinity(); }},
        {"camera.k1", [](SessionHeader& b) { b.camera.k1 = std::nan(""); }},
        {"camera.p2", [](SessionHeader& b) { b.camera.p2 = -std::numeric_limits<double>::infinity(); }},
        {"camera.depth_unit_mm", [](SessionHeader& b) { b.depth_unit_mm = std::nanf(""); }},
        {"camera.modulation_hz", [](SessionHeader& b) { b.modulation_hz = std::nan(""); }},
        {"frame_rate_hz", [](SessionHeader& b) { b.frame_rate_hz = std::nan(""); }},
    };
    for (const Spoiled& c : cases) {
      INFO(c.key);
      SessionHeader bad = h;
      c.spoil(bad);
      std::string why;
      CHECK_FALSE(header_to_json(bad, why).has_value());
      CHECK(why == std::string("session header: ") + c.key + " is not finite");
      Bytes out = {7};
      why.clear();
      CHECK_FALSE(append_file_header(out, bad, why));
      CHECK(why.find(c.key) != std::string::npos);
      CHECK(out == Bytes{7});  // unchanged
    }
  }
}

TEST_CASE("recording: header JSON checks, naming the key") {
  const auto base = nlohmann::json::parse(must_header_json(test_header()));
  auto check_error = [](const nlohmann::json& j, const std::string& expected) {
    std::string error;
    const auto h = header_from_json(j.dump(), ReaderLimits{}, error);
    INFO(j.dump() << "\n-> " << error);
    CHECK_FALSE(h);
    CHECK(error.find(expected) != std::string::npos);
  };
  auto with = [&](const char* pointer, const nlohmann::json& value) {
    auto j = base;
    j[nlohmann::json::json_pointer(pointer)] = value;
    return j;
  };
  auto without = [&](const char* key, const char* sub = nullptr) {
    auto j = base;
    if (sub != nullptr) {
      j[key].erase(sub);
    } else {
      j.erase(key);
    }
    return j;
  };
  check_error(with("/format_version", 2), "format_version");
  check_error(with("/format_version", "1"), "format_version");
  check_error(without("format_version"), "format_version");
  check_error(without("camera"), "camera");
  check_error(with("/camera", 5), "camera");
  check_error(with("/camera/width", 0), "camera.width");
  check_error(with("/camera/width", 4097), "camera.width");
  check_error(with("/camera/height", -3), "camera.height");
  check_error(with("/camera/width", 200.5), "camera.width");
  check_error(with("/camera/width", 18446744073709551615ull), "camera.width");
  check_error(with("/camera/fx", -1.0), "camera.fx");
  check_error(with("/camera/fy", 0), "camera.fy");
  check_error(with("/camera/cx", "99.5"), "camera.cx");
  check_error(without("camera", "k2"), "camera.k2");
  check_error(with("/camera/depth_unit_mm", 0.0), "camera.depth_unit_mm");
  check_error(with("/camera/depth_unit_mm", 1e300), "camera.depth_unit_mm");
  check_error(with("/camera/depth_unit_mm", 1e-300), "camera.depth_unit_mm");  // 0 as a float
  check_error(with("/camera/depth_kind", "cartesian"), "camera.depth_kind");
  check_error(with("/camera/modulation_hz", -20e6), "camera.modulation_hz");
  check_error(with("/frame_rate_hz", 0), "frame_rate_hz");
  check_error(without("frame_rate_hz"), "frame_rate_hz");
  check_error(with("/truth_channels", "phase"), "truth_channels");
  check_error(with("/truth_channels/1", 3), "truth_channels[1]");
  check_error(with("/room_id", 12), "room_id");
  check_error(with("/source/serial", nullptr), "source.serial");
  check_error(nlohmann::json::array({1, 2}), "not a JSON object");

  std::string error;
  CHECK_FALSE(header_from_json("{\"format_version\": 1,", ReaderLimits{}, error));
  CHECK(error.find("not valid JSON") != std::string::npos);
  CHECK_FALSE(header_from_json("", ReaderLimits{}, error));
  ReaderLimits small;
  small.max_width = 5;
  CHECK_FALSE(header_from_json(base.dump(), small, error));  // width 6
  CHECK(error.find("camera.width") != std::string::npos);

  SECTION("unknown keys are ignored, optional ones may be absent, null modulation_hz is none") {
    auto j = base;
    j["future_key"] = {{"nested", {1, 2, 3}}};
    j["camera"]["lens"] = "C-mount";
    j["camera"]["modulation_hz"] = nullptr;
    j.erase("created_utc");
    j.erase("room_id");
    j.erase("source");
    j.erase("truth_channels");
    const auto h = header_from_json(j.dump(), ReaderLimits{}, error);
    INFO(error);
    REQUIRE(h);
    CHECK_FALSE(h->modulation_hz);
    CHECK(h->truth_channels.empty());
    CHECK(h->room_id.empty());
    CHECK(h->source.kind == "sim");
    CHECK(h->camera.width == 6);
  }
  SECTION("integers where doubles are expected") {
    const auto h = header_from_json(with("/camera/fx", 275).dump(), ReaderLimits{}, error);
    REQUIRE(h);
    CHECK(h->camera.fx == 275.0);
  }
}

TEST_CASE("recording: the camera's JSON form is the header's camera, and names the bad field by its path") {
  const SessionHeader header = test_header();
  std::string error;
  const auto camera = camera_to_json(header.camera, "camera.", error);
  REQUIRE(camera);
  // The header's camera object begins with exactly these keys, in this order, with these bytes.
  const std::string header_json = *header_to_json(header, error);
  std::string camera_keys = camera->dump();
  camera_keys.pop_back();  // the closing brace: the header's camera goes on with depth_unit_mm
  CHECK(header_json.find("\"camera\":" + camera_keys + ",\"depth_unit_mm\"") != std::string::npos);
  const std::vector<std::string> order = {"width", "height", "fx", "fy", "cx", "cy", "k1", "k2", "k3", "p1", "p2"};
  std::vector<std::string> keys;
  for (const auto& item : camera->items()) keys.push_back(item.key());
  CHECK(keys == order);

  const auto back = camera_from_json(Json(*camera), "camera.", 4096, 4096, error);
  REQUIRE(back);
  CHECK(same_bits(back->fx, header.camera.fx));
  CHECK(same_bits(back->cx, header.camera.cx));
  CHECK(same_bits(back->k1, header.camera.k1));
  CHECK(back->width == header.camera.width);

  // One check, one message: the prefix is the only difference between where the object sits.
  Json bad = Json(*camera);
  bad["fx"] = -1.0;
  CHECK_FALSE(camera_from_json(bad, "", 4096, 4096, error));
  CHECK(error == "fx must be a positive finite number (got -1)");
  CHECK_FALSE(camera_from_json(bad, "camera.", 4096, 4096, error));
  CHECK(error == "camera.fx must be a positive finite number (got -1)");
  Json header_bad = Json::parse(header_json);
  header_bad["camera"]["fx"] = -1.0;
  CHECK_FALSE(header_from_json(header_bad.dump(), ReaderLimits{}, error));
  CHECK(error == "camera.fx must be a positive finite number (got -1)");
  bad = Json(*camera);
  bad.erase("p2");
  CHECK_FALSE(camera_from_json(bad, "", 4096, 4096, error));
  CHECK(error == "p2 is missing");
  bad = Json(*camera);
  bad["height"] = 4097;
  CHECK_FALSE(camera_from_json(bad, "", 4096, 4096, error));
  CHECK(error == "height = 4097 is out of range [1, 4096]");

  CameraIntrinsics nan_camera = header.camera;
  nan_camera.k3 = std::numeric_limits<double>::quiet_NaN();
  CHECK_FALSE(camera_to_json(nan_camera, "", error));
  CHECK(error == "k3 is not finite");
}

TEST_CASE("recording python: a file written by the independent implementation") {
  TempDir dir;
  const auto file = dir.path / "python.rgrec";
  const Json placed = run_script("write", file);
  const Bytes bytes = read_file(file);
  REQUIRE(bytes.size() == placed.at("size").get<std::size_t>());

  MemoryByteSource source(bytes);
  RecordingReader reader(source);
  REQUIRE(reader.open());
  const SessionHeader& h = reader.header();
  CHECK(h.format_version == 1);
  CHECK(h.created_utc == "2024-05-01T12:34:56.789Z");
  CHECK(h.room_id == "Raum \xc3\xbc-3 \xe2\x9c\x93");
  CHECK(h.source.kind == "sim");
  CHECK(h.source.model == "independent-py");
  CHECK(h.source.serial == "PY-0001");
  CHECK(h.source.notes == "written by independent_writer.py");
  CHECK(h.camera.width == 6);
  CHECK(h.camera.height == 4);
  CHECK(same_bits(h.camera.fx, 0x1.13456789abcdfp+8));
  CHECK(same_bits(h.camera.fy, 275.0 / 3.0));
  CHECK(same_bits(h.camera.cx, 2.5000000000000004));
  CHECK(same_bits(h.camera.cy, 1.4999999999999998));
  CHECK(same_bits(h.camera.k1, -0.12345678901234567));
  CHECK(same_bits(h.camera.k2, 1e-300));
  CHECK(same_bits(h.camera.k3, -0.0));
  CHECK(same_bits(h.camera.p1, 5e-324));
  CHECK(same_bits(h.camera.p2, -0x1.fffffffffffffp+1023));
  CHECK(same_bits(h.depth_unit_mm, 0.25f));
  CHECK(h.depth_kind == "z");
  REQUIRE(h.modulation_hz);
  CHECK(same_bits(*h.modulation_hz, 20e6 + 0.1));
  CHECK(same_bits(h.frame_rate_hz, 30000.0 / 1001.0));
  CHECK(h.truth_channels == std::vector<std::string>{"thorax.displacement_mm", "abdomen.volume_ml", "phase"});

  const Json& expected = placed.at("records");
  std::size_t index = 0;
  RecordView r;
  std::string error;
  Frame frame;
  TruthValues truth;
  RawPhaseFrame raw;
  auto next = [&](std::uint16_t type, std::int64_t t_ns) {
    REQUIRE(reader.next(r));
    INFO("record " << index);
    CHECK(r.offset == expected.at(index).at("offset").get<std::uint64_t>());
    CHECK(r.type == type);
    CHECK(r.type == expected.at(index).at("type").get<std::uint16_t>());
    CHECK(r.t_ns == t_ns);
    ++index;
  };
  for (std::uint64_t k = 0; k < 3; ++k) {
    const std::uint64_t seq = 1000 + k;
    const std::int64_t t_ns = kT0 + static_cast<std::int64_t>(k) * kDt;
    next(1, t_ns);
    REQUIRE(decode_frame(r, reader.limits(), h.depth_unit_mm, frame, error));
    CHECK(frame.seq == seq);
    CHECK(frame.capture_ns == t_ns);
    REQUIRE(frame.width == 6);
    REQUIRE(frame.height == 4);
    for (std::uint32_t i = 0; i < 24; ++i) {
      INFO("pixel " << i);
      CHECK(frame.depth[i] == depth_pattern(i, seq));
      CHECK(frame.amplitude[i] == amplitude_pattern(i, seq));
    }
    next(2, t_ns);
    REQUIRE(decode_truth(r, reader.limits(), truth, error));
    CHECK(truth.seq == seq);
    REQUIRE(truth.count == 3);
    const double kd = static_cast<double>(k);
    CHECK(same_bits(truth.values[0], static_cast<float>(0.1 + kd)));
    CHECK(same_bits(truth.values[1], static_cast<float>(-0.0025 * (kd + 1))));
    CHECK(same_bits(truth.values[2], static_cast<float>(kd / 4)));
    if (k == 0) {
      next(3, kT0 + kDt / 2);
      const Json event = Json::parse(payload_text(r));
      CHECK(event.at("kind") == "cough");
      CHECK(event.at("note") == "H\xc3\xbcsteln \xe2\x9c\x93");
      CHECK(event.at("seq") == 1000);
      next(4, kT0 + kDt / 2 + 1);
      const Json signals = Json::parse(payload_text(r));
      CHECK(signals.at("gate") == true);
      CHECK(signals.at("signal_mm") == 1.25);
      CHECK(signals.at("phase") == 0.5);
    }
  }
  next(5, kT0 + 3 * kDt);
  REQUIRE(decode_raw_phase(r, reader.limits(), raw, error));
  CHECK(raw.seq == 2000);
  REQUIRE(raw.width == 3);
  REQUIRE(raw.height == 2);
  for (std::uint32_t k = 0; k < 4; ++k) {
    for (std::uint32_t i = 0; i < 6; ++i) CHECK(raw.samples[k][i] == raw_pattern(k, i, 2000));
  }
  next(42, kT0 + 3 * kDt + 5);
  CHECK(payload_text(r) == std::string_view("future record type\0\xff", 20));
  CHECK_FALSE(reader.next(r));
  CHECK(index == expected.size());

  // Its two defects: 5 bytes of garbage, then a FRAME cut off in its pixels.
  REQUIRE(reader.issues().size() == 2);
  CHECK(reader.issues()[0].offset == placed.at("garbage_offset").get<std::uint64_t>());
  CHECK(reader.issues()[0].message.find("5 bytes of garbage") != std::string::npos);
  CHECK(reader.issues()[1].offset == placed.at("truncated_offset").get<std::uint64_t>());
  CHECK(reader.issues()[1].message.find("cut off") != std::string::npos);
  CHECK(reader.records_read() == 10);
  CHECK(reader.records_skipped() == 1);
}

TEST_CASE("recording python: the independent implementation reads a file written here") {
  TempDir dir;
  const auto file = dir.path / "cpp.rgrec";
  SessionHeader header = test_header();
  header.camera.width = 5;
  header.camera.height = 4;
  header.room_id = "Bunker \xc3\xa4 2";
  Bytes bytes;
  must_append_file_header(bytes, header);
  std::vector<std::size_t> offsets;
  const Frame f1 = pattern_frame(41, -77, 5, 4);
  const Frame f2 = pattern_frame(42, 33'333'256, 5, 4);
  offsets.push_back(bytes.size());
  must_append_frame(bytes, f1);
  offsets.push_back(bytes.size());
  must_append_truth(bytes, f1);
  offsets.push_back(bytes.size());
  must_append_event(bytes, 10, R"({"kind":"patient_shift","text":"\u00fc","mm":3.5})");
  offsets.push_back(bytes.size());
  must_append_signals(bytes, 11, R"({"seq":41,"gate":false,"hold_reasons":["no_patient"]})");
  offsets.push_back(bytes.size());
  must_append_raw_phase(bytes, pattern_raw(41, 12, 2, 3));
  offsets.push_back(bytes.size());
  const std::uint8_t unknown[] = {0xde, 0xad, 0xbe, 0xef};
  append_record(bytes, 300, 0, 13, unknown, sizeof unknown);
  const std::size_t garbage_at = bytes.size();
  for (const char c : std::string("garbage")) bytes.push_back(static_cast<std::uint8_t>(c));
  const std::size_t bad_crc_at = bytes.size();
  must_append_event(bytes, 14, R"({"kind":"note"})");
  bytes[bytes.size() - 1] ^= 0x80;
  offsets.push_back(bytes.size());
  must_append_frame(bytes, f2);
  const std::size_t cut_at = bytes.size();
  must_append_frame(bytes, pattern_frame(43, 66'666'589, 5, 4));
  bytes.resize(cut_at + 30);
  {
    std::ofstream out(file, std::ios::binary);
    out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  }

  const Json summary = run_script("read", file);
  const Json& h = summary.at("header");
  CHECK(h.at("format_version") == 1);
  CHECK(h.at("room_id") == header.room_id);
  CHECK(h.at("created_utc") == header.created_utc);
  CHECK(h.at("source").at("serial") == header.source.serial);
  const Json& c = h.at("camera");
  CHECK(c.at("width") == 5);
  CHECK(c.at("height") == 4);
  // Doubles went C++ -> JSON -> Python float -> repr -> JSON -> C++: still the same bits.
  CHECK(same_bits(c.at("fx").get<double>(), header.camera.fx));
  CHECK(same_bits(c.at("fy").get<double>(), header.camera.fy));
  CHECK(same_bits(c.at("cx").get<double>(), header.camera.cx));
  CHECK(same_bits(c.at("cy").get<double>(), header.camera.cy));
  CHECK(same_bits(c.at("k1").get<double>(), header.camera.k1));
  CHECK(same_bits(c.at("k2").get<double>(), header.camera.k2));
  CHECK(same_bits(c.at("k3").get<double>(), header.camera.k3));
  CHECK(same_bits(c.at("p1").get<double>(), header.camera.p1));
  CHECK(same_bits(c.at("p2").get<double>(), header.camera.p2));
  CHECK(same_bits(static_cast<float>(c.at("depth_unit_mm").get<double>()), header.depth_unit_mm));
  CHECK(c.at("depth_kind") == "radial");
  CHECK(same_bits(c.at("modulation_hz").get<double>(), *header.modulation_hz));
  CHECK(same_bits(h.at("frame_rate_hz").get<double>(), header.frame_rate_hz));
  CHECK(h.at("truth_channels") == Json(header.truth_channels));

  const Json& records = summary.at("records");
  REQUIRE(records.size() == offsets.size());
  for (std::size_t i = 0; i < offsets.size(); ++i) {
    INFO("record " << i);
    CHECK(records[i].at("offset") == offsets[i]);
  }
  auto check_frame = [](const Json& r, const Frame& f) {
    CHECK(r.at("type") == 1);
    CHECK(r.at("t_ns") == f.capture_ns);
    CHECK(r.at("seq") == f.seq);
    CHECK(r.at("width") == f.width);
    CHECK(r.at("height") == f.height);
    CHECK(r.at("depth").get<std::vector<std::uint16_t>>() == f.depth);
    CHECK(r.at("amplitude").get<std::vector<std::uint16_t>>() == f.amplitude);
  };
  check_frame(records[0], f1);
  CHECK(records[1].at("type") == 2);
  CHECK(records[1].at("seq") == 41);
  CHECK(records[1].at("t_ns") == -77);
  const auto values = records[1].at("values").get<std::vector<double>>();
  REQUIRE(values.size() == 3);
  for (std::size_t i = 0; i < 3; ++i) CHECK(same_bits(static_cast<float>(values[i]), f1.truth[i]));
  CHECK(records[2].at("type") == 3);
  CHECK(records[2].at("t_ns") == 10);
  CHECK(records[2].at("json").at("kind") == "patient_shift");
  CHECK(records[2].at("json").at("text") == "\xc3\xbc");
  CHECK(records[3].at("type") == 4);
  CHECK(records[3].at("json").at("hold_reasons") == Json::array({"no_patient"}));
  CHECK(records[4].at("type") == 5);
  CHECK(records[4].at("t_ns") == 12);
  CHECK(records[4].at("width") == 2);
  CHECK(records[4].at("height") == 3);
  const RawPhaseFrame raw = pattern_raw(41, 12, 2, 3);
  for (std::size_t k = 0; k < 4; ++k)
    CHECK(records[4].at("samples").at(k).get<std::vector<std::uint16_t>>() == raw.samples[k]);
  CHECK(records[5].at("type") == 300);
  CHECK(records[5].at("payload_hex") == "deadbeef");
  check_frame(records[6], f2);

  const Json& issues = summary.at("issues");
  REQUIRE(issues.size() == 3);
  CHECK(issues[0].at("offset") == garbage_at);
  CHECK(issues[1].at("offset") == bad_crc_at);
  CHECK(issues[1].at("message") == "CRC mismatch");
  CHECK(issues[2].at("offset") == cut_at);

  // And this reader agrees with it.
  const ReadResult ours = read_all(bytes);
  REQUIRE(ours.records.size() == records.size());
  REQUIRE(ours.issues.size() == 3);
  for (std::size_t i = 0; i < 3; ++i) CHECK(ours.issues[i].offset == issues[i].at("offset").get<std::uint64_t>());
}
