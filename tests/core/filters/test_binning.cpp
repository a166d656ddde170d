// Binning (core/filters/binning.hpp): the binned camera model, the block rules (mean of the
// valid pixels, too few valid, an occluding edge, masked pixels), the automatic factor, the
// chain's binned output, and the pipeline on a binned 640x480 phantom.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdint>
#include <vector>

#include "core/filters/binning.hpp"
#include "core/filters/filter_chain.hpp"
#include "core/pipeline/pipeline.hpp"
#include "drivers/sim/sim_phantom.hpp"
#include "tests/support/allocation_counter.hpp"
#include "tests/support/statistics.hpp"

using namespace respgate;

namespace {

constexpr float kUnit = 0.25f;  // mm per depth LSB

Frame frame_of(int w, int h, std::uint16_t depth_lsb, std::uint16_t amplitude) {
  Frame f;
  f.resize(w, h);
  f.depth_unit_mm = kUnit;
  std::fill(f.depth.begin(), f.depth.end(), depth_lsb);
  std::fill(f.amplitude.begin(), f.amplitude.end(), amplitude);
  return f;
}

struct Block {  // the four pixels of the top-left 2x2 block
  std::uint16_t d[4];
  std::uint16_t a[4];
};

Frame with_block(const Block& b) {
  Frame f = frame_of(4, 4, 4000, 1000);
  const std::size_t idx[4] = {f.index(0, 0), f.index(1, 0), f.index(0, 1), f.index(1, 1)};
  for (int k = 0; k < 4; ++k) {
    f.depth[idx[k]] = b.d[k];
    f.amplitude[idx[k]] = b.a[k];
  }
  return f;
}

struct Binned {
  std::uint16_t depth = 0, amplitude = 0;
  std::size_t masked = 0;
};

Binned bin_top_left(const Block& b, InvalidMaskParams mask = {}, double edge_mm = 30.0) {
  const Frame in = with_block(b);
  Frame out;
  out.resize(2, 2);
  const FrameBinner binner(2, edge_mm, mask);
  Binned r;
  r.masked = binner.apply(in, out);
  r.depth = out.depth[0];
  r.amplitude = out.amplitude[0];
  return r;
}

}  // namespace

TEST_CASE("binning: the binned camera sees a point at the centre of the block of camera pixels that see it") {
  CameraIntrinsics camera = CameraIntrinsics::with_fov(640, 480, 70.0);
  camera.k1 = -0.12;
  camera.k2 = 0.03;
  camera.p1 = 0.001;
  const CameraIntrinsics binned = binned_intrinsics(camera, 2);
  CHECK(binned.width == 320);
  CHECK(binned.height == 240);
  for (const Eigen::Vector3d& p :
       {Eigen::Vector3d(0, 0, 1000), Eigen::Vector3d(-350, 210, 1200), Eigen::Vector3d(400, -300, 900)}) {
    const Eigen::Vector2d full = camera.project(p), small = binned.project(p);
    CHECK(small.x() == Approx((full.x() - 0.5) / 2.0).margin(1e-9));
    CHECK(small.y() == Approx((full.y() - 0.5) / 2.0).margin(1e-9));
  }
  // Binned pixel (10, 7) covers camera pixels 20-21 x 14-15: its ray is theirs at the centre.
  const Eigen::Vector3d ray_binned = binned.unproject({10.0, 7.0});
  const Eigen::Vector3d ray_centre = camera.unproject({20.5, 14.5});
  CHECK((ray_binned - ray_centre).norm() < 1e-9);
  CHECK(binned_intrinsics(camera, 1).fx == camera.fx);
}

TEST_CASE("binning: automatic above 320x240 pixels, and as configured otherwise") {
  const BinningParams automatic;
  CHECK(binning_factor(automatic, 176, 144) == 1);
  CHECK(binning_factor(automatic, 320, 240) == 1);
  CHECK(binning_factor(automatic, 512, 424) == 2);
  CHECK(binning_factor(automatic, 640, 480) == 2);
  BinningParams fixed;
  fixed.factor = 1;
  CHECK(binning_factor(fixed, 640, 480) == 1);
  fixed.factor = 3;
  CHECK(binning_factor(fixed, 200, 200) == 3);
  FilterConfig bad;
  bad.binning.factor = 5;
  CHECK(bad.check().find("binning") != std::string::npos);
  CHECK_THROWS_AS(FilterChain(bad, 640, 480), std::invalid_argument);
}

TEST_CASE("binning: a block of valid pixels becomes their rounded mean depth and amplitude") {
  const Binned b = bin_top_left({{4000, 4001, 4002, 4004}, {1000, 1001, 1001, 1001}});
  CHECK(b.depth == 4002);  // 16007 / 4 = 4001.75
  CHECK(b.amplitude == 1001);
  CHECK(b.masked == 0);
}

TEST_CASE("binning: fewer than half of the block valid makes the pixel invalid; half is enough") {
  CHECK(bin_top_left({{4000, 0, 0, 0}, {1000, 1000, 1000, 1000}}).depth == 0);
  const Binned half = bin_top_left({{4000, 0, 4010, 0}, {1000, 900, 1100, 900}});
  CHECK(half.depth == 4005);
  CHECK(half.amplitude == 1050);  // of the valid pixels
  const Binned none = bin_top_left({{0, 0, 0, 0}, {10, 20, 30, 40}});
  CHECK(none.depth == 0);
  CHECK(none.amplitude == 25);  // of all
}

TEST_CASE("binning: a block across an occluding edge is invalid, not a flying pixel between the surfaces") {
  // 30 mm = 120 LSB: a 121 LSB spread is an edge, 120 is not.
  CHECK(bin_top_left({{4000, 4000, 4121, 4121}, {1000, 1000, 1000, 1000}}).depth == 0);
  CHECK(bin_top_left({{4000, 4000, 4120, 4120}, {1000, 1000, 1000, 1000}}).depth == 4060);
  CHECK(bin_top_left({{4000, 4000, 4121, 4121}, {1000, 1000, 1000, 1000}}, {}, 40.0).depth == 4061);
}

TEST_CASE("binning: pixels the mask rejects do not enter the mean and are counted") {
  InvalidMaskParams mask;  // min_amplitude 40
  const Binned b = bin_top_left({{4000, 4000, 4000, 9000}, {1000, 1000, 1000, 10}}, mask);
  CHECK(b.depth == 4000);
  CHECK(b.masked == 1);
  mask.enabled = false;
  const Binned unmasked = bin_top_left({{4000, 4000, 4000, 4008}, {1000, 1000, 1000, 10}}, mask);
  CHECK(unmasked.depth == 4002);
  CHECK(unmasked.masked == 0);
}

TEST_CASE("binning: the chain bins before its other filters, allocation-free, and drops a trailing column") {
  FilterConfig config;
  config.binning.factor = 2;
  FilterChain chain(config, 641, 480);
  CHECK(chain.binning_factor() == 2);
  CHECK(chain.output_width() == 320);
  CHECK(chain.output_height() == 240);
  Frame in = frame_of(641, 480, 4000, 1000), out;
  out.resize(320, 240);
  in.seq = 7;
  REQUIRE(chain.apply(in, out));
  CHECK(out.seq == 7);
  CHECK(out.width == 320);
  CHECK(std::count(out.depth.begin(), out.depth.end(), std::uint16_t{4000}) == 320 * 240);
#ifndef RESPGATE_TEST_SANITIZED
  t_allocations = 0;
  t_count_allocations = true;
  bool all_applied = true;
  for (int k = 0; k < 5; ++k) {
    ++in.seq;
    all_applied = chain.apply(in, out) && all_applied;
  }
  t_count_allocations = false;
  CHECK(all_applied);
  CHECK(t_allocations == 0);
#endif
  Frame wrong = frame_of(640, 480, 4000, 1000);
  CHECK_FALSE(chain.apply(wrong, out));
}

TEST_CASE("binning: the pipeline on a 640x480 phantom bins 2x2 and its displacement follows the truth") {
  PhantomConfig pc;
  pc.realtime_pacing = false;
  pc.seed = 3;
  pc.width = 640;
  pc.height = 480;
  SimPhantom phantom(pc);
  Pipeline pipeline(phantom.intrinsics(), PipelineConfig{});
  CHECK(pipeline.processing_intrinsics().width == 320);
  CHECK(pipeline.processing_intrinsics().height == 240);
  CHECK(pipeline.rays().width() == 320);
  Frame frame;
  frame.resize(pc.width, pc.height);
  FrameResult result;
  std::vector<double> truth[2], measured[2];
  for (int k = 0; k < 20 * 20; ++k) {
    REQUIRE(phantom.read(frame, std::chrono::milliseconds(10)) == ReadStatus::kFrame);
    pipeline.process(frame, true, 0, result);
    if (k < 2) continue;
    REQUIRE(result.region_count == 2);
    for (std::size_t r = 0; r < 2; ++r) {
      truth[r].push_back(frame.truth[r]);
      measured[r].push_back(result.regions[r].displacement_mm);
    }
  }
  CHECK(pipeline.filtered_frame().width == 320);
  const double r_thorax = test::pearson(truth[0], measured[0]), r_abdomen = test::pearson(truth[1], measured[1]);
  INFO("correlation thorax " << r_thorax << ", abdomen " << r_abdomen);
  CHECK(r_thorax > 0.99);  // as the unbinned 200x200 pipeline (test_pipeline)
  CHECK(r_abdomen > 0.995);
}
