#include "core/scene/body_geometry.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <utility>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

namespace respgate {

void RegionBox::set_name(const std::string& n) {
  name.fill('\0');
  std::memcpy(name.data(), n.data(), std::min(n.size(), name.size() - 1));
}

namespace {

double percentile(std::vector<double>& v, double q) {
  const auto k = static_cast<std::size_t>(q * static_cast<double>(v.size() - 1));
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return v[k];
}

// A unit vector in the couch plane pointing towards the head, from the image direction.
Eigen::Vector2d head_image_direction(HeadDirection head) {
  switch (head) {
    case HeadDirection::kImageTop: return {0.0, -1.0};
    case HeadDirection::kImageBottom: return {0.0, 1.0};
    case HeadDirection::kImageLeft: return {-1.0, 0.0};
    case HeadDirection::kImageRight: return {1.0, 0.0};
    case HeadDirection::kAuto: break;
  }
  return {0.0, -1.0};
}

// The regions of a layout over the torso box of g (torso_* fields set).
void lay_out_regions(const RegionLayout& layout, SessionGeometry& g) {
  const double lo0 = g.torso_rho0_min_mm, hi0 = g.torso_rho0_max_mm;
  const double lo1 = g.torso_rho1_min_mm, hi1 = g.torso_rho1_max_mm;
  const double length = hi0 - lo0, width = hi1 - lo1;
  const std::vector<std::string> names = layout_region_names(layout);
  g.region_count = 0;
  if (!validate_layout(layout).empty()) return;
  const auto add = [&](const std::string& name, double r0_min, double r0_max, double r1_min, double r1_max) {
    RegionBox& b = g.regions[static_cast<std::size_t>(g.region_count++)];
    b = RegionBox{};
    b.set_name(name);
    b.rho0_min_mm = r0_min;
    b.rho0_max_mm = r0_max;
    b.rho1_min_mm = r1_min;
    b.rho1_max_mm = r1_max;
    const double mid = 0.5 * (lo0 + hi0);
    const double extent = r0_max - r0_min;
    double share = extent > 0.0 ? std::clamp((std::min(r0_max, mid) - r0_min) / extent, 0.0, 1.0) : 0.0;
    if (share < 1e-9) share = 0.0;  // a border on the midline, up to rounding
    if (share > 1.0 - 1e-9) share = 1.0;
    b.abdominal_share = share;
  };
  switch (layout.kind) {
    case RegionLayoutKind::kHalves:
    case RegionLayoutKind::kGrid: {
      const int rows = layout.kind == RegionLayoutKind::kHalves ? 2 : layout.grid_rows;
      const int cols = layout.kind == RegionLayoutKind::kHalves ? 1 : layout.grid_cols;
      std::size_t k = 0;
      for (int r = 0; r < rows; ++r)
        for (int c = 0; c < cols; ++c) {
          // Row 0 at the head end (high rho0); exact shared borders: the same expression on
          // both sides of a border.
          const double top = hi0 - length * static_cast<double>(r) / rows;
          const double bottom = r + 1 == rows ? lo0 : hi0 - length * static_cast<double>(r + 1) / rows;
          const double left = lo1 + width * static_cast<double>(c) / cols;
          const double right = c + 1 == cols ? hi1 : lo1 + width * static_cast<double>(c + 1) / cols;
          add(names[k++], bottom, top, left, right);
        }
      break;
    }
    case RegionLayoutKind::kCustom:
      for (const CustomRegion& c : layout.custom) {
        if (c.unit == RegionUnit::kFraction)
          add(c.name, hi0 - c.along_max * length, hi0 - c.along_min * length, lo1 + c.across_min * width,
              lo1 + c.across_max * width);
        else
          add(c.name, hi0 - c.along_max, hi0 - c.along_min, 0.5 * (lo1 + hi1) + c.across_min,
              0.5 * (lo1 + hi1) + c.across_max);
      }
      break;
  }
}

}  // namespace

int SessionGeometry::region_index(const char* n) const {
  for (int r = 0; r < region_count; ++r)
    if (std::strncmp(regions[static_cast<std::size_t>(r)].name.data(), n, kRegionNameCapacity) == 0) return r;
  return -1;
}

std::vector<std::string> layout_region_names(const RegionLayout& layout) {
  std::vector<std::string> names;
  switch (layout.kind) {
    case RegionLayoutKind::kHalves: names = {"thorax", "abdomen"}; break;
    case RegionLayoutKind::kGrid:
      for (int r = 0; r < layout.grid_rows; ++r)
        for (int c = 0; c < layout.grid_cols; ++c) {
          // Appended, not "r" + std::to_string(r) + ...: GCC 12 at -O3 inlines operator+(const char*,
          // string&&) into a memcpy it wrongly believes may overlap (a known false -Wrestrict).
          std::string name = "r";
          name += std::to_string(r);
          name += 'c';
          name += std::to_string(c);
          names.push_back(std::move(name));
        }
      break;
    case RegionLayoutKind::kCustom:
      for (const auto& c : layout.custom) names.push_back(c.name);
      break;
  }
  return names;
}

std::string validate_layout(const RegionLayout& layout) {
  if (layout.kind == RegionLayoutKind::kGrid) {
    if (layout.grid_rows < 1 || layout.grid_cols < 1) return "a grid needs at least one row and one column";
    if (layout.grid_rows * layout.grid_cols > kMaxRegions)
      return "a grid of " + std::to_string(layout.grid_rows) + " x " + std::to_string(layout.grid_cols) +
             " has more than " + std::to_string(kMaxRegions) + " regions";
  }
  if (layout.kind == RegionLayoutKind::kCustom) {
    if (layout.custom.empty()) return "a custom layout needs at least one region";
    if (layout.custom.size() > static_cast<std::size_t>(kMaxRegions))
      return std::to_string(layout.custom.size()) + " regions, at most " + std::to_string(kMaxRegions);
    for (std::size_t i = 0; i < layout.custom.size(); ++i) {
      const CustomRegion& c = layout.custom[i];
      if (c.name.empty() || c.name.size() >= kRegionNameCapacity)
        return "region " + std::to_string(i) + ": the name must be 1 to " + std::to_string(kRegionNameCapacity - 1) +
               " characters";
      for (std::size_t j = 0; j < i; ++j)
        if (layout.custom[j].name == c.name) return "region name \"" + c.name + "\" is used twice";
      if (!(c.along_min < c.along_max) || !(c.across_min < c.across_max))
        return "region \"" + c.name + "\": each minimum must be below its maximum";
      if (c.unit == RegionUnit::kFraction &&
          (c.along_min < 0.0 || c.along_max > 1.0 || c.across_min < 0.0 || c.across_max > 1.0))
        return "region \"" + c.name + "\": fractions must lie in [0, 1]";
    }
  }
  return {};
}

// The spacing of neighbouring pixels on the patient: the median distance between points that
// follow each other in the cloud (pixel order, so mostly neighbours in a row).
double BodySegmenter::point_spacing_mm() {
  spacing_.clear();
  for (std::size_t i = 0; i + 1 < patient_.size(); ++i) {
    const double d = (patient_[i + 1].head<2>() - patient_[i].head<2>()).norm();
    if (d < kNeighbourMaxMm) spacing_.push_back(d);
  }
  if (spacing_.empty()) return 0.0;
  std::nth_element(spacing_.begin(), spacing_.begin() + static_cast<std::ptrdiff_t>(spacing_.size() / 2),
                   spacing_.end());
  return spacing_[spacing_.size() / 2];
}

std::pair<double, double> BodySegmenter::torso_run(double r0_min, double r0_max, const std::vector<double>& along) {
  // The longest run of profile bins whose summed height (a cross-section proxy) is at least
  // torso_profile_share of the largest bin's. A bin must span enough pixel rows that their
  // count does not swing from bin to bin: one row in one bin and two in the next halve the
  // proxy and split the torso, as happened below about 160x120 pixels. Bins of profile_bin_mm
  // that hold fewer than kMinRowsPerBin rows widen to kRowsPerWideBin rows (3 or 4 rows a
  // bin: a swing of at most 3:4, above torso_profile_share); the threshold keeps the bins of
  // the cameras that were fine as they were.
  const double spacing_mm = point_spacing_mm();
  const double bin_mm =
      spacing_mm * kMinRowsPerBin > params_.profile_bin_mm ? kRowsPerWideBin * spacing_mm : params_.profile_bin_mm;
  const auto bins = static_cast<std::size_t>(std::ceil((r0_max - r0_min) / bin_mm)) + 1;
  profile_.assign(bins, 0.0);
  for (std::size_t i = 0; i < patient_.size(); ++i)
    profile_[static_cast<std::size_t>((along[i] - r0_min) / bin_mm)] += patient_[i].z();
  const double peak = *std::max_element(profile_.begin(), profile_.end());
  std::size_t best_start = 0, best_len = 0;
  for (std::size_t i = 0; i < bins;) {
    if (profile_[i] < params_.torso_profile_share * peak) {
      ++i;
      continue;
    }
    std::size_t j = i;
    while (j < bins && profile_[j] >= params_.torso_profile_share * peak) ++j;
    if (j - i > best_len) {
      best_len = j - i;
      best_start = i;
    }
    i = j;
  }
  const double lo = r0_min + static_cast<double>(best_start) * bin_mm;
  return {lo, lo + static_cast<double>(best_len) * bin_mm};
}

int BodySegmenter::head_side_along(const Eigen::Vector2d& mean, const Eigen::Vector2d& axis) {
  // Beyond the shoulders come the neck and the head, narrower than the torso; beyond the
  // pelvis the two thighs, nearly as wide. So: the torso end with the smaller cross-section
  // just beyond it is the head. An end cut off by the image has nothing beyond it and tells
  // nothing by itself: then a narrow continuation at the other end is the head, a wide one
  // the legs. Returns +1 (head towards +axis), -1, or 0 when the shape cannot tell.
  along_.resize(patient_.size());
  double r0_min = 1e300, r0_max = -1e300;
  for (std::size_t i = 0; i < patient_.size(); ++i) {
    along_[i] = (patient_[i].head<2>() - mean).dot(axis);
    r0_min = std::min(r0_min, along_[i]);
    r0_max = std::max(r0_max, along_[i]);
  }
  const auto [lo, hi] = torso_run(r0_min, r0_max, along_);
  const double reach = params_.head_probe_mm;
  double beyond_hi = 0.0, beyond_lo = 0.0, inside = 0.0;
  for (std::size_t i = 0; i < patient_.size(); ++i) {
    const double a = along_[i], h = patient_[i].z();
    if (a >= hi && a < hi + reach)
      beyond_hi += h;
    else if (a < lo && a >= lo - reach)
      beyond_lo += h;
    else if (a >= lo && a < hi)
      inside += h;
  }
  // Cross-sections per mm of length, relative to the torso's.
  const double torso_per_mm = inside / std::max(hi - lo, 1.0);
  const double hi_share = beyond_hi / reach / std::max(torso_per_mm, 1e-9);
  const double lo_share = beyond_lo / reach / std::max(torso_per_mm, 1e-9);
  constexpr double kSeen = 0.05;   // below this, that end is cut off (or bare couch)
  constexpr double kClear = 0.15;  // the two ends must differ by this much to decide
  const bool hi_seen = hi_share > kSeen, lo_seen = lo_share > kSeen;
  if (hi_seen && lo_seen) {
    if (std::abs(hi_share - lo_share) < kClear) return 0;
    return hi_share < lo_share ? +1 : -1;
  }
  if (hi_seen) return hi_share < params_.narrow_share ? +1 : -1;
  if (lo_seen) return lo_share < params_.narrow_share ? -1 : +1;
  return 0;
}

void BodySegmenter::collect_patient_points(const PointCloud& cloud, const Plane& couch, const Eigen::Vector3d& e1,
                                           const Eigen::Vector3d& e2, const Eigen::Vector3d& on_plane) {
  patient_.clear();
  pixels_.clear();
  for (int v = 0; v < cloud.height; ++v)
    for (int u = 0; u < cloud.width; ++u) {
      const std::size_t i = cloud.index(u, v);
      if (!cloud.valid[i]) continue;
      const Eigen::Vector3d p = cloud.points[i].cast<double>();
      const double height = couch.signed_distance(p);
      if (height < params_.min_height_mm || height > params_.max_height_mm) continue;
      const Eigen::Vector3d d = p - on_plane;
      patient_.emplace_back(d.dot(e1), d.dot(e2), height);
      pixels_.emplace_back(u, v);
    }
}

Eigen::Vector2d BodySegmenter::head_axis(Eigen::Vector2d& mean, SessionGeometry& out) {
  // Karhunen-Loeve transform of the in-plane positions: the first axis runs along the body.
  mean = Eigen::Vector2d::Zero();
  for (const auto& p : patient_) mean += p.head<2>();
  mean /= static_cast<double>(patient_.size());
  Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
  Eigen::Vector2d pixel_mean = Eigen::Vector2d::Zero();
  for (std::size_t i = 0; i < patient_.size(); ++i) {
    const Eigen::Vector2d d = patient_[i].head<2>() - mean;
    cov += d * d.transpose();
    pixel_mean += pixels_[i].cast<double>();
  }
  pixel_mean /= static_cast<double>(patient_.size());
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(cov);
  Eigen::Vector2d axis = eig.eigenvectors().col(1);  // largest eigenvalue

  // Sign the long axis towards the head: moving along +axis must move the pixel towards the
  // image direction of the head, configured or (kAuto) found from the body's shape.
  out.head_found_automatically = false;
  if (params_.head == HeadDirection::kAuto) {
    const int head_side = head_side_along(mean, axis);
    if (head_side != 0) {
      out.head_found_automatically = true;
      return head_side < 0 ? Eigen::Vector2d(-axis) : axis;
    }
  }
  const Eigen::Vector2d head_dir =
      head_image_direction(params_.head == HeadDirection::kAuto ? params_.head_fallback : params_.head);
  double agreement = 0.0;
  for (std::size_t i = 0; i < patient_.size(); ++i) {
    const double along = (patient_[i].head<2>() - mean).dot(axis);
    agreement += along * (pixels_[i].cast<double>() - pixel_mean).dot(head_dir);
  }
  return agreement < 0.0 ? Eigen::Vector2d(-axis) : axis;
}

bool BodySegmenter::torso_extent(SessionGeometry& out) {
  // Along rho0.
  scratch_.clear();
  for (const auto& p : patient_) scratch_.push_back(p.x());
  const double r0_min = percentile(scratch_, 0.0), r0_max = percentile(scratch_, 1.0);
  along_.resize(patient_.size());
  for (std::size_t i = 0; i < patient_.size(); ++i) along_[i] = patient_[i].x();
  const auto [torso_lo, torso_hi] = torso_run(r0_min, r0_max, along_);
  // Across, of the torso's points.
  scratch_.clear();
  for (const auto& p : patient_)
    if (p.x() >= torso_lo && p.x() < torso_hi) scratch_.push_back(p.y());
  if (scratch_.size() < params_.min_patient_points) return false;
  const double width_lo = percentile(scratch_, 0.01) - 20.0;  // margin: the flanks breathe too
  const double width_hi = percentile(scratch_, 0.99) + 20.0;
  out.torso_rho0_min_mm = torso_lo;
  out.torso_rho0_max_mm = torso_hi;
  out.torso_rho1_min_mm = width_lo;
  out.torso_rho1_max_mm = width_hi;
  out.torso_length_mm = torso_hi - torso_lo;
  out.torso_width_mm = width_hi - width_lo;
  return true;
}

SegmentationResult BodySegmenter::establish(const PointCloud& cloud, const Plane& couch, SessionGeometry& out) {
  // A provisional in-plane basis (e1, e2) so that heights and plane positions are cheap.
  const Eigen::Vector3d up = couch.normal;  // towards the camera
  Eigen::Vector3d e1 = up.unitOrthogonal();
  Eigen::Vector3d e2 = up.cross(e1);
  const Eigen::Vector3d on_plane = -couch.offset * up;  // foot of the camera on the plane

  collect_patient_points(cloud, couch, e1, e2, on_plane);
  if (patient_.size() < params_.min_patient_points) return SegmentationResult::kNoPatient;
  Eigen::Vector2d mean;
  const Eigen::Vector2d axis = head_axis(mean, out);

  const Eigen::Vector3d rho0 = (axis.x() * e1 + axis.y() * e2).normalized();
  const Eigen::Vector3d rho1 = up.cross(rho0);
  out.couch = couch;
  out.frame.rotation.row(0) = rho0.transpose();
  out.frame.rotation.row(1) = rho1.transpose();
  out.frame.rotation.row(2) = up.transpose();
  out.frame.origin = on_plane + mean.x() * e1 + mean.y() * e2;
  out.patient_points = patient_.size();

  // Body coordinates of the patient points.
  for (auto& p : patient_) {
    const Eigen::Vector2d d = p.head<2>() - mean;
    const double r0 = d.dot(axis);
    const double r1 = d.x() * -axis.y() + d.y() * axis.x();  // rho1 = up x rho0 in plane terms
    p = Eigen::Vector3d(r0, r1, p.z());
  }
  // rho1 = up x rho0 is (-a_y, a_x) in (e1, e2) because e2 = up x e1.

  if (!torso_extent(out)) return SegmentationResult::kNoPatient;
  lay_out_regions(params_.layout, out);
  if (out.region_count == 0) return SegmentationResult::kNoPatient;
  return SegmentationResult::kOk;
}

}  // namespace respgate
