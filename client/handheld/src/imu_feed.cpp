#include "roomcast/handheld/imu_feed.hpp"

#include <cmath>

namespace roomcast::handheld {

ImuFeed::ImuFeed(const std::string& uri, const std::string& axes, imu::GravityFilter::Params filter)
    : uri_(uri), source_(imu::makeImuSource(uri)), filter_(filter, imu::AxisMap(axes)) {
  live_ = uri.rfind("iio:", 0) == 0;
}

bool ImuFeed::open() {
  if (!source_->open()) {
    error_ = source_->error();
    return false;
  }
  return true;
}

std::optional<double> ImuFeed::advanceTo(double t_s) {
  consumed_.clear();
  auto take = [this](const imu::ImuReading& r) {
    if (!std::isfinite(r.accel[0]) || !std::isfinite(r.accel[1]) || !std::isfinite(r.accel[2]))
      return;  // a broken sample never reaches the filter
    filter_.update(r);
    consumed_.push_back(r);
    ++readings_;
  };
  if (live_) {
    if (auto r = source_->read()) {
      take(*r);
    } else {
      error_ = source_->error();  // unplugged: keep the last roll, say why once per call
    }
  } else {
    while (!ended_) {
      if (!pending_) {
        pending_ = source_->read();
        if (!pending_) {
          ended_ = true;
          error_ = source_->error();
          break;
        }
        if (!t0_) t0_ = pending_->time_s;
      }
      if (pending_->time_s - *t0_ > t_s + 1e-9) break;
      take(*pending_);
      pending_.reset();
    }
  }
  if (filter_.ready()) roll_deg_ = imu::rollFromGravity(filter_.down());
  return roll_deg_;
}

}  // namespace roomcast::handheld
