#include "roomcast/worker/v4l2_io.hpp"

#include <fcntl.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/mman.h>
#include <unistd.h>

#include <cerrno>

namespace roomcast::worker {

namespace {

class SystemV4l2Io final : public V4l2Io {
 public:
  int open(const std::string& path, int flags) override {
    const int fd = ::open(path.c_str(), flags | O_CLOEXEC);
    return fd < 0 ? -errno : fd;
  }
  int close(int fd) override { return ::close(fd) < 0 ? -errno : 0; }
  int ioctl(int fd, unsigned long request, void* arg) override {
    int ret;
    do {
      ret = ::ioctl(fd, request, arg);
    } while (ret < 0 && errno == EINTR);
    return ret < 0 ? -errno : 0;
  }
  void* mmap(std::size_t length, int fd, off_t offset) override {
    void* p = ::mmap(nullptr, length, PROT_READ | PROT_WRITE, MAP_SHARED, fd, offset);
    return p == MAP_FAILED ? nullptr : p;
  }
  int munmap(void* address, std::size_t length) override {
    return ::munmap(address, length) < 0 ? -errno : 0;
  }
  int poll(int fd, int timeout_ms, short& revents) override {
    pollfd pfd{fd, POLLIN | POLLPRI, 0};
    int ret;
    do {
      ret = ::poll(&pfd, 1, timeout_ms);
    } while (ret < 0 && errno == EINTR);
    if (ret < 0) return -errno;
    revents = pfd.revents;
    return ret;
  }
};

}  // namespace

V4l2Io& systemV4l2Io() {
  static SystemV4l2Io io;
  return io;
}

}  // namespace roomcast::worker
