// Benchmark / report: how much the distance calibration removes of the simulated
// intensity-related distance error. Builds a calibration on the phantom (boards of 8 grey
// levels at 1.0, 1.2, 1.4 m, 8 stripe shifts each, raw phase samples decoded by core), then
// measures a striped board at distances between and beyond the calibration distances, with
// and without the calibration: mean signed error and mean absolute bias per pixel (of the
// temporal mean), plane-fit RMS of the temporal-mean surface and of single frames.
//   bench_calibration [frames_per_board=40] [intensity_bias_mm=30] [eval_frames=60]
#include <chrono>
#include <cstdio>
#include <cstdlib>

#include "drivers/sim/sim_calibration.hpp"
#include "drivers/sim/sim_phantom.hpp"

using namespace respgate;

int main(int argc, char** argv) {
  SimCalibrationParams p;
  p.frames_per_board = argc > 1 ? std::atoi(argv[1]) : 40;
  p.camera.raw_phase = true;
  p.camera.intensity_bias_mm = argc > 2 ? std::atof(argv[2]) : 30.0;
  const int eval_frames = argc > 3 ? std::atoi(argv[3]) : 60;
  const auto t0 = std::chrono::steady_clock::now();
  std::string error;
  const auto cal = calibrate_on_phantom(p, error);
  const double build_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (!cal) {
    std::fprintf(stderr, "calibration failed: %s\n", error.c_str());
    return 1;
  }
  std::printf(
      "calibration: %dx%d, block %d, %d levels x %d distances, %d frames per board (24 boards), bias %.1f mm, %.1f s\n",
      cal->width(), cal->height(), cal->block_size(), cal->levels(), cal->layers(), p.frames_per_board,
      p.camera.intensity_bias_mm, build_s);
  std::printf("%8s %6s | %28s | %28s | %28s | %28s\n", "board mm", "shift", "mean signed error mm (w/o, w)",
              "mean |bias| mm (w/o, w, x)", "plane RMS mean img (w/o, w, x)", "plane RMS 1 frame (w/o, w)");
  for (const double d : {1100.0, 1300.0, 1000.0, 1400.0, 1250.0}) {
    const double shift = 0.5;  // stripes between the calibration positions
    const BoardErrorStats a = measure_board(p.camera, d, shift, eval_frames, nullptr);
    const BoardErrorStats b = measure_board(p.camera, d, shift, eval_frames, &*cal);
    std::printf("%8.0f %6.1f | %13.2f %14.2f | %8.2f %8.2f %9.1fx | %8.2f %8.2f %9.1fx | %13.2f %14.2f\n", d, shift,
                a.mean_signed_error_mm, b.mean_signed_error_mm, a.mean_abs_bias_mm, b.mean_abs_bias_mm,
                a.mean_abs_bias_mm / b.mean_abs_bias_mm, a.plane_rms_mm, b.plane_rms_mm,
                a.plane_rms_mm / b.plane_rms_mm, a.frame_plane_rms_mm, b.frame_plane_rms_mm);
  }
  // Cost of apply() per frame (the pipeline's calibration stage).
  {
    PhantomConfig pc = p.camera;
    pc.realtime_pacing = false;
    SimPhantom ph(pc);
    Frame f, work;
    f.resize(pc.width, pc.height);
    work.resize(pc.width, pc.height);
    (void)ph.read(f, std::chrono::seconds(1));
    constexpr int kReps = 200;
    const auto a0 = std::chrono::steady_clock::now();
    for (int k = 0; k < kReps; ++k) {
      work.depth = f.depth;
      work.amplitude = f.amplitude;
      work.depth_unit_mm = f.depth_unit_mm;
      cal->apply(work);
    }
    const double us = std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - a0).count() / kReps;
    std::printf("apply(): %.0f us per %dx%d frame (patient scene, copy included)\n", us, pc.width, pc.height);
  }
  return 0;
}
