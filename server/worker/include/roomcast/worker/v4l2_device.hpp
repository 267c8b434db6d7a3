#pragma once
// A V4L2 video capture node (/dev/videoN) driven directly through the V4L2 API: capability
// check, format and frame-rate negotiation, controls, mmap buffers and streaming. Modelled
// on libcamera's V4L2VideoDevice: the constructor stores the path; open() opens the node
// and checks that it captures video with streaming I/O; close() is safe to call twice and
// the destructor calls it. Methods return 0 (or a count) or -errno and do not log; the
// caller logs with context. All calls go through a V4l2Io seam (the system calls, or a fake
// device in tests). Not thread-safe: one thread (the capture thread) drives the device.
// Mapped buffers are held by a shared BufferPool, so a frame that still references a buffer
// after the device was closed (unplug) keeps its memory mapped until it is dropped.

#include <linux/videodev2.h>

#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "roomcast/worker/v4l2_io.hpp"

namespace roomcast::worker {

std::string fourccName(std::uint32_t fourcc);

// The mmap'ed driver buffers of one streaming session. Shared by the device and by every
// frame that borrows a buffer; unmapped when the last owner drops it. Buffers handed back by
// frames (on any thread) wait in a return list that the capture thread drains with QBUF.
class V4l2BufferPool {
 public:
  struct Mapping {
    void* address = nullptr;
    std::size_t length = 0;
  };
  V4l2BufferPool(V4l2Io& io, std::vector<Mapping> mappings)
      : io_(io), mappings_(std::move(mappings)) {}
  ~V4l2BufferPool();
  V4l2BufferPool(const V4l2BufferPool&) = delete;
  V4l2BufferPool& operator=(const V4l2BufferPool&) = delete;

  std::size_t size() const { return mappings_.size(); }
  std::span<const std::uint8_t> data(unsigned index, std::size_t bytes) const;
  void giveBack(unsigned index);         // any thread
  std::vector<unsigned> takeReturned();  // capture thread
  std::size_t outstanding() const;       // buffers lent out, not yet given back

  void markLent() {
    std::lock_guard lock(mutex_);
    ++lent_;
  }

 private:
  V4l2Io& io_;
  std::vector<Mapping> mappings_;
  mutable std::mutex mutex_;
  std::vector<unsigned> returned_;
  std::size_t lent_ = 0;
};

class V4l2Device {
 public:
  struct Capability {
    std::string driver, card, bus_info;
    std::uint32_t capabilities = 0;  // device_caps when the driver reports them
  };
  struct FrameSize {
    int width = 0, height = 0;
    std::vector<double> fps;  // discrete frame rates (empty when stepwise/unknown)
  };
  struct FormatDesc {
    std::uint32_t fourcc = 0;
    std::string description;
    bool compressed = false;
    std::vector<FrameSize> sizes;  // discrete sizes, or the min and max of a stepwise range
  };
  struct Format {
    std::uint32_t fourcc = 0;
    int width = 0, height = 0;
    std::uint32_t bytes_per_line = 0, size_image = 0;
  };
  struct Control {
    std::uint32_t id = 0;
    std::string name;
    std::int32_t minimum = 0, maximum = 0, step = 0, default_value = 0;
    std::uint32_t type = 0;
  };
  struct Dequeued {
    unsigned index = 0;
    std::size_t bytes_used = 0;
    std::uint32_t sequence = 0;
    std::int64_t timestamp_us = -1;  // CLOCK_MONOTONIC stamp from the driver, -1 if none
    bool error = false;              // V4L2_BUF_FLAG_ERROR: the data may be corrupt
  };

  V4l2Device(std::string path, V4l2Io& io);
  ~V4l2Device();
  V4l2Device(const V4l2Device&) = delete;
  V4l2Device& operator=(const V4l2Device&) = delete;

  // Opens the node (non-blocking) and checks VIDEO_CAPTURE + STREAMING. -ENOTTY: not V4L2;
  // -ENODEV: a V4L2 node that cannot capture or stream.
  int open();
  void close();
  bool isOpen() const { return fd_.valid(); }
  const std::string& path() const { return path_; }
  const Capability& capability() const { return caps_; }

  std::vector<FormatDesc> enumerateFormats();
  int getFormat(Format& format);
  // VIDIOC_S_FMT; `format` is updated with what the driver chose (it may differ).
  int setFormat(Format& format);
  // VIDIOC_S_PARM; `fps` is updated with the driver's rate.
  int setFrameRate(double& fps);

  std::optional<Control> queryControl(std::uint32_t id);
  int getControl(std::uint32_t id, std::int32_t& value);
  int setControl(std::uint32_t id, std::int32_t value);

  // REQBUFS + QUERYBUF + mmap. Returns the number of buffers (the driver may give fewer or
  // more than asked) or -errno.
  int allocateBuffers(unsigned count);
  // Drops this device's reference to the pool (buffers still lent out stay mapped) and
  // frees the driver's buffers when nothing is lent out.
  void releaseBuffers();
  const std::shared_ptr<V4l2BufferPool>& pool() const { return pool_; }
  unsigned queuedCount() const { return queued_; }

  int queueBuffer(unsigned index);
  // Queues every buffer frames have given back since the last call.
  int queueReturned();
  int dequeueBuffer(Dequeued& out);
  int streamOn();
  int streamOff();
  // 1 readable, 0 timeout, -errno (-ENODEV when the device reports an error/hang-up).
  int waitReadable(int timeout_ms);

 private:
  std::string path_;
  V4l2Io& io_;
  UniqueFd fd_;
  Capability caps_;
  std::shared_ptr<V4l2BufferPool> pool_;
  unsigned queued_ = 0;
  bool streaming_ = false;
};

}  // namespace roomcast::worker
