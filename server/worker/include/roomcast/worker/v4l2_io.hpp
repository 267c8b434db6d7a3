#pragma once
// The thin seam between the V4L2 code and the kernel: open/close/ioctl/mmap/munmap/poll.
// SystemV4l2Io forwards to the system calls; unit tests substitute a fake device, so
// negotiation, the buffer cycle, errors and unplugging are tested without hardware.
// Every call returns a value or -errno and never logs: the caller logs with context.
// Implementations must allow calls from several threads (the V4L2 code calls them from
// the capture thread only, but frames may unmap their buffers from another thread).

#include <sys/types.h>

#include <cstddef>
#include <string>

namespace roomcast::worker {

class V4l2Io {
 public:
  virtual ~V4l2Io() = default;
  virtual int open(const std::string& path, int flags) = 0;          // fd >= 0 or -errno
  virtual int close(int fd) = 0;                                     // 0 or -errno
  virtual int ioctl(int fd, unsigned long request, void* arg) = 0;   // 0 or -errno
  virtual void* mmap(std::size_t length, int fd, off_t offset) = 0;  // nullptr on failure
  virtual int munmap(void* address, std::size_t length) = 0;         // 0 or -errno
  // Waits until fd is readable: 1 ready (revents set), 0 timeout, -errno.
  virtual int poll(int fd, int timeout_ms, short& revents) = 0;
};

// The real system calls (ioctl retried on EINTR).
V4l2Io& systemV4l2Io();

// Owns one file descriptor opened through a V4l2Io; closes it once.
class UniqueFd {
 public:
  UniqueFd() = default;
  UniqueFd(V4l2Io* io, int fd) : io_(io), fd_(fd) {}
  ~UniqueFd() { reset(); }
  UniqueFd(UniqueFd&& other) noexcept : io_(other.io_), fd_(other.fd_) { other.fd_ = -1; }
  UniqueFd& operator=(UniqueFd&& other) noexcept {
    if (this != &other) {
      reset();
      io_ = other.io_;
      fd_ = other.fd_;
      other.fd_ = -1;
    }
    return *this;
  }
  UniqueFd(const UniqueFd&) = delete;
  UniqueFd& operator=(const UniqueFd&) = delete;

  int get() const { return fd_; }
  bool valid() const { return fd_ >= 0; }
  void reset() {
    if (fd_ >= 0 && io_) io_->close(fd_);
    fd_ = -1;
  }

 private:
  V4l2Io* io_ = nullptr;
  int fd_ = -1;
};

}  // namespace roomcast::worker
