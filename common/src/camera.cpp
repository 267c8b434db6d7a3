#include "roomcast/common/camera.hpp"

#include <cmath>
#include <stdexcept>

#include <Eigen/Dense>
#include <opencv2/calib3d.hpp>

namespace roomcast {

cv::Vec3d CameraModel::centre() const { return -(R.t() * t); }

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
  const cv::Point2d ideal(K(0, 0) * pc[0] / pc[2] + K(0, 1) * pc[1] / pc[2] + K(0, 2),
                          K(1, 1) * pc[1] / pc[2] + K(1, 2));
  return distortPixel(ideal);
}

cv::Point2d CameraModel::distortPixel(const cv::Point2d& ideal) const {
  if (distortion.empty()) return ideal;
  const double fx = K(0, 0), fy = K(1, 1), cx = K(0, 2), cy = K(1, 2);
  const double x = (ideal.x - cx) / fx, y = (ideal.y - cy) / fy;
  auto d = [&](std::size_t i) { return i < distortion.size() ? distortion[i] : 0.0; };
  const double k1 = d(0), k2 = d(1), p1 = d(2), p2 = d(3), k3 = d(4);
  const double r2 = x * x + y * y;
  const double radial = 1 + k1 * r2 + k2 * r2 * r2 + k3 * r2 * r2 * r2;
  const double xd = x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x);
  const double yd = y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y;
  return {xd * fx + cx, yd * fy + cy};
}

cv::Point2d CameraModel::undistortPixel(const cv::Point2d& pixel) const {
  if (distortion.empty()) return pixel;
  std::vector<cv::Point2d> in{pixel}, out;
  cv::undistortPoints(in, out, cv::Mat(K), cv::Mat(distortion), cv::noArray(), cv::Mat(K));
  return out[0];
}

cv::Vec3d CameraModel::rayDirection(const cv::Point2d& pixel) const {
  const cv::Point2d u = undistortPixel(pixel);
  const cv::Vec3d dc = K.inv() * cv::Vec3d(u.x, u.y, 1.0);
  const cv::Vec3d dw = R.t() * dc;
  return dw / cv::norm(dw);
}

namespace {

cv::Mat readMat(const cv::FileStorage& fs, std::initializer_list<const char*> keys) {
  for (const char* key : keys) {
    cv::FileNode node = fs[key];
    if (node.empty()) continue;
    cv::Mat m;
    if (node.isMap()) {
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

CameraModel fromStorage(const cv::FileStorage& fs, const std::string& id, const std::string& origin) {
  CameraModel cam;
  cam.id = id;
  cv::Mat K = readMat(fs, {"camera_matrix", "K", "M"});
  if (K.empty()) throw std::runtime_error(origin + ": missing key camera_matrix");
  cam.K = toMatx33(K, "camera_matrix", origin);
  cv::Mat D = readMat(fs, {"distortion_coefficients", "D", "dist_coeffs"});
  if (!D.empty()) cam.distortion.assign(D.begin<double>(), D.end<double>());
  cv::Mat R = readMat(fs, {"rotation_matrix", "R", "rvec"});
  if (!R.empty()) cam.R = toMatx33(R, "rotation_matrix", origin);
  cv::Mat T = readMat(fs, {"translation", "T", "tvec"});
  if (!T.empty()) {
    if (T.total() != 3) throw std::runtime_error(origin + ": translation is not 3x1");
    cam.t = {T.at<double>(0), T.at<double>(1), T.at<double>(2)};
  }
  int w = 0, h = 0;
  if (!fs["image_width"].empty()) fs["image_width"] >> w;
  if (!fs["image_height"].empty()) fs["image_height"] >> h;
  if (w <= 0 || h <= 0) {
    // Older OpenCV samples omit the size: take it from the principal point.
    w = static_cast<int>(std::lround(cam.K(0, 2) * 2));
    h = static_cast<int>(std::lround(cam.K(1, 2) * 2));
  }
  cam.image_size = {w, h};
  if (!fs["camera_id"].empty() && id.empty()) fs["camera_id"] >> cam.id;
  return cam;
}

}  // namespace

CameraModel loadCamera(const std::string& path, const std::string& id) {
  cv::FileStorage fs;
  try {
    fs.open(path, cv::FileStorage::READ);
  } catch (const cv::Exception& e) {
    throw std::runtime_error(path + ": not a valid OpenCV FileStorage file: " + e.what());
  }
  if (!fs.isOpened()) throw std::runtime_error(path + ": cannot open calibration file");
  return fromStorage(fs, id, path);
}

CameraModel parseCamera(const std::string& yaml_text, const std::string& id,
                        const std::string& origin) {
  cv::FileStorage fs;
  try {
    fs.open(yaml_text, cv::FileStorage::READ | cv::FileStorage::MEMORY);
  } catch (const cv::Exception& e) {
    throw std::runtime_error(origin + ": not a valid OpenCV FileStorage text: " + e.what());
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

std::pair<CameraModel, CameraModel> loadStereo(const std::string& path) {
  cv::FileStorage fs(path, cv::FileStorage::READ);
  if (!fs.isOpened()) throw std::runtime_error(path + ": cannot open stereo calibration file");
  auto need = [&](const char* key) {
    cv::Mat m = readMat(fs, {key});
    if (m.empty()) throw std::runtime_error(path + ": missing key " + key);
    return m;
  };
  CameraModel left, right;
  left.id = "left";
  right.id = "right";
  left.K = toMatx33(need("M1"), "M1", path);
  right.K = toMatx33(need("M2"), "M2", path);
  cv::Mat D1 = need("D1"), D2 = need("D2");
  left.distortion.assign(D1.begin<double>(), D1.end<double>());
  right.distortion.assign(D2.begin<double>(), D2.end<double>());
  right.R = toMatx33(need("R"), "R", path);
  cv::Mat T = need("T");
  right.t = {T.at<double>(0), T.at<double>(1), T.at<double>(2)};
  int w = 0, h = 0;
  if (!fs["image_width"].empty()) fs["image_width"] >> w;
  if (!fs["image_height"].empty()) fs["image_height"] >> h;
  if (w <= 0 || h <= 0) {
    w = static_cast<int>(std::lround(left.K(0, 2) * 2));
    h = static_cast<int>(std::lround(left.K(1, 2) * 2));
  }
  left.image_size = right.image_size = {w, h};
  return {left, right};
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

}  // namespace roomcast
