#pragma once
// A tiny exact renderer for unit tests: a camera above a plane (the couch, world Z = 0),
// optionally with an axis-aligned box on it. Known geometry in, depth frame out.
#include <cmath>
#include <random>
#include <vector>

#include <Eigen/Geometry>

#include "core/camera/frame.hpp"
#include "core/camera/ray_table.hpp"
#include "core/scene/body_geometry.hpp"

namespace respgate::test {

struct Box {
  Eigen::Vector3d min_mm, max_mm;  // world coordinates
};

struct SyntheticScene {
  CameraIntrinsics intrinsics = CameraIntrinsics::with_fov(200, 200, 40.0);
  double camera_height_mm = 1200.0;
  double tilt_deg = 0.0;  // about the camera x axis
  double roll_deg = 0.0;  // about the camera y axis
  double noise_mm = 0.0;
  bool has_box = false;
  Box box{};
  std::vector<Box> extra_boxes;  // more boxes (the nearest hit wins)
  std::uint64_t seed = 7;

  // Camera-to-world rotation: camera z looks down (-Z), camera x along world +Y, camera y
  // (image down) along world +X; then the tilts.
  [[nodiscard]] Eigen::Matrix3d camera_to_world() const {
    Eigen::Matrix3d base;
    base.col(0) = Eigen::Vector3d(0, 1, 0);
    base.col(1) = Eigen::Vector3d(1, 0, 0);
    base.col(2) = Eigen::Vector3d(0, 0, -1);
    const double t = tilt_deg * M_PI / 180.0, r = roll_deg * M_PI / 180.0;
    return base * Eigen::AngleAxisd(t, Eigen::Vector3d::UnitX()).toRotationMatrix() *
           Eigen::AngleAxisd(r, Eigen::Vector3d::UnitY()).toRotationMatrix();
  }
  [[nodiscard]] Eigen::Vector3d camera_position() const { return {0, 0, camera_height_mm}; }

  // The couch frame of the world (rows: world X, Y, Z in camera coordinates).
  [[nodiscard]] CouchFrame couch_frame() const {
    CouchFrame f;
    const Eigen::Matrix3d r = camera_to_world();
    f.rotation = r;  // world = R * cam + c  =>  cam -> world rotation is R itself
    f.origin = r.transpose() * (Eigen::Vector3d::Zero() - camera_position());
    return f;
  }
  [[nodiscard]] Plane couch_plane_in_camera() const {
    const Eigen::Matrix3d r = camera_to_world();
    Plane p;
    p.normal = r.transpose() * Eigen::Vector3d::UnitZ();
    p.offset = camera_height_mm;
    return p;
  }

  [[nodiscard]] double trace(const Eigen::Vector3d& dir_world) const {
    const Eigen::Vector3d o = camera_position();
    double t_hit = (dir_world.z() < 0) ? -o.z() / dir_world.z() : -1.0;
    const auto hit = [&](const Box& b) {  // slab method; -1 for a miss
      double t0 = 0.0, t1 = 1e12;
      for (int a = 0; a < 3; ++a) {
        const double inv = 1.0 / dir_world[a];
        double ta = (b.min_mm[a] - o[a]) * inv, tb = (b.max_mm[a] - o[a]) * inv;
        if (ta > tb) std::swap(ta, tb);
        t0 = std::max(t0, ta);
        t1 = std::min(t1, tb);
      }
      return (t0 <= t1 && t0 > 0.0) ? t0 : -1.0;
    };
    const auto nearest = [&](double t) {
      if (t > 0.0 && (t_hit <= 0.0 || t < t_hit)) t_hit = t;
    };
    if (has_box) nearest(hit(box));
    for (const Box& b : extra_boxes) nearest(hit(b));
    return t_hit;
  }

  void render(Frame& frame) const {
    frame.resize(intrinsics.width, intrinsics.height);
    frame.depth_unit_mm = 0.25f;
    const RayTable rays(intrinsics);
    const Eigen::Matrix3d r = camera_to_world();
    std::mt19937_64 rng(seed);
    std::normal_distribution<double> noise(0.0, noise_mm);
    for (int v = 0; v < intrinsics.height; ++v)
      for (int u = 0; u < intrinsics.width; ++u) {
        const std::size_t i = frame.index(u, v);
        const double t = trace(r * rays.ray(u, v).cast<double>());
        if (t <= 0) {
          frame.depth[i] = 0;
          frame.amplitude[i] = 0;
          continue;
        }
        const double d = t + (noise_mm > 0 ? noise(rng) : 0.0);
        frame.depth[i] = static_cast<std::uint16_t>(std::lround(d / frame.depth_unit_mm));
        frame.amplitude[i] = static_cast<std::uint16_t>(std::min(60000.0, 3000.0 * (1200.0 * 1200.0) / (d * d)));
      }
  }
};

}  // namespace respgate::test
