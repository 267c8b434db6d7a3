#pragma once
// Inertial input for ego-motion compensation (seed: ego-motion compensated face detection),
// the client side's: the handheld program reads it, and the phone page's WebAssembly build can
// take the same sources (no OpenCV, only the C++ standard library).
// Sources: Linux IIO sysfs (`in_accel_{x,y,z}_raw` times `_scale`, optional
// `in_anglvel_*`), a CSV replay file (`t,ax,ay,az[,gx,gy,gz]`, t in seconds), or samples
// carried in the handheld's protocol messages. GravityFilter estimates gravity (low-pass,
// or complementary with the gyroscope); rollFromGravity() gives the device's roll about the
// camera axis from gravity projected onto the image plane.
//
// Conventions: camera axes x right, y down, z forward (OpenCV). An accelerometer at rest
// reads +9.81 m/s^2 pointing UP (the reaction to gravity). The IMU-to-camera rotation is a
// signed axis permutation such as "x,y,z" or "-y,x,z" (camera axis i = that IMU axis).
// Roll: the angle (degrees) by which the scene appears rotated counter-clockwise in the
// image, i.e. rotating the image by -roll makes it upright.

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace roomcast::imu {

// A 3-vector (m/s^2, rad/s or a direction). The arithmetic rounds as OpenCV's cv::Vec3d does
// (a scaled vector is each component times the factor), so results match the code that
// used cv::Vec3d to the last bit.
struct Vec3 {
  double v[3] = {0, 0, 0};
  Vec3() = default;
  Vec3(double x, double y, double z) : v{x, y, z} {}
  double& operator[](int i) { return v[i]; }
  double operator[](int i) const { return v[i]; }
  Vec3 cross(const Vec3& b) const {
    return {v[1] * b.v[2] - v[2] * b.v[1], v[2] * b.v[0] - v[0] * b.v[2],
            v[0] * b.v[1] - v[1] * b.v[0]};
  }
  friend Vec3 operator+(const Vec3& a, const Vec3& b) {
    return {a.v[0] + b.v[0], a.v[1] + b.v[1], a.v[2] + b.v[2]};
  }
  friend Vec3 operator-(const Vec3& a, const Vec3& b) {
    return {a.v[0] - b.v[0], a.v[1] - b.v[1], a.v[2] - b.v[2]};
  }
  friend Vec3 operator-(const Vec3& a) { return {-a.v[0], -a.v[1], -a.v[2]}; }
  friend Vec3 operator*(const Vec3& a, double k) { return {a.v[0] * k, a.v[1] * k, a.v[2] * k}; }
  friend Vec3 operator*(double k, const Vec3& a) { return a * k; }
  friend bool operator==(const Vec3& a, const Vec3& b) = default;
};
// Euclidean length.
double norm(const Vec3& a);

struct ImuReading {
  double time_s = 0;
  Vec3 accel{0, 0, 0};  // m/s^2, IMU axes
  Vec3 gyro{0, 0, 0};   // rad/s, IMU axes (0 when absent)
  bool has_gyro = false;
};

// Signed axis permutation from IMU axes to camera axes. Throws std::invalid_argument.
class AxisMap {
 public:
  AxisMap() = default;
  explicit AxisMap(const std::string& spec);
  Vec3 toCamera(const Vec3& imu) const;

 private:
  int axis_[3] = {0, 1, 2};
  double sign_[3] = {1, 1, 1};
};

// A source of IMU readings. Lifecycle: open() validates, read() returns the next reading or
// nullopt at the end (replay) / on error (error() says why); close() is safe twice.
class ImuSource {
 public:
  virtual ~ImuSource() = default;
  virtual bool open() = 0;
  virtual std::optional<ImuReading> read() = 0;
  virtual void close() = 0;
  virtual const std::string& error() const = 0;
};

// `iio:/sys/bus/iio/devices/iio:device0` (any folder with the IIO attribute files, which
// is the test seam), `csv:PATH`. Throws std::invalid_argument for an unknown scheme.
std::unique_ptr<ImuSource> makeImuSource(const std::string& uri);

class CsvImuSource : public ImuSource {
 public:
  explicit CsvImuSource(std::string path);
  ~CsvImuSource() override;
  bool open() override;
  std::optional<ImuReading> read() override;
  void close() override;
  const std::string& error() const override { return error_; }

 private:
  std::string path_;
  std::vector<ImuReading> rows_;
  std::size_t next_ = 0;
  std::string error_;
};

class IioImuSource : public ImuSource {
 public:
  explicit IioImuSource(std::string device_dir);
  ~IioImuSource() override;
  bool open() override;
  std::optional<ImuReading> read() override;  // one polled reading, stamped now
  void close() override;
  const std::string& error() const override { return error_; }

 private:
  std::optional<double> attribute(const std::string& name) const;
  std::string dir_;
  double accel_scale_[3] = {1, 1, 1};
  double gyro_scale_[3] = {1, 1, 1};
  bool has_gyro_ = false;
  bool open_ = false;
  std::string error_;
};

// Gravity estimate in camera axes (pointing DOWN, unit length once initialised).
class GravityFilter {
 public:
  struct Params {
    double time_constant_s = 0.3;  // low-pass time constant of the accelerometer
    bool use_gyro = true;          // complementary filter when the gyro is present
  };
  GravityFilter() : GravityFilter(Params{}, AxisMap{}) {}
  GravityFilter(Params params, AxisMap axes);
  void update(const ImuReading& reading);
  bool ready() const { return ready_; }
  Vec3 down() const { return down_; }
  double rollDeg() const;

 private:
  Params params_;
  AxisMap axes_;
  Vec3 down_{0, 1, 0};
  double last_time_s_ = 0;
  bool ready_ = false;
};

// Roll (deg) from a gravity "down" vector in camera axes; nullopt when gravity is (nearly)
// along the optical axis and the roll is undefined.
std::optional<double> rollFromGravity(const Vec3& down_camera, double min_in_plane = 0.15);
// The accelerometer reading (IMU axes = camera axes) a device rolled by `roll_deg` and
// pitched by `pitch_deg` would give at rest.
Vec3 accelForRoll(double roll_deg, double pitch_deg = 0);

}  // namespace roomcast::imu
