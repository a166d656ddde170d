#include "daemon/respgate-calibrate/optical_calibration.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>

#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

namespace respgate {
namespace {

using Corners = std::vector<cv::Point2f>;

double percentile(std::vector<std::uint16_t> values, double p) {
  const auto k = static_cast<std::size_t>(std::clamp(p / 100.0, 0.0, 1.0) * static_cast<double>(values.size() - 1));
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(k), values.end());
  return values[k];
}

// The amplitude's dynamic range varies with distance and exposure; the board finder wants 8
// bits, so the low..high percentile range is stretched over 0..255.
cv::Mat to_8bit(const AmplitudeView& view, const OpticalCalibrationOptions& o) {
  const double lo = percentile(view.amplitude, o.low_percentile);
  const double hi = std::max(percentile(view.amplitude, o.high_percentile), lo + 1.0);
  cv::Mat out(view.height, view.width, CV_8UC1);
  for (int v = 0; v < view.height; ++v)
    for (int u = 0; u < view.width; ++u) {
      const double a = view.amplitude[static_cast<std::size_t>(v) * static_cast<std::size_t>(view.width) +
                                      static_cast<std::size_t>(u)];
      out.at<std::uint8_t>(v, u) = cv::saturate_cast<std::uint8_t>(255.0 * (a - lo) / (hi - lo));
    }
  return out;
}

// The smallest distance between neighbouring corners of the grid, pixels.
double min_corner_spacing_px(const Corners& c, int cols, int rows) {
  double best = 1e9;
  for (int r = 0; r < rows; ++r)
    for (int q = 0; q < cols; ++q) {
      const cv::Point2f p = c[static_cast<std::size_t>(r * cols + q)];
      if (q + 1 < cols) best = std::min(best, cv::norm(p - c[static_cast<std::size_t>(r * cols + q + 1)]));
      if (r + 1 < rows) best = std::min(best, cv::norm(p - c[static_cast<std::size_t>((r + 1) * cols + q)]));
    }
  return best;
}

// The amplitude image as floats, for the corner refinement: not the 8-bit copy the finder
// needs, whose steps are a few hundredths of the squares' contrast.
cv::Mat to_float(const AmplitudeView& view) {
  cv::Mat out(view.height, view.width, CV_32F);
  for (int v = 0; v < view.height; ++v)
    for (int u = 0; u < view.width; ++u)
      out.at<float>(v, u) = view.amplitude[static_cast<std::size_t>(v) * static_cast<std::size_t>(view.width) +
                                           static_cast<std::size_t>(u)];
  return out;
}

// The image flat-fielded: each pixel between the darkest and the brightest pixel within about
// a square of it (0 black, 1 white). A ToF camera's amplitude falls with distance and
// incidence, so across a corner's window the white squares are not equally bright; cornerSubPix
// takes that gradient for an edge and moves the corner along it (about 0.01 px outwards on
// average, up to 0.1 px on tilted boards). Flat-fielded, the squares are flat again.
cv::Mat flat_fielded(const cv::Mat& amplitude, double spacing_px) {
  const int side = 2 * static_cast<int>(std::ceil(spacing_px)) + 1;  // a square and a half each way: both colours
  const cv::Mat box = cv::getStructuringElement(cv::MORPH_RECT, cv::Size(side, side));
  cv::Mat dark, bright;
  cv::erode(amplitude, dark, box);
  cv::dilate(amplitude, bright, box);
  cv::GaussianBlur(dark, dark, cv::Size(0, 0), spacing_px);
  cv::GaussianBlur(bright, bright, cv::Size(0, 0), spacing_px);
  cv::Mat flat = (amplitude - dark) / cv::max(bright - dark, 1.0f);
  return flat;
}

// The amplitude at image point p (bilinear), or NaN outside the image.
float amplitude_at(const cv::Mat& amplitude, cv::Point2f p) {
  if (p.x < 0.0f || p.y < 0.0f || p.x > static_cast<float>(amplitude.cols - 1) ||
      p.y > static_cast<float>(amplitude.rows - 1))
    return std::numeric_limits<float>::quiet_NaN();
  cv::Mat patch;
  cv::getRectSubPix(amplitude, cv::Size(1, 1), p, patch);
  return patch.at<float>(0, 0);
}

// The finders do not agree on the order of the corners (findChessboardCornersSB starts at the
// other end of the board from findChessboardCorners), nor does either promise one. Every view
// must name the same physical corner first, or the fitted board poses flip between views and a
// mirrored order puts the board's back towards the camera (the intrinsics survive that, the
// poses do not mean what they say). So the order is made the board's own. Handedness first:
// seen from its front, with corner 1 to the right of corner 0, corner cols (the next row) is
// below, and a board's front keeps that in the image whatever its pose. Then which end: a board
// of cols + rows odd (9x6) has a black and a white square at the two ends of a diagonal, and
// corner 0 is the black one's (as CheckerboardSpec draws it); otherwise both ends look alike
// and the one nearer the image's top left comes first. Returns "" or why the order cannot be
// told.
std::string orient(Corners& c, const cv::Mat& amplitude, int cols, int rows) {
  const auto at = [&](int q, int r) -> cv::Point2f& { return c[static_cast<std::size_t>(r * cols + q)]; };
  const cv::Point2f along = at(1, 0) - at(0, 0), down = at(0, 1) - at(0, 0);
  if (along.x * down.y - along.y * down.x < 0.0f)
    for (int r = 0; r < rows; ++r) std::reverse(&at(0, r), &at(0, r) + cols);
  if ((cols + rows) % 2 == 0) {
    if (c.front().x + c.front().y > c.back().x + c.back().y) std::reverse(c.begin(), c.end());
    return "";
  }
  // The centres of the outer squares diagonally beyond the first and the last corner.
  const cv::Point2f first_square = at(0, 0) - 0.5f * (at(1, 0) - at(0, 0)) - 0.5f * (at(0, 1) - at(0, 0));
  const cv::Point2f last_square = at(cols - 1, rows - 1) + 0.5f * (at(cols - 1, rows - 1) - at(cols - 2, rows - 1)) +
                                  0.5f * (at(cols - 1, rows - 1) - at(cols - 1, rows - 2));
  const float first = amplitude_at(amplitude, first_square), last = amplitude_at(amplitude, last_square);
  // Black and white squares differ by a factor ~10 in amplitude; a factor 1.5 is a clear call.
  if (std::isnan(first) || std::isnan(last) || std::max(first, last) < 1.5f * std::min(first, last))
    return "board found, but not which end is its origin: its corner squares are not one dark, one bright";
  if (first > last) std::reverse(c.begin(), c.end());
  return "";
}

struct BoardSearch {
  std::optional<Corners> corners;
  std::string refused;  // when not found
};

// The board's inner corners, sub-pixel. At a ToF camera's resolution a square may be only a
// few pixels wide: when the finder fails on the image it is tried again on the image enlarged
// twice (corners mapped back), then OpenCV's sector-based finder; cornerSubPix refines on the
// flat-fielded amplitude image. No CALIB_CB_NORMALIZE_IMAGE: the image is already stretched,
// and its histogram equalisation, on an image that is mostly dark background around a small
// board, spreads the background's noise over half the grey levels and loses the board (in
// simulation 6 of the 8 views in the image corners).
BoardSearch find_board(const cv::Mat& image, const cv::Mat& amplitude, const OpticalCalibrationOptions& o) {
  const cv::Size pattern(o.corners_x, o.corners_y);
  const int flags = cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_FAST_CHECK;
  Corners corners;
  if (!cv::findChessboardCorners(image, pattern, corners, flags)) {
    cv::Mat large;
    cv::resize(image, large, cv::Size(), 2.0, 2.0, cv::INTER_CUBIC);
    if (cv::findChessboardCorners(large, pattern, corners, flags)) {
      // Pixel centres at integers in both images: x = (x2 + 0.5) / 2 - 0.5.
      for (cv::Point2f& p : corners) p = cv::Point2f((p.x + 0.5f) * 0.5f - 0.5f, (p.y + 0.5f) * 0.5f - 0.5f);
    } else if (!cv::findChessboardCornersSB(image, pattern, corners, cv::CALIB_CB_EXHAUSTIVE | cv::CALIB_CB_ACCURACY)) {
      // The sector-based finder, last: slower, and it finds some boards the other misses.
      return {std::nullopt, "board of " + std::to_string(o.corners_x) + "x" + std::to_string(o.corners_y) +
                                " inner corners not found"};
    }
  }
  if (std::string why = orient(corners, amplitude, o.corners_x, o.corners_y); !why.empty()) return {std::nullopt, why};
  // The search window must stay inside the corner's own four squares. cornerSubPix on the
  // sharp edges of a low-resolution image is drawn towards pixel centres ("pixel locking",
  // up to ~0.1 px); it refines on a slightly blurred copy, whose edges are sampled smoothly.
  const double spacing_px = min_corner_spacing_px(corners, o.corners_x, o.corners_y);
  const int half_window = std::clamp(static_cast<int>(0.4 * spacing_px), 2, 6);
  cv::Mat smooth = flat_fielded(amplitude, spacing_px);
  if (o.refine_blur_px > 0.0) cv::GaussianBlur(smooth, smooth, cv::Size(0, 0), o.refine_blur_px);
  cv::cornerSubPix(smooth, corners, cv::Size(half_window, half_window), cv::Size(-1, -1),
                   cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 50, 1e-4));
  return {corners, ""};
}

std::vector<cv::Point3f> board_points(const OpticalCalibrationOptions& o) {
  std::vector<cv::Point3f> points;
  for (int r = 0; r < o.corners_y; ++r)
    for (int q = 0; q < o.corners_x; ++q)
      points.emplace_back(static_cast<float>(q * o.square_mm), static_cast<float>(r * o.square_mm), 0.0f);
  return points;
}

struct Fit {
  cv::Mat camera_matrix, distortion;
  double rms_px = 0.0;
  std::vector<double> view_rms_px;  // per view of the fit, in its order
};

Fit fit(const std::vector<Corners>& image_points, const cv::Size& size, const OpticalCalibrationOptions& o) {
  const std::vector<std::vector<cv::Point3f>> object_points(image_points.size(), board_points(o));
  Fit f;
  std::vector<cv::Mat> rvecs, tvecs;
  // k1, k2, p1, p2, k3: OpenCV's default model, the one core/camera uses.
  f.rms_px = cv::calibrateCamera(object_points, image_points, size, f.camera_matrix, f.distortion, rvecs, tvecs, 0,
                                 cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 100, 1e-12));
  for (std::size_t i = 0; i < image_points.size(); ++i) {
    std::vector<cv::Point2f> projected;
    cv::projectPoints(object_points[i], rvecs[i], tvecs[i], f.camera_matrix, f.distortion, projected);
    double sum = 0.0;
    for (std::size_t k = 0; k < projected.size(); ++k) {
      const cv::Point2f d = projected[k] - image_points[i][k];
      sum += d.x * d.x + d.y * d.y;
    }
    f.view_rms_px.push_back(std::sqrt(sum / static_cast<double>(projected.size())));
  }
  return f;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

CameraIntrinsics to_intrinsics(const Fit& f, const cv::Size& size) {
  CameraIntrinsics k;
  k.width = size.width;
  k.height = size.height;
  k.fx = f.camera_matrix.at<double>(0, 0);
  k.fy = f.camera_matrix.at<double>(1, 1);
  k.cx = f.camera_matrix.at<double>(0, 2);
  k.cy = f.camera_matrix.at<double>(1, 2);
  const cv::Mat d = f.distortion.reshape(1, 1);
  k.k1 = d.at<double>(0, 0);
  k.k2 = d.at<double>(0, 1);
  k.p1 = d.at<double>(0, 2);
  k.p2 = d.at<double>(0, 3);
  k.k3 = d.at<double>(0, 4);
  return k;
}

int cells_covered(const std::vector<const Corners*>& used, const cv::Size& size) {
  std::set<int> cells;
  for (const Corners* c : used)
    for (const cv::Point2f& p : *c) {
      const int cu = std::clamp(static_cast<int>(3.0f * (p.x + 0.5f) / static_cast<float>(size.width)), 0, 2);
      const int cv_ = std::clamp(static_cast<int>(3.0f * (p.y + 0.5f) / static_cast<float>(size.height)), 0, 2);
      cells.insert(cv_ * 3 + cu);
    }
  return static_cast<int>(cells.size());
}

std::string size_text(int w, int h) { return std::to_string(w) + "x" + std::to_string(h); }

}  // namespace

OpticalCalibrationResult calibrate_optics(const std::vector<AmplitudeView>& views,
                                          const OpticalCalibrationOptions& options) {
  OpticalCalibrationResult result;
  if (views.empty()) {
    result.error = "no views";
    return result;
  }
  const cv::Size size(views.front().width, views.front().height);
  std::vector<std::optional<Corners>> found(views.size());
  for (std::size_t i = 0; i < views.size(); ++i) {
    const AmplitudeView& v = views[i];
    ViewReport report;
    report.name = v.name;
    if (v.width != size.width || v.height != size.height) {
      report.refused =
          "image is " + size_text(v.width, v.height) + ", the first view's " + size_text(size.width, size.height);
    } else if (v.amplitude.size() != static_cast<std::size_t>(v.width) * static_cast<std::size_t>(v.height)) {
      report.refused = "amplitude buffer does not match the image size";
    } else {
      BoardSearch search = find_board(to_8bit(v, options), to_float(v), options);
      found[i] = std::move(search.corners);
      report.board_found = found[i].has_value();
      report.refused = search.refused;
    }
    result.views.push_back(report);
  }

  // Calibrate, refuse the outliers, calibrate again without them, until none is left.
  std::vector<std::size_t> in_use;
  for (std::size_t i = 0; i < views.size(); ++i)
    if (found[i]) in_use.push_back(i);
  Fit f;
  for (;;) {
    if (static_cast<int>(in_use.size()) < options.min_views) {
      result.error = std::to_string(in_use.size()) + " usable views, at least " + std::to_string(options.min_views) +
                     " are needed";
      return result;
    }
    std::vector<Corners> points;
    for (const std::size_t i : in_use) points.push_back(*found[i]);
    f = fit(points, size, options);
    ++result.rounds;
    const double med = median(f.view_rms_px);
    std::vector<std::size_t> kept;
    for (std::size_t k = 0; k < in_use.size(); ++k) {
      ViewReport& r = result.views[in_use[k]];
      r.rms_px = f.view_rms_px[k];
      char why[160] = "";
      if (r.rms_px > options.max_view_rms_px)
        std::snprintf(why, sizeof why, "reprojection error %.3f px above %.3f px", r.rms_px, options.max_view_rms_px);
      else if (r.rms_px > options.outlier_factor * med && r.rms_px > options.outlier_floor_px)
        std::snprintf(why, sizeof why, "reprojection error %.3f px above %.1f x the median %.3f px", r.rms_px,
                      options.outlier_factor, med);
      if (why[0] != '\0')
        r.refused = why;
      else
        kept.push_back(in_use[k]);
    }
    if (kept.size() == in_use.size()) break;
    in_use = kept;
  }

  IntrinsicsCalibration cal;
  cal.camera = to_intrinsics(f, size);
  cal.rms_px = f.rms_px;
  std::vector<const Corners*> used;
  for (const std::size_t i : in_use) {
    result.views[i].used = true;
    cal.views_used.push_back(views[i].name);
    used.push_back(&*found[i]);
  }
  result.image_cells_covered = cells_covered(used, size);
  for (const Corners* c : used)
    for (const cv::Point2f& p : *c)
      result.corner_radius_px = std::max(result.corner_radius_px, std::hypot(p.x - cal.camera.cx, p.y - cal.camera.cy));
  for (const double u : {0.0, size.width - 1.0})
    for (const double v : {0.0, size.height - 1.0})
      result.image_radius_px = std::max(result.image_radius_px, std::hypot(u - cal.camera.cx, v - cal.camera.cy));
  result.calibration = cal;
  return result;
}

}  // namespace respgate
