#pragma once
// ImuFeed: the handheld's inertial input, aligned with its frames. Wraps an ImuSource
// (`iio:DIR` live, or `csv:PATH` replay) and a GravityFilter; advanceTo(t) consumes every
// reading up to stream time t and returns the device roll (deg, scene counter-clockwise in
// the image, see roomcast/imu/imu.hpp). A replay's time axis starts at its first row
// (row t - t0 is stream time); a live IIO device is polled once per call (its reading is
// "now"). The readings consumed by the last call are kept so the runner can forward them
// to the editor as ImuSample messages.
//
// Rotation output: imageAngleRad() is the same roll in the motion engine's convention (the
// angle of image content, y down, so a device roll r turns the content by -r).
//
// Lifecycle: construct, open() (false with error()), then advanceTo() from one thread.
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "roomcast/imu/imu.hpp"

namespace roomcast::handheld {

class ImuFeed {
 public:
  // `axes`: the IMU-to-camera axis map ("x,y,z", "-y,x,z", ...). Throws
  // std::invalid_argument for an unknown scheme or a bad axis map.
  ImuFeed(const std::string& uri, const std::string& axes,
          imu::GravityFilter::Params filter = imu::GravityFilter::Params{});
  bool open();
  const std::string& error() const { return error_; }
  const std::string& uri() const { return uri_; }

  // Consumes readings up to stream time t_s; the roll once gravity is known and the
  // device is not looking straight down (nullopt otherwise).
  std::optional<double> advanceTo(double t_s);
  const std::vector<imu::ImuReading>& consumed() const { return consumed_; }
  // Stream time (s) of a reading consumed by advanceTo(t_s): a replay's own clock from its
  // first row; a live reading is taken at the frame, so t_s.
  double streamTime(const imu::ImuReading& r, double t_s) const {
    return live_ || !t0_ ? t_s : r.time_s - *t0_;
  }
  std::optional<double> rollDeg() const { return roll_deg_; }
  std::optional<double> imageAngleRad() const {
    if (!roll_deg_) return std::nullopt;
    return -*roll_deg_ * 3.14159265358979323846 / 180.0;
  }
  bool ended() const { return ended_; }
  long readings() const { return readings_; }

 private:
  std::string uri_;
  std::unique_ptr<imu::ImuSource> source_;
  imu::GravityFilter filter_;
  bool live_ = false;
  bool ended_ = false;
  std::optional<imu::ImuReading> pending_;  // replay: the first reading after the last advanceTo
  std::optional<double> t0_;
  std::optional<double> roll_deg_;
  std::vector<imu::ImuReading> consumed_;
  long readings_ = 0;
  std::string error_;
};

}  // namespace roomcast::handheld
