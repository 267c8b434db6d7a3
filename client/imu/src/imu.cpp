#include "roomcast/imu/imu.hpp"

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace roomcast::imu {

namespace {
constexpr double kPi = 3.14159265358979323846;
}

double norm(const Vec3& a) {
  double s = 0;
  for (int i = 0; i < 3; ++i) s += a[i] * a[i];
  return std::sqrt(s);
}

AxisMap::AxisMap(const std::string& spec) {
  std::stringstream ss(spec);
  std::string part;
  int i = 0;
  bool used[3] = {false, false, false};
  while (std::getline(ss, part, ',')) {
    if (i >= 3) throw std::invalid_argument("axis map '" + spec + "': more than 3 axes");
    double sign = 1;
    if (!part.empty() && (part[0] == '-' || part[0] == '+')) {
      sign = part[0] == '-' ? -1 : 1;
      part = part.substr(1);
    }
    if (part.size() != 1 || part[0] < 'x' || part[0] > 'z')
      throw std::invalid_argument("axis map '" + spec + "': expected x, y or z, got '" + part +
                                  "'");
    const int a = part[0] - 'x';
    if (used[a]) throw std::invalid_argument("axis map '" + spec + "': axis used twice");
    used[a] = true;
    axis_[i] = a;
    sign_[i] = sign;
    ++i;
  }
  if (i != 3) throw std::invalid_argument("axis map '" + spec + "': expected 3 axes like x,y,z");
}

Vec3 AxisMap::toCamera(const Vec3& imu) const {
  return {sign_[0] * imu[axis_[0]], sign_[1] * imu[axis_[1]], sign_[2] * imu[axis_[2]]};
}

std::unique_ptr<ImuSource> makeImuSource(const std::string& uri) {
  const auto colon = uri.find(':');
  const std::string scheme = colon == std::string::npos ? "" : uri.substr(0, colon);
  const std::string rest = colon == std::string::npos ? uri : uri.substr(colon + 1);
  if (scheme == "csv") return std::make_unique<CsvImuSource>(rest);
  if (scheme == "iio") return std::make_unique<IioImuSource>(rest);
  throw std::invalid_argument("unknown IMU source '" + uri + "' (expected csv:PATH or iio:DIR)");
}

CsvImuSource::CsvImuSource(std::string path) : path_(std::move(path)) {}
CsvImuSource::~CsvImuSource() {
  close();
}

bool CsvImuSource::open() {
  rows_.clear();
  next_ = 0;
  std::ifstream in(path_);
  if (!in) {
    error_ = "cannot open IMU replay file " + path_;
    return false;
  }
  std::string line;
  int line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    if (line.empty() || line[0] == '#') continue;
    std::vector<double> v;
    std::stringstream ss(line);
    std::string cell;
    bool numeric = true;
    while (std::getline(ss, cell, ',')) {
      try {
        std::size_t used = 0;
        v.push_back(std::stod(cell, &used));
        while (used < cell.size() && std::isspace(static_cast<unsigned char>(cell[used]))) ++used;
        if (used != cell.size()) numeric = false;
      } catch (...) {
        numeric = false;
      }
    }
    if (!numeric) {
      if (line_no == 1) continue;  // a header line
      error_ = path_ + ":" + std::to_string(line_no) + ": expected numbers t,ax,ay,az[,gx,gy,gz]";
      return false;
    }
    if (v.size() != 4 && v.size() != 7) {
      error_ = path_ + ":" + std::to_string(line_no) + ": expected 4 or 7 columns, got " +
               std::to_string(v.size());
      return false;
    }
    ImuReading r;
    r.time_s = v[0];
    r.accel = {v[1], v[2], v[3]};
    if (v.size() == 7) {
      r.gyro = {v[4], v[5], v[6]};
      r.has_gyro = true;
    }
    rows_.push_back(r);
  }
  return true;
}

std::optional<ImuReading> CsvImuSource::read() {
  if (next_ >= rows_.size()) return std::nullopt;
  return rows_[next_++];
}

void CsvImuSource::close() {
  rows_.clear();
}

IioImuSource::IioImuSource(std::string device_dir) : dir_(std::move(device_dir)) {}
IioImuSource::~IioImuSource() {
  close();
}

std::optional<double> IioImuSource::attribute(const std::string& name) const {
  std::ifstream in(dir_ + "/" + name);
  double v = 0;
  if (!in || !(in >> v)) return std::nullopt;
  return v;
}

bool IioImuSource::open() {
  const char* axes[3] = {"x", "y", "z"};
  const auto common_scale = attribute("in_accel_scale");
  for (int i = 0; i < 3; ++i) {
    if (!attribute(std::string("in_accel_") + axes[i] + "_raw")) {
      error_ = "no accelerometer at " + dir_ + " (missing in_accel_" + axes[i] + "_raw)";
      return false;
    }
    auto s = attribute(std::string("in_accel_") + axes[i] + "_scale");
    accel_scale_[i] = s ? *s : (common_scale ? *common_scale : 1.0);
  }
  const auto gyro_scale = attribute("in_anglvel_scale");
  has_gyro_ = true;
  for (int i = 0; i < 3; ++i) {
    if (!attribute(std::string("in_anglvel_") + axes[i] + "_raw")) has_gyro_ = false;
    auto s = attribute(std::string("in_anglvel_") + axes[i] + "_scale");
    gyro_scale_[i] = s ? *s : (gyro_scale ? *gyro_scale : 1.0);
  }
  open_ = true;
  return true;
}

std::optional<ImuReading> IioImuSource::read() {
  if (!open_) return std::nullopt;
  const char* axes[3] = {"x", "y", "z"};
  ImuReading r;
  r.time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
  for (int i = 0; i < 3; ++i) {
    auto raw = attribute(std::string("in_accel_") + axes[i] + "_raw");
    if (!raw) {
      error_ = "accelerometer at " + dir_ + " stopped answering";
      return std::nullopt;
    }
    r.accel[i] = *raw * accel_scale_[i];
    if (has_gyro_) {
      auto g = attribute(std::string("in_anglvel_") + axes[i] + "_raw");
      r.gyro[i] = g ? *g * gyro_scale_[i] : 0.0;
    }
  }
  r.has_gyro = has_gyro_;
  return r;
}

void IioImuSource::close() {
  open_ = false;
}

GravityFilter::GravityFilter(Params params, AxisMap axes) : params_(params), axes_(axes) {}

void GravityFilter::update(const ImuReading& reading) {
  const Vec3 a = axes_.toCamera(reading.accel);
  const double n = norm(a);
  if (!(n > 1e-6) || !std::isfinite(n)) return;  // free fall or a bad sample: keep estimate
  const Vec3 measured_down = -a * (1.0 / n);
  if (!ready_) {
    down_ = measured_down;
    last_time_s_ = reading.time_s;
    ready_ = true;
    return;
  }
  const double dt = std::clamp(reading.time_s - last_time_s_, 0.0, 1.0);
  last_time_s_ = reading.time_s;
  if (params_.use_gyro && reading.has_gyro) {
    // The device turns by w dt, so a fixed world vector turns by -w dt in device axes.
    const Vec3 w = axes_.toCamera(reading.gyro);
    down_ = down_ - w.cross(down_) * dt;
  }
  const double alpha = dt / (params_.time_constant_s + dt);
  down_ = down_ + alpha * (measured_down - down_);
  const double m = norm(down_);
  if (m > 1e-9) down_ = down_ * (1.0 / m);
}

double GravityFilter::rollDeg() const {
  return rollFromGravity(down_).value_or(0.0);
}

std::optional<double> rollFromGravity(const Vec3& down, double min_in_plane) {
  const double in_plane = std::hypot(down[0], down[1]);
  const double n = norm(down);
  if (n <= 0 || in_plane / n < min_in_plane) return std::nullopt;
  // Upright: down = (0, 1). Content rotated CCW by r shows down at (sin r, cos r).
  return std::atan2(down[0], down[1]) * 180.0 / kPi;
}

Vec3 accelForRoll(double roll_deg, double pitch_deg) {
  const double r = roll_deg * kPi / 180.0, p = pitch_deg * kPi / 180.0;
  const Vec3 down(std::sin(r) * std::cos(p), std::cos(r) * std::cos(p), std::sin(p));
  return -9.80665 * down;
}

}  // namespace roomcast::imu
