// The volume part on its own: a flat mesh of quads at a known height inside one region gives
// area x height; a mesh across a border splits exactly between two regions; coverage counts
// only measured triangles; an occluding edge does not bridge the space behind it.
#include <catch2/catch.hpp>

#include <vector>

#include "core/signals/region_volume.hpp"

using namespace respgate;

namespace {

RegionBox box_of(double x0, double x1, double y0, double y1) {
  RegionBox b;
  b.rho0_min_mm = x0;
  b.rho0_max_mm = x1;
  b.rho1_min_mm = y0;
  b.rho1_max_mm = y1;
  return b;
}

// A grid of pixels at pitch mm in the couch plane (the camera frame equal to the couch
// frame, the camera 1000 mm above: radial distance 1000 - height), all measured.
struct Grid {
  int w, h;
  std::vector<Eigen::Vector3f> couch, camera;
  std::vector<float> vertex_mm;
  std::vector<std::uint8_t> status, measured;
  std::vector<PixelModel> models;
  Grid(int w_, int h_, float x0, float y0, float pitch, float height_mm)
      : w(w_),
        h(h_),
        couch(w_ * h_),
        camera(w_ * h_),
        vertex_mm(w_ * h_),
        status(w_ * h_, kMeasured),
        measured(w_ * h_, 1),
        models(w_ * h_) {
    for (int v = 0; v < h; ++v)
      for (int u = 0; u < w; ++u)
        set_height(u, v, x0 + pitch * static_cast<float>(u), y0 + pitch * static_cast<float>(v), height_mm);
  }
  void set_height(int u, int v, float x, float y, float height_mm) {
    const auto i = static_cast<std::size_t>(v * w + u);
    couch[i] = Eigen::Vector3f(x, y, height_mm);
    camera[i] = couch[i];
    vertex_mm[i] = 1000.0f - height_mm;
  }
  [[nodiscard]] MeshView view() const {
    MeshView m;
    m.couch_points = couch.data();
    m.vertex_mm = vertex_mm.data();
    m.status = status.data();
    m.measured = measured.data();
    m.camera_points = camera.data();
    m.models = models.data();
    m.rotation = Eigen::Matrix3f::Identity();
    m.origin = Eigen::Vector3f::Zero();
    m.edge_mm = 30.0f;
    return m;
  }
  VolumeSums sum(const RegionBoxes& layout) const {
    VolumeSums s;
    const MeshView m = view();
    for (int v = 0; v + 1 < h; ++v)
      for (int u = 0; u + 1 < w; ++u)
        add_quad(m, layout, static_cast<std::size_t>(v * w + u), static_cast<std::size_t>(w), s);
    return s;
  }
};

SessionGeometry geometry_of(std::initializer_list<RegionBox> boxes) {
  SessionGeometry g;
  for (const RegionBox& b : boxes) g.regions[static_cast<std::size_t>(g.region_count++)] = b;
  return g;
}

}  // namespace

TEST_CASE("volume: a flat mesh inside one region gives area x height, fully covered") {
  const Grid grid(11, 9, 0.0f, 0.0f, 10.0f, 50.0f);  // 100 x 80 mm at 50 mm
  const SessionGeometry g = geometry_of({box_of(-20, 120, -20, 100)});
  const RegionBoxes layout = boxes_of(g);
  CHECK(layout.disjoint);
  const VolumeSums s = grid.sum(layout);
  CHECK(s.volume_ml_of(0) == Approx(100.0 * 80.0 * 50.0 * 1e-3));
  CHECK(s.covered_mm2_of(0) == Approx(8000.0));
}

TEST_CASE("volume: a mesh across a border splits exactly between the regions") {
  const Grid grid(11, 9, 0.0f, 0.0f, 10.0f, 50.0f);
  // The border at x = 33 mm falls inside a column of quads: those are clipped.
  const SessionGeometry g = geometry_of({box_of(-20, 33, -20, 100), box_of(33, 120, -20, 100)});
  const RegionBoxes layout = boxes_of(g);
  const VolumeSums s = grid.sum(layout);
  CHECK(s.volume_ml_of(0) == Approx(33.0 * 80.0 * 50.0 * 1e-3));
  CHECK(s.volume_ml_of(1) == Approx(67.0 * 80.0 * 50.0 * 1e-3));
  CHECK(s.covered_mm2_of(0) + s.covered_mm2_of(1) == Approx(8000.0));
}

TEST_CASE("volume: model vertices count for the volume, not for the coverage; missing vertices leave holes") {
  Grid grid(11, 9, 0.0f, 0.0f, 10.0f, 50.0f);
  const RegionBoxes layout = boxes_of(geometry_of({box_of(-20, 120, -20, 100)}));
  grid.measured[static_cast<std::size_t>(4 * 11 + 5)] = 0;  // a model vertex: its six triangles not covered
  grid.status[static_cast<std::size_t>(4 * 11 + 5)] = kModel;
  const VolumeSums s = grid.sum(layout);
  CHECK(s.volume_ml_of(0) == Approx(400.0));
  CHECK(s.covered_mm2_of(0) == Approx(8000.0 - 6 * 50.0));
  grid.status[static_cast<std::size_t>(4 * 11 + 5)] = kNoVertex;  // no vertex: its triangles are gone
  const VolumeSums holed = grid.sum(layout);
  CHECK(holed.volume_ml_of(0) == Approx(400.0 - 6 * 50.0 * 50.0 * 1e-3));
}

TEST_CASE("volume: heights below the couch count as zero; an occluding edge closes half-way") {
  Grid grid(2, 2, 0.0f, 0.0f, 10.0f, -5.0f);
  const RegionBoxes layout = boxes_of(geometry_of({box_of(-20, 40, -20, 40)}));
  CHECK(grid.sum(layout).volume_ml_of(0) == 0.0);
  // One vertex 100 mm higher (nearer the camera): an edge; the background vertices move along
  // their rays (here from the camera at the origin) towards the foreground's distance.
  Grid step(2, 2, 0.0f, 0.0f, 10.0f, 0.0f);
  step.set_height(1, 1, 10.0f, 10.0f, 100.0f);
  const VolumeSums s = step.sum(layout);
  CHECK(s.volume_ml_of(0) > 0.0);
  CHECK(s.volume_ml_of(0) < 10.0 * 10.0 * 100.0 * 1e-3);
}
