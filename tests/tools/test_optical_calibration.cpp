// respgate-calibrate optical on simulated checkerboard views of a camera with known optics:
// the recovered intrinsics and distortion against the truth, views without a board refused by
// name, and the intrinsics file's loader refusing bad files by what is wrong with them.
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <random>
#include <sstream>
#include <string>

#include <catch2/catch.hpp>

#include "core/camera/model_difference.hpp"
#include "core/recording/recording_writer.hpp"
#include "drivers/calibration/intrinsics_file.hpp"
#include "drivers/sim/sim_checkerboard.hpp"
#include "tests/tools/tool_run.hpp"

namespace respgate {
namespace {

using test::binary_dir;
using test::calibrate_path;
using test::read_bytes;
using test::run;
using test::temp_path;

// A wide-angle ToF lens with clear barrel distortion and a little decentring.
CameraIntrinsics true_camera() {
  CameraIntrinsics k = CameraIntrinsics::with_fov(320, 240, 60.0);
  k.k1 = -0.20;
  k.k2 = 0.08;
  k.k3 = -0.01;
  k.p1 = 0.001;
  k.p2 = -0.0008;
  return k;
}

constexpr int kBoardViews = 24;

// Frames 1 .. board_views show the board, then one without it (blank_seq: the board out of
// sight) and a broken frame of random amplitudes (garbage_seq).
struct ViewSession {
  std::string path;
  std::vector<CheckerboardPose> poses;  // of frames 1 .. board_views
  std::uint64_t blank_seq = 0;
  std::uint64_t garbage_seq = 0;
};

ViewSession write_view_session(const CheckerboardSpec& board, const CheckerboardCamera& camera, int board_views) {
  ViewSession s{temp_path("views.rgrec"), checkerboard_view_poses(board, camera.intrinsics, board_views),
                static_cast<std::uint64_t>(board_views) + 1, static_cast<std::uint64_t>(board_views) + 2};
  recording::SessionHeader header;
  header.created_utc = "2026-01-01T00:00:00Z";
  header.room_id = "test";
  header.source.kind = "sim";
  header.source.model = "checkerboard views";
  header.camera = camera.intrinsics;
  header.depth_unit_mm = camera.depth_unit_mm;
  header.frame_rate_hz = 1.0;
  recording::Bytes bytes;
  std::string error;
  REQUIRE(recording::append_file_header(bytes, header, error));
  const auto append = [&](Frame& f) {
    f.capture_ns = static_cast<std::int64_t>(f.seq) * 1'000'000'000;
    REQUIRE(recording::append_frame(bytes, f, error));
  };
  for (std::size_t i = 0; i < s.poses.size(); ++i) {
    Frame f = render_checkerboard(board, s.poses[i], camera, i + 1);
    append(f);
  }
  CheckerboardPose behind;  // the board behind the camera: only the wall is seen
  behind.board_to_camera.translation() = Eigen::Vector3d(0.0, 0.0, -1000.0);
  Frame blank = render_checkerboard(board, behind, camera, s.blank_seq);
  append(blank);
  Frame garbage = render_checkerboard(board, behind, camera, s.garbage_seq);
  std::mt19937_64 rng(7);
  for (auto& a : garbage.amplitude) a = static_cast<std::uint16_t>(rng() & 0xffffU);
  append(garbage);
  std::ofstream(s.path, std::ios::binary)
      .write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  return s;
}

double relative_error_percent(double value, double truth) { return 100.0 * std::abs(value - truth) / std::abs(truth); }

}  // namespace

TEST_CASE("optical calibration recovers known intrinsics and distortion and refuses views without a board by name") {
  const CheckerboardSpec board;
  CheckerboardCamera camera;
  camera.intrinsics = true_camera();
  const ViewSession session = write_view_session(board, camera, kBoardViews);
  const std::string out_json = temp_path("intrinsics.json");
  std::string output;
  const int rc = run(calibrate_path() + " optical --session " + session.path + " --out " + out_json, output);
  INFO(output);
  REQUIRE(rc == 0);

  std::string error;
  const auto cal = load_intrinsics_calibration(out_json, error);
  INFO(error);
  REQUIRE(cal);
  const CameraIntrinsics& got = cal->camera;
  const CameraIntrinsics& want = camera.intrinsics;

  // The views without a board are refused, by name, and not used.
  for (const std::uint64_t seq : {session.blank_seq, session.garbage_seq}) {
    const std::string name = "frame " + std::to_string(seq);
    CHECK(output.find(name + " ") != std::string::npos);
    CHECK(output.find("REFUSED   board of 9x6 inner corners not found") != std::string::npos);
    CHECK(std::find(cal->views_used.begin(), cal->views_used.end(), name) == cal->views_used.end());
    const auto line_at = output.find(name + " ");
    CHECK(output.substr(line_at, output.find('\n', line_at) - line_at).find("REFUSED") != std::string::npos);
  }
  // All but one of the board views (a close board tilted 30 degrees both ways, at the image's
  // lower edge, which neither finder sees).
  CHECK(cal->views_used.size() >= 22);

  // Where the used views had corners: the radius the distortion is measured over.
  double corner_radius_px = 0.0;
  for (const std::string& name : cal->views_used) {
    const auto seq = std::stoul(name.substr(6));
    for (const Eigen::Vector2d& p : checkerboard_corners_px(board, session.poses[seq - 1], want))
      corner_radius_px = std::max(corner_radius_px, (p - Eigen::Vector2d(want.cx, want.cy)).norm());
  }
  const ModelDifference seen = model_difference(want, got, 2, corner_radius_px);
  const ModelDifference whole = model_difference(want, got, 2);
  const double image_radius_px = std::hypot(want.cx, want.cy);
  std::printf(
      "optical calibration, %dx%d, %zu of %d views used, overall reprojection error %.3f px:\n"
      "  fx %.3f (true %.3f, %.3f %%)  fy %.3f (%.3f, %.3f %%)  cx %.3f (%.3f, %.3f %%)  cy %.3f (%.3f, %.3f %%)\n"
      "  k1 %.4f (%.4f)  k2 %.4f (%.4f)  k3 %.4f (%.4f)  p1 %.5f (%.5f)  p2 %.5f (%.5f)\n"
      "  distortion vs truth: max %.3f px within the corners' radius (%.0f of %.0f px), %.3f px over the whole image\n"
      "  rays vs truth:       max %.3f px within the corners' radius, %.3f px over the whole image\n",
      want.width, want.height, cal->views_used.size(), kBoardViews + 2, cal->rms_px, got.fx, want.fx,
      relative_error_percent(got.fx, want.fx), got.fy, want.fy, relative_error_percent(got.fy, want.fy), got.cx,
      want.cx, relative_error_percent(got.cx, want.cx), got.cy, want.cy, relative_error_percent(got.cy, want.cy),
      got.k1, want.k1, got.k2, want.k2, got.k3, want.k3, got.p1, want.p1, got.p2, want.p2, seen.max_distortion_px,
      corner_radius_px, image_radius_px, whole.max_distortion_px, seen.max_ray_px, whole.max_ray_px);
  CHECK(relative_error_percent(got.fx, want.fx) <= 0.5);
  CHECK(relative_error_percent(got.fy, want.fy) <= 0.5);
  CHECK(relative_error_percent(got.cx, want.cx) <= 0.5);
  CHECK(relative_error_percent(got.cy, want.cy) <= 0.5);
  CHECK(seen.max_distortion_px <= 0.2);
  // Over the whole image the fit extrapolates beyond the last corner (176 of 199 px): the
  // requirement's 0.2 px. Here 0.07 px; 0.05-0.19 px over 24 to 36 views and noise seeds.
  CHECK(whole.max_distortion_px <= 0.2);
  CHECK(cal->rms_px < 0.3);
  std::remove(out_json.c_str());
  std::remove(session.path.c_str());
}

TEST_CASE("optical calibration refuses a frame number not in the session, and too few views with a board") {
  const CheckerboardSpec board;
  CheckerboardCamera camera;
  camera.intrinsics = true_camera();
  const ViewSession session = write_view_session(board, camera, 3);
  const std::string out_json = temp_path("intrinsics.json");
  std::string output;
  CHECK(run(calibrate_path() + " optical --session " + session.path + " --frames 1 2 999 --out " + out_json, output) !=
        0);
  CHECK(output.find("no frame 999") != std::string::npos);
  CHECK(run(calibrate_path() + " optical --session " + session.path + " --out " + out_json, output) != 0);
  INFO(output);
  CHECK(output.find("3 usable views, at least 6 are needed") != std::string::npos);
  CHECK(output.find("frame " + std::to_string(session.blank_seq) + " ") != std::string::npos);
  CHECK(!std::ifstream(out_json).good());
  std::remove(session.path.c_str());
}

TEST_CASE("the intrinsics file loader names what is wrong with a file") {
  const std::string path = temp_path("bad-intrinsics.json");
  const auto refused_because = [&](const std::string& text) {
    std::ofstream(path) << text;
    std::string error;
    const auto cal = load_intrinsics_calibration(path, error);
    CHECK(!cal);
    return error;
  };
  const std::string good_head =
      R"({"format": "respgate-camera-intrinsics", "version": 1, "width": 200, "height": 200,)";
  const std::string good_tail =
      R"("fy": 275, "cx": 99.5, "cy": 99.5, "k1": 0, "k2": 0, "k3": 0, "p1": 0, "p2": 0, "rms_px": 0.1})";
  CHECK(refused_because("not json").find("not a JSON object") != std::string::npos);
  CHECK(refused_because(R"({"format": "something else"})").find("format") != std::string::npos);
  CHECK(refused_because(good_head + good_tail).find("fx is missing") != std::string::npos);
  CHECK(refused_because(good_head + R"("fx": "275", )" + good_tail).find("fx must be a number (got \"275\")") !=
        std::string::npos);
  CHECK(refused_because(good_head + R"("fx": -1, )" + good_tail).find("fx must be a positive finite number (got -1)") !=
        std::string::npos);
  std::string v2 = good_head + R"("fx": 275, )" + good_tail;
  v2.replace(v2.find("\"version\": 1"), 12, "\"version\": 2");
  CHECK(refused_because(v2).find("version 2 is not supported") != std::string::npos);

  IntrinsicsCalibration written;
  written.camera = true_camera();
  written.rms_px = 0.08;
  written.views_used = {"frame 1", "frame 2"};
  std::string error;
  REQUIRE(save_intrinsics_calibration(written, path, error));
  const auto read = load_intrinsics_calibration(path, error);
  REQUIRE(read);
  CHECK(read->camera.fx == written.camera.fx);
  CHECK(read->camera.k3 == written.camera.k3);
  CHECK(read->camera.p2 == written.camera.p2);
  CHECK(read->views_used == written.views_used);
  std::remove(path.c_str());
}

}  // namespace respgate
