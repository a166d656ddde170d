// Writes the seed corpus of fuzz_recording_reader with the real writer: small files that
// between them hold every record type, the optional header keys, a run of garbage, a bad CRC
// and a cut-off last record. Usage: recording_seeds DIR
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "core/recording/recording_writer.hpp"

using namespace respgate;
using namespace respgate::recording;

namespace {

SessionHeader header(int w, int h, bool full) {
  SessionHeader s;
  s.camera.width = w;
  s.camera.height = h;
  s.camera.fx = s.camera.fy = 3.5;
  s.camera.cx = 1.5;
  s.camera.cy = 0.5;
  if (full) {
    s.created_utc = "2024-05-01T12:00:00Z";
    s.room_id = "r1";
    s.source = {"sim", "m", "s", ""};
    s.camera.k1 = -0.125;
    s.modulation_hz = 20e6;
    s.depth_kind = "z";
    s.truth_channels = {"thorax.displacement_mm", "phase"};
  } else {
    s.source = {"sim", "", "", ""};
  }
  return s;
}

Frame frame(std::uint64_t seq, int w, int h) {
  Frame f;
  f.seq = seq;
  f.capture_ns = static_cast<std::int64_t>(seq) * 50'000'000;
  f.resize(w, h);
  for (std::size_t i = 0; i < f.pixel_count(); ++i) {
    f.depth[i] = static_cast<std::uint16_t>(1000 + 37 * i + seq);
    f.amplitude[i] = static_cast<std::uint16_t>(200 + 11 * i);
  }
  f.truth_count = 2;
  f.truth[0] = 1.5f;
  f.truth[1] = 0.25f;
  return f;
}

RawPhaseFrame raw(std::uint64_t seq, int w, int h) {
  RawPhaseFrame r;
  r.seq = seq;
  r.capture_ns = static_cast<std::int64_t>(seq) * 50'000'000;
  r.resize(w, h);
  for (std::size_t k = 0; k < 4; ++k) {
    for (std::size_t i = 0; i < r.pixel_count(); ++i) r.samples[k][i] = static_cast<std::uint16_t>(500 * k + i);
  }
  return r;
}

// Every seed record is valid: a refusal is a bug in this program, reported with the writer's reason.
void written(bool ok, const std::string& error) {
  if (ok) return;
  std::fprintf(stderr, "recording_seeds: the writer refused a seed record: %s\n", error.c_str());
  std::exit(1);
}

void save(const std::filesystem::path& dir, const char* name, const Bytes& bytes) {
  std::ofstream out(dir / name, std::ios::binary);
  out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s DIR\n", argv[0]);
    return 2;
  }
  const std::filesystem::path dir = argv[1];
  std::filesystem::create_directories(dir);
  const std::uint8_t unknown[] = {9, 8, 7};
  std::string error;

  Bytes b;
  written(append_file_header(b, header(3, 2, false), error), error);
  save(dir, "header_only", b);

  const Bytes head = b;
  b = head;
  written(append_frame(b, frame(1, 3, 2), error), error);
  written(append_truth(b, frame(1, 3, 2), error), error);
  save(dir, "frame_truth", b);

  b = head;
  written(append_event(b, 5, R"({"kind":"cough"})", error), error);
  written(append_signals(b, 6, R"({"seq":1,"gate":true,"phase":0.5})", error), error);
  append_record(b, 42, 0, 7, unknown, sizeof unknown);
  save(dir, "json_unknown", b);

  b = head;
  written(append_raw_phase(b, raw(2, 3, 2), error), error);
  save(dir, "raw_phase", b);

  // Everything, with defects: garbage, a bad CRC, a cut-off last record.
  b.clear();
  written(append_file_header(b, header(2, 2, true), error), error);
  written(append_frame(b, frame(1, 2, 2), error), error);
  written(append_truth(b, frame(1, 2, 2), error), error);
  written(append_event(b, 60'000'000, R"({"kind":"note","text":"x"})", error), error);
  for (const char c : std::string("junk")) b.push_back(static_cast<std::uint8_t>(c));
  written(append_signals(b, 70'000'000, R"({"gate":false})", error), error);
  b[b.size() - 2] ^= 0x20;  // its CRC
  written(append_raw_phase(b, raw(2, 2, 2), error), error);
  append_record(b, 9, 0, 80'000'000, unknown, sizeof unknown);
  written(append_frame(b, frame(3, 2, 2), error), error);
  b.resize(b.size() - 9);
  save(dir, "defects", b);
  return 0;
}
