#include "roomcast/common/camera.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <stdexcept>

#include <fmt/format.h>
#include <Eigen/Dense>
#include <opencv2/calib3d.hpp>

namespace roomcast {

cv::Vec3d CameraModel::centre() const {
  return -(R.t() * t);
}

cv::Matx34d CameraModel::projection() const {
  cv::Matx34d Rt;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) Rt(r, c) = R(r, c);
    Rt(r, 3) = t[r];
  }
  return K * Rt;
}

std::optional<cv::Point2d> CameraModel::project(const cv::Vec3d& world) const {
  const cv::Vec3d pc = R * world + t;
  if (pc[2] <= 1e-9) return std::nullopt;
  const cv::Vec3d ideal = K * cv::Vec3d(pc[0] / pc[2], pc[1] / pc[2], 1.0);
  return distortPixel({ideal[0], ideal[1]});
}

namespace {

// OpenCV's distortion model on normalised coordinates, for 4, 5, 8, 12 or 14 coefficients
// (k1 k2 p1 p2 [k3 [k4 k5 k6 [s1 s2 s3 s4 [tau_x tau_y]]]]), as cv::projectPoints applies it.
cv::Point2d distortNormalised(const std::vector<double>& dist, const cv::Point2d& p) {
  auto d = [&](std::size_t i) { return i < dist.size() ? dist[i] : 0.0; };
  const double x = p.x, y = p.y;
  const double r2 = x * x + y * y, r4 = r2 * r2, r6 = r4 * r2;
  const double radial =
      (1 + d(0) * r2 + d(1) * r4 + d(4) * r6) / (1 + d(5) * r2 + d(6) * r4 + d(7) * r6);
  double xd = x * radial + 2 * d(2) * x * y + d(3) * (r2 + 2 * x * x) + d(8) * r2 + d(9) * r4;
  double yd = y * radial + d(2) * (r2 + 2 * y * y) + 2 * d(3) * x * y + d(10) * r2 + d(11) * r4;
  const double tau_x = d(12), tau_y = d(13);
  if (tau_x != 0 || tau_y != 0) {
    // Tilted sensor (Scheimpflug): same matrix as cv::detail::computeTiltProjectionMatrix.
    const double cx = std::cos(tau_x), sx = std::sin(tau_x);
    const double cy = std::cos(tau_y), sy = std::sin(tau_y);
    const cv::Matx33d rot_x(1, 0, 0, 0, cx, sx, 0, -sx, cx);
    const cv::Matx33d rot_y(cy, 0, -sy, 0, 1, 0, sy, 0, cy);
    const cv::Matx33d rot_xy = rot_y * rot_x;
    const cv::Matx33d proj_z(rot_xy(2, 2), 0, -rot_xy(0, 2), 0, rot_xy(2, 2), -rot_xy(1, 2), 0, 0,
                             1);
    const cv::Vec3d v = (proj_z * rot_xy) * cv::Vec3d(xd, yd, 1);
    const double inv = v[2] != 0 ? 1.0 / v[2] : 1.0;
    xd = v[0] * inv;
    yd = v[1] * inv;
  }
  return {xd, yd};
}

}  // namespace

cv::Point2d CameraModel::distortPixel(const cv::Point2d& ideal) const {
  if (distortion.empty()) return ideal;
  // Normalise through K^-1 so a (rare) skew term round-trips too.
  const cv::Vec3d n = K.inv() * cv::Vec3d(ideal.x, ideal.y, 1.0);
  const cv::Point2d d = distortNormalised(distortion, {n[0] / n[2], n[1] / n[2]});
  const cv::Vec3d px = K * cv::Vec3d(d.x, d.y, 1.0);
  return {px[0], px[1]};
}

namespace {

// Newton's method on the forward model from `start`: the undistorted normalised point
// whose distortion is `target`. Returns the squared residual left.
double refineUndistorted(const std::vector<double>& dist, const cv::Point2d& target,
                         cv::Point2d& u) {
  auto residual = [&](const cv::Point2d& q) { return distortNormalised(dist, q) - target; };
  cv::Point2d r = residual(u);
  double r2 = r.dot(r);
  for (int iter = 0; iter < 20 && r2 > 1e-30; ++iter) {
    const double h = 1e-7;
    const cv::Point2d jx = (residual({u.x + h, u.y}) - residual({u.x - h, u.y})) * (0.5 / h);
    const cv::Point2d jy = (residual({u.x, u.y + h}) - residual({u.x, u.y - h})) * (0.5 / h);
    const double det = jx.x * jy.y - jy.x * jx.y;
    if (std::abs(det) < 1e-12) break;
    const cv::Point2d next =
        u - cv::Point2d((jy.y * r.x - jy.x * r.y) / det, (-jx.y * r.x + jx.x * r.y) / det);
    const cv::Point2d r_next = residual(next);
    const double r2_next = r_next.dot(r_next);
    if (!(r2_next < r2)) break;  // no progress (or NaN): keep the best so far
    u = next;
    r = r_next;
    r2 = r2_next;
  }
  return r2;
}

}  // namespace

cv::Point2d CameraModel::undistortPixel(const cv::Point2d& pixel) const {
  if (distortion.empty()) return pixel;
  const cv::Matx33d Kinv = K.inv();
  const cv::Vec3d nd = Kinv * cv::Vec3d(pixel.x, pixel.y, 1.0);
  const cv::Point2d target(nd[0] / nd[2], nd[1] / nd[2]);
  // Newton from the distorted point converges in a few steps for ordinary lenses. Where it
  // does not (strong distortion far off axis), start again from OpenCV's fixed-point
  // iteration, whose own accuracy is limited by its iteration count.
  cv::Point2d u = target;
  if (refineUndistorted(distortion, target, u) > 1e-24) {
    std::vector<cv::Point2d> in{target}, out;
    cv::undistortPoints(
        in, out, cv::Matx33d::eye(), cv::Mat(distortion), cv::noArray(), cv::noArray(),
        cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 50, 1e-14));
    cv::Point2d v = out[0];
    cv::Point2d best = u;
    const double r_best =
        (distortNormalised(distortion, u) - target).dot(distortNormalised(distortion, u) - target);
    if (refineUndistorted(distortion, target, v) < r_best) best = v;
    u = best;
  }
  const cv::Vec3d px = K * cv::Vec3d(u.x, u.y, 1.0);
  return {px[0], px[1]};
}

cv::Vec3d CameraModel::rayDirection(const cv::Point2d& pixel) const {
  const cv::Point2d u = undistortPixel(pixel);
  const cv::Vec3d dc = K.inv() * cv::Vec3d(u.x, u.y, 1.0);
  const cv::Vec3d dw = R.t() * dc;
  return dw / cv::norm(dw);
}

namespace {

// An even image size whose centre is the principal point, for files that omit the size;
// both pixel-centre conventions (cx = w/2 and cx = (w-1)/2) give the same answer.
cv::Size sizeFromPrincipalPoint(const cv::Matx33d& K) {
  return {2 * static_cast<int>(std::lround(K(0, 2) + 0.25)),
          2 * static_cast<int>(std::lround(K(1, 2) + 0.25))};
}

constexpr int kMaxCalibrationMatrixSide = 16;

cv::Mat readMat(const cv::FileStorage& fs, std::initializer_list<const char*> keys) {
  for (const char* key : keys) {
    cv::FileNode node = fs[key];
    if (node.empty()) continue;
    cv::Mat m;
    if (node.isMap()) {
      // OpenCV allocates rows x cols before it reads a single value: a map declaring more than
      // a calibration matrix can have (at most 4x4, or 14 distortion coefficients) is refused
      // first (a WorkerConfig's calibration text comes from the network).
      const int rows = static_cast<int>(node["rows"]), cols = static_cast<int>(node["cols"]);
      if (rows < 0 || cols < 0 || rows > kMaxCalibrationMatrixSide ||
          cols > kMaxCalibrationMatrixSide)
        throw std::runtime_error(std::string(key) + " declares a " + std::to_string(rows) + "x" +
                                 std::to_string(cols) +
                                 " matrix: not a calibration matrix (at most " +
                                 std::to_string(kMaxCalibrationMatrixSide) + " per side)");
      node >> m;
    } else if (node.isSeq()) {
      std::vector<double> v;
      node >> v;
      m = cv::Mat(v, true);
    }
    if (!m.empty()) {
      m.convertTo(m, CV_64F);
      return m;
    }
  }
  return {};
}

cv::Matx33d toMatx33(const cv::Mat& m, const std::string& what, const std::string& origin) {
  cv::Mat r = m;
  if (r.total() == 3) {  // a Rodrigues vector
    cv::Rodrigues(r.reshape(1, 3), r);
  }
  if (r.total() != 9) throw std::runtime_error(origin + ": " + what + " is not 3x3");
  r = r.reshape(1, 3);
  cv::Matx33d out;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) out(i, j) = r.at<double>(i, j);
  return out;
}

// Distortion coefficients of a file: 4, 5, 8, 12 or 14 numbers (what OpenCV accepts); all
// zeros become "none", the same model without the per-pixel work.
std::vector<double> distortionFrom(const cv::Mat& m, const std::string& what,
                                   const std::string& origin) {
  std::vector<double> d(m.begin<double>(), m.end<double>());
  const std::size_t n = d.size();
  if (n != 4 && n != 5 && n != 8 && n != 12 && n != 14)
    throw std::runtime_error(origin + ": " + what + " has " + std::to_string(n) +
                             " numbers; expected 4, 5, 8, 12 or 14");
  if (std::all_of(d.begin(), d.end(), [](double x) { return x == 0.0; })) d.clear();
  return d;
}

// A rotation read from a file: orthonormal with determinant +1 (to file precision).
cv::Matx33d checkedRotation(const cv::Matx33d& R, const std::string& what,
                            const std::string& origin) {
  if (cv::norm(R.t() * R - cv::Matx33d::eye()) > 1e-4 || cv::determinant(R) < 0)
    throw std::runtime_error(origin + ": " + what + " is not a rotation matrix");
  return R;
}

CameraModel fromStorage(const cv::FileStorage& fs, const std::string& id,
                        const std::string& origin) {
  CameraModel cam;
  cam.id = id;
  cv::Mat K = readMat(fs, {"camera_matrix", "K", "M"});
  if (K.empty()) {
    const bool stereo = !fs["M1"].empty() && !fs["M2"].empty();
    throw std::runtime_error(origin + ": missing key camera_matrix" +
                             (stereo ? " (this is a stereo file: load it with loadStereo)" : ""));
  }
  cam.K = toMatx33(K, "camera_matrix", origin);
  cv::Mat D = readMat(fs, {"distortion_coefficients", "D", "dist_coeffs"});
  if (!D.empty()) cam.distortion = distortionFrom(D, "distortion_coefficients", origin);
  cv::Mat R = readMat(fs, {"rotation_matrix", "R", "rvec"});
  if (!R.empty())
    cam.R = checkedRotation(toMatx33(R, "rotation_matrix", origin), "rotation_matrix", origin);
  cv::Mat T = readMat(fs, {"translation", "T", "tvec"});
  if (!T.empty()) {
    if (T.total() != 3) throw std::runtime_error(origin + ": translation is not 3x1");
    cam.t = {T.at<double>(0), T.at<double>(1), T.at<double>(2)};
  }
  int w = 0, h = 0;
  if (!fs["image_width"].empty()) fs["image_width"] >> w;
  if (!fs["image_height"].empty()) fs["image_height"] >> h;
  if (w <= 0 || h <= 0) {
    // Older OpenCV samples omit the size: guess it from the principal point.
    const cv::Size guess = sizeFromPrincipalPoint(cam.K);
    w = guess.width;
    h = guess.height;
  }
  cam.image_size = {w, h};
  if (!fs["camera_id"].empty() && id.empty()) fs["camera_id"] >> cam.id;
  return cam;
}

cv::FileStorage openStorage(const std::string& path, const char* what) {
  // Checked first so a missing file gives one clear message (OpenCV would also log its own).
  if (!std::ifstream(path).good())
    throw std::runtime_error(path + ": cannot open " + what + ": " + std::strerror(errno));
  cv::FileStorage fs;
  try {
    fs.open(path, cv::FileStorage::READ);
  } catch (const cv::Exception& e) {
    throw std::runtime_error(path + ": not a valid OpenCV FileStorage file: " + e.err);
  }
  if (!fs.isOpened()) throw std::runtime_error(path + ": cannot open " + what);
  return fs;
}

}  // namespace

CameraModel loadCamera(const std::string& path, const std::string& id) {
  cv::FileStorage fs = openStorage(path, "calibration file");
  return fromStorage(fs, id, path);
}

CameraModel parseCamera(const std::string& yaml_text, const std::string& id,
                        const std::string& origin) {
  cv::FileStorage fs;
  try {
    fs.open(yaml_text, cv::FileStorage::READ | cv::FileStorage::MEMORY);
  } catch (const cv::Exception& e) {
    throw std::runtime_error(origin + ": not a valid OpenCV FileStorage text: " + e.err);
  }
  if (!fs.isOpened()) throw std::runtime_error(origin + ": cannot parse calibration");
  return fromStorage(fs, id, origin);
}

namespace {
void writeStorage(cv::FileStorage& fs, const CameraModel& c) {
  if (!c.id.empty()) fs << "camera_id" << c.id;
  fs << "image_width" << c.image_size.width << "image_height" << c.image_size.height;
  fs << "camera_matrix" << cv::Mat(c.K);
  cv::Mat D = c.distortion.empty() ? cv::Mat::zeros(5, 1, CV_64F) : cv::Mat(c.distortion, true);
  fs << "distortion_coefficients" << D;
  fs << "rotation_matrix" << cv::Mat(c.R);
  fs << "translation" << cv::Mat(c.t);
}
}  // namespace

void saveCamera(const CameraModel& camera, const std::string& path) {
  cv::FileStorage fs(path, cv::FileStorage::WRITE);
  if (!fs.isOpened()) throw std::runtime_error(path + ": cannot write calibration file");
  writeStorage(fs, camera);
}

std::string cameraToYaml(const CameraModel& camera) {
  cv::FileStorage fs(".yml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY);
  writeStorage(fs, camera);
  return fs.releaseAndGetString();
}

namespace {

// Reads M1 D1 M2 D2 (+ image size) from `intr` and R T from `extr` (the same file or the
// intrinsics.yml / extrinsics.yml pair that OpenCV's stereo_calib sample writes).
std::pair<CameraModel, CameraModel> readStereo(const cv::FileStorage& intr,
                                               const std::string& intr_path,
                                               const cv::FileStorage& extr,
                                               const std::string& extr_path) {
  auto need = [](const cv::FileStorage& fs, const std::string& path, const char* key) {
    cv::Mat m = readMat(fs, {key});
    if (m.empty()) throw std::runtime_error(path + ": missing key " + key);
    return m;
  };
  CameraModel left, right;
  left.id = "left";
  right.id = "right";
  left.K = toMatx33(need(intr, intr_path, "M1"), "M1", intr_path);
  right.K = toMatx33(need(intr, intr_path, "M2"), "M2", intr_path);
  cv::Mat D1 = need(intr, intr_path, "D1"), D2 = need(intr, intr_path, "D2");
  left.distortion = distortionFrom(D1, "D1", intr_path);
  right.distortion = distortionFrom(D2, "D2", intr_path);
  right.R = checkedRotation(toMatx33(need(extr, extr_path, "R"), "R", extr_path), "R", extr_path);
  cv::Mat T = need(extr, extr_path, "T");
  if (T.total() != 3) throw std::runtime_error(extr_path + ": T is not 3x1");
  right.t = {T.at<double>(0), T.at<double>(1), T.at<double>(2)};
  int w = 0, h = 0;
  if (!intr["image_width"].empty()) intr["image_width"] >> w;
  if (!intr["image_height"].empty()) intr["image_height"] >> h;
  if (w <= 0 || h <= 0) {
    // The sample does not store the size: guess it from the principal point.
    const cv::Size guess = sizeFromPrincipalPoint(left.K);
    w = guess.width;
    h = guess.height;
  }
  left.image_size = right.image_size = {w, h};
  return {left, right};
}

}  // namespace

std::pair<CameraModel, CameraModel> loadStereo(const std::string& path) {
  cv::FileStorage fs = openStorage(path, "stereo calibration file");
  return readStereo(fs, path, fs, path);
}

std::pair<CameraModel, CameraModel> loadStereo(const std::string& intrinsics_path,
                                               const std::string& extrinsics_path) {
  cv::FileStorage intr = openStorage(intrinsics_path, "stereo intrinsics file");
  cv::FileStorage extr = openStorage(extrinsics_path, "stereo extrinsics file");
  return readStereo(intr, intrinsics_path, extr, extrinsics_path);
}

namespace {
cv::Matx33d skew(const cv::Vec3d& v) {
  return {0, -v[2], v[1], v[2], 0, -v[0], -v[1], v[0], 0};
}
}  // namespace

cv::Matx33d fundamentalMatrix(const CameraModel& a, const CameraModel& b) {
  // Relative pose of b with respect to a: x_b = R_ab x_a + t_ab.
  const cv::Matx33d R_ab = b.R * a.R.t();
  const cv::Vec3d t_ab = b.t - R_ab * a.t;
  const cv::Matx33d E = skew(t_ab) * R_ab;
  cv::Matx33d F = b.K.inv().t() * E * a.K.inv();
  const double n = cv::norm(F);
  if (n > 0) F *= 1.0 / n;
  return F;
}

Line2d epipolarLine(const cv::Matx33d& F, const cv::Point2d& x_a) {
  const cv::Vec3d l = F * cv::Vec3d(x_a.x, x_a.y, 1.0);
  const double n = std::hypot(l[0], l[1]);
  if (n <= 0) return {};
  return {l[0] / n, l[1] / n, l[2] / n};
}

Line2d epipolarLine(const CameraModel& a, const CameraModel& b, const cv::Point2d& pixel_a) {
  return epipolarLine(fundamentalMatrix(a, b), a.undistortPixel(pixel_a));
}

double pointLineDistance(const Line2d& l, const cv::Point2d& p) {
  return std::abs(l.a * p.x + l.b * p.y + l.c);
}

std::optional<cv::Point2d> intersectLines(const Line2d& l1, const Line2d& l2) {
  const cv::Vec3d p = cv::Vec3d(l1.a, l1.b, l1.c).cross(cv::Vec3d(l2.a, l2.b, l2.c));
  if (std::abs(p[2]) < 1e-12) return std::nullopt;
  return cv::Point2d(p[0] / p[2], p[1] / p[2]);
}

std::optional<cv::Vec3d> triangulate(const std::vector<CameraModel>& cameras,
                                     const std::vector<cv::Point2d>& pixels) {
  if (cameras.size() < 2 || cameras.size() != pixels.size()) return std::nullopt;
  Eigen::MatrixXd A(2 * cameras.size(), 4);
  for (std::size_t i = 0; i < cameras.size(); ++i) {
    const cv::Point2d u = cameras[i].undistortPixel(pixels[i]);
    // Normalise each row pair by the image scale so views weigh alike.
    const cv::Matx34d P = cameras[i].projection();
    for (int c = 0; c < 4; ++c) {
      A(2 * i, c) = u.x * P(2, c) - P(0, c);
      A(2 * i + 1, c) = u.y * P(2, c) - P(1, c);
    }
    A.row(2 * i).normalize();
    A.row(2 * i + 1).normalize();
  }
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(A, Eigen::ComputeFullV);
  const Eigen::Vector4d X = svd.matrixV().col(3);
  if (std::abs(X[3]) < 1e-15) return std::nullopt;
  return cv::Vec3d(X[0] / X[3], X[1] / X[3], X[2] / X[3]);
}

double reprojectionRms(const std::vector<CameraModel>& cameras,
                       const std::vector<cv::Point2d>& pixels, const cv::Vec3d& world) {
  double sum = 0;
  std::size_t n = 0;
  for (std::size_t i = 0; i < cameras.size() && i < pixels.size(); ++i) {
    auto p = cameras[i].project(world);
    if (!p) continue;
    const double dx = p->x - pixels[i].x, dy = p->y - pixels[i].y;
    sum += dx * dx + dy * dy;
    ++n;
  }
  return n ? std::sqrt(sum / static_cast<double>(n)) : 0.0;
}

CameraModel lookAtCamera(const std::string& id, const cv::Vec3d& position, const cv::Vec3d& target,
                         double hfov_deg, cv::Size size, const cv::Vec3d& up) {
  CameraModel cam;
  cam.id = id;
  cam.image_size = size;
  const double f = 0.5 * size.width / std::tan(0.5 * hfov_deg * CV_PI / 180.0);
  cam.K = {f, 0, 0.5 * (size.width - 1), 0, f, 0.5 * (size.height - 1), 0, 0, 1};
  cv::Vec3d z = target - position;
  z /= cv::norm(z);
  cv::Vec3d x = z.cross(up);  // camera x to the right
  if (cv::norm(x) < 1e-9) x = z.cross(cv::Vec3d(0, 1, 0));
  x /= cv::norm(x);
  const cv::Vec3d y = z.cross(x);  // camera y down
  for (int c = 0; c < 3; ++c) {
    cam.R(0, c) = x[c];
    cam.R(1, c) = y[c];
    cam.R(2, c) = z[c];
  }
  cam.t = -(cam.R * position);
  return cam;
}

CalibrationFit fitCalibrationToFrame(const CameraModel& calibration, cv::Size frame,
                                     const std::string& calibration_origin,
                                     const std::string& frame_origin) {
  CalibrationFit fit;
  fit.camera = calibration;
  const cv::Size cal = calibration.image_size;
  if (frame == cal) {
    fit.ok = true;
    return fit;
  }
  const auto sizes = fmt::format("camera {}: calibration {} is {}x{} but {} is {}x{}",
                                 calibration.id, calibration_origin, cal.width, cal.height,
                                 frame_origin, frame.width, frame.height);
  const auto within = [](int frame_px, int cal_px) {
    return frame_px > 0 && cal_px > 0 &&
           std::abs(frame_px - cal_px) <= kCalibrationCropFraction * cal_px;
  };
  if (!within(frame.width, cal.width) || !within(frame.height, cal.height)) {
    fit.message = fmt::format(
        "{} (more than {:.0f} % per axis, not a centred crop): refused; calibrate the camera at "
        "the size it delivers",
        sizes, 100 * kCalibrationCropFraction);
    return fit;
  }
  const double dx = 0.5 * (cal.width - frame.width), dy = 0.5 * (cal.height - frame.height);
  fit.camera.K(0, 2) -= dx;
  fit.camera.K(1, 2) -= dy;
  fit.camera.image_size = frame;
  fit.ok = true;
  fit.adjusted = true;
  fit.message = fmt::format(
      "{}: taken as a centred crop, principal point moved by ({:.1f}, {:.1f}) px", sizes, -dx, -dy);
  return fit;
}

}  // namespace roomcast
