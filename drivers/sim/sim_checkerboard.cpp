#include "drivers/sim/sim_checkerboard.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <numeric>
#include <random>
#include <stdexcept>
#include <string>

#include "drivers/sim/phantom_amplitude.hpp"
#include "drivers/sim/sim_random.hpp"

namespace respgate {
namespace {

// The phantom's reference: the couch (albedo 0.5) under a camera at 1.3 m, amplitude ~2960.
constexpr double kReferenceDistance_m = 1.3;
// Sub-sample k of n sits in sub-column k and sub-row (k * stride) mod n: a permutation when
// the stride is coprime to n; one a little above sqrt(n) spreads the samples over the pixel.
int rook_stride(int n_samples, int supersampling) {
  int stride = supersampling + 1;
  while (std::gcd(stride, n_samples) != 1) ++stride;
  return stride;
}
// A seed stream of its own, so that a view never repeats a phantom frame's noise.
constexpr std::uint64_t kCheckerboardStream = 0xc4ec6b0a4dULL;

void require(bool ok, const std::string& what) {
  if (!ok) throw std::invalid_argument("checkerboard view: " + what);
}

void validate(const CheckerboardSpec& b, const CheckerboardCamera& c) {
  require(b.corners_x >= 2 && b.corners_x <= 64 && b.corners_y >= 2 && b.corners_y <= 64,
          "inner corners out of range (2..64 per axis)");
  require(b.square_mm > 1.0 && b.square_mm < 1000.0, "square_mm out of range");
  require(b.margin_mm >= 0.0 && b.margin_mm < 1000.0, "margin_mm out of range");
  require(
      c.intrinsics.width >= 8 && c.intrinsics.height >= 8 && c.intrinsics.width <= 4096 && c.intrinsics.height <= 4096,
      "image size out of range");
  require(c.supersampling >= 1 && c.supersampling <= 16, "supersampling out of range (1..16)");
  require(c.background_distance_mm > 100.0, "background_distance_mm out of range");
}

double radians(double deg) { return deg * std::numbers::pi / 180.0; }

// What one ray sees: albedo, radial distance (mm) and cos(incidence).
struct RaySample {
  double albedo;
  double t_mm;
  double cos_incidence;
};

class BoardScene {
 public:
  BoardScene(const CheckerboardSpec& board, const CheckerboardPose& pose, const CheckerboardCamera& camera)
      : board_(board),
        camera_(camera),
        to_board_(pose.board_to_camera.inverse()),
        normal_(pose.board_to_camera.linear().col(2)),
        origin_(pose.board_to_camera.translation()) {}

  [[nodiscard]] RaySample sample(const Eigen::Vector3d& ray) const {
    const double along = normal_.dot(ray);
    if (std::abs(along) > 1e-9) {
      const double t = normal_.dot(origin_) / along;
      if (t > 0.0) {
        const Eigen::Vector3d p = to_board_ * (t * ray);
        if (const double albedo = albedo_at(p.x(), p.y()); albedo >= 0.0) return {albedo, t, std::abs(along)};
      }
    }
    return {camera_.background_albedo, camera_.background_distance_mm / ray.z(), ray.z()};
  }

 private:
  // Albedo at board point (x, y) mm; negative off the board.
  [[nodiscard]] double albedo_at(double x, double y) const {
    const double s = board_.square_mm;
    const double x0 = -s - board_.margin_mm, x1 = board_.corners_x * s + board_.margin_mm;
    const double y0 = -s - board_.margin_mm, y1 = board_.corners_y * s + board_.margin_mm;
    if (x < x0 || x > x1 || y < y0 || y > y1) return -1.0;
    const double i = std::floor(x / s) + 1.0, j = std::floor(y / s) + 1.0;
    if (i < 0.0 || i > board_.corners_x || j < 0.0 || j > board_.corners_y) return board_.white_albedo;  // margin
    return std::fmod(i + j, 2.0) == 0.0 ? board_.black_albedo : board_.white_albedo;
  }

  const CheckerboardSpec& board_;
  const CheckerboardCamera& camera_;
  Eigen::Isometry3d to_board_;
  Eigen::Vector3d normal_;
  Eigen::Vector3d origin_;
};

}  // namespace

std::vector<Eigen::Vector3d> CheckerboardSpec::corner_points_mm() const {
  std::vector<Eigen::Vector3d> points;
  points.reserve(static_cast<std::size_t>(corners_x) * static_cast<std::size_t>(corners_y));
  for (int j = 0; j < corners_y; ++j)
    for (int i = 0; i < corners_x; ++i) points.emplace_back(i * square_mm, j * square_mm, 0.0);
  return points;
}

CheckerboardPose CheckerboardPose::looking_at(const CheckerboardSpec& board, const Eigen::Vector3d& centre_mm,
                                              double tilt_x_deg, double tilt_y_deg, double roll_deg) {
  const Eigen::Matrix3d rotation = (Eigen::AngleAxisd(radians(tilt_y_deg), Eigen::Vector3d::UnitY()) *
                                    Eigen::AngleAxisd(radians(tilt_x_deg), Eigen::Vector3d::UnitX()) *
                                    Eigen::AngleAxisd(radians(roll_deg), Eigen::Vector3d::UnitZ()))
                                       .toRotationMatrix();
  const Eigen::Vector3d board_centre_mm(0.5 * (board.corners_x - 1) * board.square_mm,
                                        0.5 * (board.corners_y - 1) * board.square_mm, 0.0);
  CheckerboardPose pose;
  pose.board_to_camera.linear() = rotation;
  pose.board_to_camera.translation() = centre_mm - rotation * board_centre_mm;
  return pose;
}

Frame render_checkerboard(const CheckerboardSpec& board, const CheckerboardPose& pose, const CheckerboardCamera& camera,
                          std::uint64_t view_seq) {
  validate(board, camera);
  const CameraIntrinsics& in = camera.intrinsics;
  const BoardScene scene(board, pose, camera);
  const double reference_amplitude =
      sim::kAmplitudeScale * sim::kAlbedoCouch / (kReferenceDistance_m * kReferenceDistance_m);
  const double min_valid_amplitude = sim::kMinValidAmplitudeShare * reference_amplitude;
  const int n_samples = camera.supersampling * camera.supersampling;
  const double sub_weight = 1.0 / n_samples;
  const int stride = rook_stride(n_samples, camera.supersampling);

  Frame frame;
  frame.resize(in.width, in.height);
  frame.seq = view_seq;
  frame.depth_unit_mm = camera.depth_unit_mm;
  const sim::NormalTable& gauss = sim::NormalTable::instance();
  std::mt19937_64 rng(sim::splitmix64(camera.seed ^ sim::splitmix64(kCheckerboardStream ^ view_seq)));
  for (int v = 0; v < in.height; ++v) {
    for (int u = 0; u < in.width; ++u) {
      double amplitude = 0.0, t_mm = 0.0;
      for (int k = 0; k < n_samples; ++k) {
        // n-rooks pattern: every sample in its own sub-row and sub-column, so that an edge
        // along a pixel row or column is resolved to 1 / n_samples of a pixel, not 1 / n_sub.
        // Pixel centres at integer coordinates (as OpenCV's and CameraIntrinsics' cx, cy).
        const int row = (k * stride) % n_samples;
        const Eigen::Vector2d px(u - 0.5 + (k + 0.5) / n_samples, v - 0.5 + (row + 0.5) / n_samples);
        const Eigen::Vector3d ray = in.unproject(px);
        const RaySample s = scene.sample(ray);
        const double d_m = s.t_mm / 1000.0;
        amplitude += sub_weight * sim::kAmplitudeScale * s.albedo * s.cos_incidence / (d_m * d_m);
        t_mm += sub_weight * s.t_mm;
      }
      const std::uint64_t bits = rng();
      const double noisy_amplitude = amplitude + sim::kAmplitudeNoisePerSqrt * std::sqrt(amplitude) * gauss(bits >> 16);
      const std::size_t i = frame.index(u, v);
      frame.amplitude[i] = static_cast<std::uint16_t>(std::clamp(std::lround(noisy_amplitude), 0L, 65535L));
      if (amplitude < min_valid_amplitude) {
        frame.depth[i] = 0;
        continue;
      }
      const double depth_sigma_mm = camera.noise_mm_at_ref * reference_amplitude / amplitude;
      const long q = std::lround((t_mm + depth_sigma_mm * gauss(bits)) / camera.depth_unit_mm);
      frame.depth[i] = q <= 0 || q >= 65535 ? std::uint16_t{0} : static_cast<std::uint16_t>(q);
    }
  }
  return frame;
}

std::vector<Eigen::Vector2d> checkerboard_corners_px(const CheckerboardSpec& board, const CheckerboardPose& pose,
                                                     const CameraIntrinsics& intrinsics) {
  std::vector<Eigen::Vector2d> corners;
  for (const Eigen::Vector3d& p : board.corner_points_mm())
    corners.push_back(intrinsics.project(pose.board_to_camera * p));
  return corners;
}

namespace {

// The board's outline (margin included) inside the image, one pixel clear of the border.
bool board_inside_image(const CheckerboardSpec& board, const CheckerboardPose& pose, const CameraIntrinsics& in) {
  const double s = board.square_mm;
  const double x0 = -s - board.margin_mm, x1 = board.corners_x * s + board.margin_mm;
  const double y0 = -s - board.margin_mm, y1 = board.corners_y * s + board.margin_mm;
  constexpr int kEdgeSamples = 16;
  for (int k = 0; k <= kEdgeSamples; ++k) {
    const double a = static_cast<double>(k) / kEdgeSamples;
    for (const Eigen::Vector3d& p :
         {Eigen::Vector3d(x0 + a * (x1 - x0), y0, 0.0), Eigen::Vector3d(x0 + a * (x1 - x0), y1, 0.0),
          Eigen::Vector3d(x0, y0 + a * (y1 - y0), 0.0), Eigen::Vector3d(x1, y0 + a * (y1 - y0), 0.0)}) {
      const Eigen::Vector3d c = pose.board_to_camera * p;
      if (c.z() <= 0.0) return false;
      const Eigen::Vector2d px = in.project(c);
      if (px.x() < 1.0 || px.y() < 1.0 || px.x() > in.width - 2.0 || px.y() > in.height - 2.0) return false;
    }
  }
  return true;
}

}  // namespace

std::vector<CheckerboardPose> checkerboard_view_poses(const CheckerboardSpec& board, const CameraIntrinsics& in,
                                                      int count) {
  // Image positions as fractions of the image (centre first, then the corners, then the edges).
  // Image positions as fractions of the image (centre first, then the corners, then the
  // edges); off-centre boards are pulled in until they fit, so they end at the image's border.
  constexpr double kPositions[9][2] = {{0.5, 0.5}, {0.0, 0.0}, {1.0, 1.0}, {1.0, 0.0}, {0.0, 1.0},
                                       {0.5, 0.0}, {0.0, 0.5}, {0.5, 1.0}, {1.0, 0.5}};
  constexpr double kDistanceFactors[3] = {1.0, 0.85, 1.15};
  constexpr double kTiltsX_deg[5] = {0.0, 35.0, -30.0, 20.0, -35.0};
  constexpr double kTiltsY_deg[7] = {30.0, -35.0, 0.0, 25.0, -20.0, 35.0, -30.0};
  constexpr double kRolls_deg[4] = {0.0, 8.0, -6.0, 12.0};
  constexpr double kGridShare = 0.55;  // of the image width, at the middle distance
  // In the image corners the board is smaller (farther), upright and less tilted, so that its
  // outer corners reach deep into the image corner: the distortion is largest there, and the
  // fit extrapolates it beyond the last corner, the more wildly the farther (k3's r^6).
  constexpr double kCornerGridShare = 0.3;
  constexpr double kCornerTiltShare = 0.6;
  const double grid_width_mm = (board.corners_x - 1) * board.square_mm;
  const double middle_distance_mm = grid_width_mm * in.fx / (kGridShare * in.width);

  std::vector<CheckerboardPose> poses;
  for (int k = 0; k < count; ++k) {
    const bool image_corner = k % 9 >= 1 && k % 9 <= 4;
    const double distance_mm =
        middle_distance_mm * kDistanceFactors[k % 3] * (image_corner ? kGridShare / kCornerGridShare : 1.0);
    const double tilt_share = image_corner ? kCornerTiltShare : 1.0;
    const double tilt_x = tilt_share * kTiltsX_deg[k % 5], tilt_y = tilt_share * kTiltsY_deg[k % 7];
    const double roll = image_corner ? 0.0 : kRolls_deg[k % 4];
    double fu = kPositions[k % 9][0], fv = kPositions[k % 9][1];
    CheckerboardPose pose;
    // Towards the centre until the whole board is in view (a far corner needs it most).
    for (int step = 0; step < 200; ++step) {
      const Eigen::Vector3d ray = in.unproject(Eigen::Vector2d(fu * (in.width - 1), fv * (in.height - 1)));
      pose = CheckerboardPose::looking_at(board, ray * (distance_mm / ray.z()), tilt_x, tilt_y, roll);
      if (board_inside_image(board, pose, in)) break;
      fu = 0.5 + 0.99 * (fu - 0.5);
      fv = 0.5 + 0.99 * (fv - 0.5);
    }
    poses.push_back(pose);
  }
  return poses;
}

}  // namespace respgate
