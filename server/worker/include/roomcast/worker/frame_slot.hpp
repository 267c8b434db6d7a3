#pragma once
// A one-frame mailbox between the capture thread and one consumer (tracking, or the
// full-frame encoder): the freshest frame wins. put() replaces a frame the consumer has not
// taken yet and counts it as dropped, so a slow consumer never slows the camera and no queue
// grows. For a non-live source (a file read for analysis) put() can instead wait until the
// consumer took the previous frame, which makes the pipeline lossless. Thread-safe: one
// producer, one consumer; close() wakes both for shutdown.

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>

#include "roomcast/worker/frame.hpp"

namespace roomcast::worker {

class LatestFrameSlot {
 public:
  // wait_for_consumer: block until the previous frame was taken (lossless) instead of
  // replacing it. Returns false when the slot is closed.
  bool put(std::shared_ptr<const Frame> frame, bool wait_for_consumer = false);
  // The freshest frame, waiting up to `timeout`; nullptr on timeout or when closed and empty.
  std::shared_ptr<const Frame> take(std::chrono::milliseconds timeout);
  // Drops a pending frame without counting it (the consumer went away).
  void clear();
  void close();
  bool closed() const;
  std::uint64_t dropped() const;

 private:
  mutable std::mutex mutex_;
  std::condition_variable cv_;
  std::shared_ptr<const Frame> frame_;
  std::uint64_t dropped_ = 0;
  bool closed_ = false;
};

}  // namespace roomcast::worker
