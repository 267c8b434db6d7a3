#include "roomcast/worker/frame_slot.hpp"

namespace roomcast::worker {

bool LatestFrameSlot::put(std::shared_ptr<const Frame> frame, bool wait_for_consumer) {
  std::shared_ptr<const Frame> old;  // released outside the lock (may requeue a V4L2 buffer)
  {
    std::unique_lock lock(mutex_);
    if (wait_for_consumer) cv_.wait(lock, [&] { return !frame_ || closed_; });
    if (closed_) return false;
    if (frame_) ++dropped_;
    old = std::move(frame_);
    frame_ = std::move(frame);
  }
  cv_.notify_all();
  return true;
}

std::shared_ptr<const Frame> LatestFrameSlot::take(std::chrono::milliseconds timeout) {
  std::shared_ptr<const Frame> out;
  {
    std::unique_lock lock(mutex_);
    cv_.wait_for(lock, timeout, [&] { return frame_ || closed_; });
    out = std::move(frame_);
    frame_.reset();
  }
  if (out) cv_.notify_all();
  return out;
}

void LatestFrameSlot::clear() {
  std::shared_ptr<const Frame> old;
  {
    std::lock_guard lock(mutex_);
    old = std::move(frame_);
    frame_.reset();
  }
  cv_.notify_all();
}

void LatestFrameSlot::close() {
  {
    std::lock_guard lock(mutex_);
    closed_ = true;
  }
  cv_.notify_all();
}

bool LatestFrameSlot::closed() const {
  std::lock_guard lock(mutex_);
  return closed_;
}

std::uint64_t LatestFrameSlot::dropped() const {
  std::lock_guard lock(mutex_);
  return dropped_;
}

}  // namespace roomcast::worker
