#include "roomcast/worker/v4l2_device.hpp"

#include <fcntl.h>
#include <poll.h>

#include <cerrno>
#include <cstring>

namespace roomcast::worker {

std::string fourccName(std::uint32_t fourcc) {
  std::string s;
  for (int i = 0; i < 4; ++i) {
    const char c = static_cast<char>((fourcc >> (8 * i)) & 0xff);
    s += (c >= 32 && c < 127) ? c : '?';
  }
  return s;
}

// ---------------------------------------------------------------- V4l2BufferPool

V4l2BufferPool::~V4l2BufferPool() {
  for (auto& m : mappings_) {
    if (m.address) io_.munmap(m.address, m.length);
  }
}

std::span<const std::uint8_t> V4l2BufferPool::data(unsigned index, std::size_t bytes) const {
  if (index >= mappings_.size()) return {};
  const auto& m = mappings_[index];
  return {static_cast<const std::uint8_t*>(m.address), std::min(bytes, m.length)};
}

void V4l2BufferPool::giveBack(unsigned index) {
  std::lock_guard lock(mutex_);
  if (lent_ > 0) --lent_;
  returned_.push_back(index);
}

std::vector<unsigned> V4l2BufferPool::takeReturned() {
  std::lock_guard lock(mutex_);
  std::vector<unsigned> out;
  out.swap(returned_);
  return out;
}

std::size_t V4l2BufferPool::outstanding() const {
  std::lock_guard lock(mutex_);
  return lent_;
}

// ---------------------------------------------------------------- V4l2Device

V4l2Device::V4l2Device(std::string path, V4l2Io& io) : path_(std::move(path)), io_(io) {}

V4l2Device::~V4l2Device() {
  close();
}

int V4l2Device::open() {
  if (fd_.valid()) return 0;
  // Non-blocking: DQBUF must never block the capture thread (poll() does the waiting).
  const int fd = io_.open(path_, O_RDWR | O_NONBLOCK);
  if (fd < 0) return fd;
  fd_ = UniqueFd(&io_, fd);

  v4l2_capability cap{};
  int ret = io_.ioctl(fd_.get(), VIDIOC_QUERYCAP, &cap);
  if (ret < 0) {
    close();
    return ret == -EINVAL ? -ENOTTY : ret;
  }
  caps_.driver = reinterpret_cast<const char*>(cap.driver);
  caps_.card = reinterpret_cast<const char*>(cap.card);
  caps_.bus_info = reinterpret_cast<const char*>(cap.bus_info);
  // Devices with several nodes report the node's own capabilities in device_caps.
  caps_.capabilities =
      (cap.capabilities & V4L2_CAP_DEVICE_CAPS) ? cap.device_caps : cap.capabilities;
  if (!(caps_.capabilities & V4L2_CAP_VIDEO_CAPTURE) ||
      !(caps_.capabilities & V4L2_CAP_STREAMING)) {
    close();
    return -ENODEV;
  }
  return 0;
}

void V4l2Device::close() {
  if (!fd_.valid()) return;
  if (streaming_) streamOff();
  releaseBuffers();
  fd_.reset();
}

std::vector<V4l2Device::FormatDesc> V4l2Device::enumerateFormats() {
  std::vector<FormatDesc> out;
  if (!fd_.valid()) return out;
  for (unsigned i = 0;; ++i) {
    v4l2_fmtdesc desc{};
    desc.index = i;
    desc.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    if (io_.ioctl(fd_.get(), VIDIOC_ENUM_FMT, &desc) < 0) break;
    FormatDesc fd;
    fd.fourcc = desc.pixelformat;
    fd.description = reinterpret_cast<const char*>(desc.description);
    fd.compressed = desc.flags & V4L2_FMT_FLAG_COMPRESSED;
    for (unsigned j = 0;; ++j) {
      v4l2_frmsizeenum size{};
      size.index = j;
      size.pixel_format = desc.pixelformat;
      if (io_.ioctl(fd_.get(), VIDIOC_ENUM_FRAMESIZES, &size) < 0) break;
      if (size.type == V4L2_FRMSIZE_TYPE_DISCRETE) {
        FrameSize fs{
            static_cast<int>(size.discrete.width), static_cast<int>(size.discrete.height), {}};
        for (unsigned k = 0;; ++k) {
          v4l2_frmivalenum ival{};
          ival.index = k;
          ival.pixel_format = desc.pixelformat;
          ival.width = size.discrete.width;
          ival.height = size.discrete.height;
          if (io_.ioctl(fd_.get(), VIDIOC_ENUM_FRAMEINTERVALS, &ival) < 0) break;
          if (ival.type != V4L2_FRMIVAL_TYPE_DISCRETE) break;
          if (ival.discrete.numerator > 0) {
            fs.fps.push_back(static_cast<double>(ival.discrete.denominator) /
                             ival.discrete.numerator);
          }
        }
        fd.sizes.push_back(std::move(fs));
      } else {
        // Stepwise or continuous: the range's ends.
        fd.sizes.push_back({static_cast<int>(size.stepwise.min_width),
                            static_cast<int>(size.stepwise.min_height),
                            {}});
        fd.sizes.push_back({static_cast<int>(size.stepwise.max_width),
                            static_cast<int>(size.stepwise.max_height),
                            {}});
        break;
      }
    }
    out.push_back(std::move(fd));
  }
  return out;
}

int V4l2Device::getFormat(Format& format) {
  v4l2_format fmt{};
  fmt.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  const int ret = io_.ioctl(fd_.get(), VIDIOC_G_FMT, &fmt);
  if (ret < 0) return ret;
  format.fourcc = fmt.fmt.pix.pixelformat;
  format.width = static_cast<int>(fmt.fmt.pix.width);
  format.height = static_cast<int>(fmt.fmt.pix.height);
  format.bytes_per_line = fmt.fmt.pix.bytesperline;
  format.size_image = fmt.fmt.pix.sizeimage;
  return 0;
}

int V4l2Device::setFormat(Format& format) {
  v4l2_format fmt{};
  fmt.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  fmt.fmt.pix.width = static_cast<std::uint32_t>(format.width);
  fmt.fmt.pix.height = static_cast<std::uint32_t>(format.height);
  fmt.fmt.pix.pixelformat = format.fourcc;
  fmt.fmt.pix.field = V4L2_FIELD_ANY;
  const int ret = io_.ioctl(fd_.get(), VIDIOC_S_FMT, &fmt);
  if (ret < 0) return ret;
  format.fourcc = fmt.fmt.pix.pixelformat;
  format.width = static_cast<int>(fmt.fmt.pix.width);
  format.height = static_cast<int>(fmt.fmt.pix.height);
  format.bytes_per_line = fmt.fmt.pix.bytesperline;
  format.size_image = fmt.fmt.pix.sizeimage;
  return 0;
}

int V4l2Device::setFrameRate(double& fps) {
  v4l2_streamparm parm{};
  parm.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  int ret = io_.ioctl(fd_.get(), VIDIOC_G_PARM, &parm);
  if (ret < 0) return ret;
  if (!(parm.parm.capture.capability & V4L2_CAP_TIMEPERFRAME)) {
    // The driver has a fixed rate: report it when known.
    const auto& tpf = parm.parm.capture.timeperframe;
    if (tpf.numerator > 0) fps = static_cast<double>(tpf.denominator) / tpf.numerator;
    return -ENOTSUP;
  }
  parm.parm.capture.timeperframe.numerator = 1000;
  parm.parm.capture.timeperframe.denominator = static_cast<std::uint32_t>(fps * 1000.0 + 0.5);
  ret = io_.ioctl(fd_.get(), VIDIOC_S_PARM, &parm);
  if (ret < 0) return ret;
  const auto& tpf = parm.parm.capture.timeperframe;
  if (tpf.numerator > 0) fps = static_cast<double>(tpf.denominator) / tpf.numerator;
  return 0;
}

std::optional<V4l2Device::Control> V4l2Device::queryControl(std::uint32_t id) {
  v4l2_queryctrl q{};
  q.id = id;
  if (io_.ioctl(fd_.get(), VIDIOC_QUERYCTRL, &q) < 0) return std::nullopt;
  if (q.flags & V4L2_CTRL_FLAG_DISABLED) return std::nullopt;
  Control c;
  c.id = q.id;
  c.name = reinterpret_cast<const char*>(q.name);
  c.minimum = q.minimum;
  c.maximum = q.maximum;
  c.step = q.step;
  c.default_value = q.default_value;
  c.type = q.type;
  return c;
}

int V4l2Device::getControl(std::uint32_t id, std::int32_t& value) {
  v4l2_control c{};
  c.id = id;
  const int ret = io_.ioctl(fd_.get(), VIDIOC_G_CTRL, &c);
  if (ret == 0) value = c.value;
  return ret;
}

int V4l2Device::setControl(std::uint32_t id, std::int32_t value) {
  v4l2_control c{};
  c.id = id;
  c.value = value;
  return io_.ioctl(fd_.get(), VIDIOC_S_CTRL, &c);
}

int V4l2Device::allocateBuffers(unsigned count) {
  if (pool_) return -EBUSY;
  v4l2_requestbuffers req{};
  req.count = count;
  req.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  req.memory = V4L2_MEMORY_MMAP;
  int ret = io_.ioctl(fd_.get(), VIDIOC_REQBUFS, &req);
  if (ret < 0) return ret;
  if (req.count == 0) return -ENOMEM;
  std::vector<V4l2BufferPool::Mapping> maps;
  for (unsigned i = 0; i < req.count; ++i) {
    v4l2_buffer buf{};
    buf.index = i;
    buf.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    buf.memory = V4L2_MEMORY_MMAP;
    ret = io_.ioctl(fd_.get(), VIDIOC_QUERYBUF, &buf);
    void* addr =
        ret < 0 ? nullptr : io_.mmap(buf.length, fd_.get(), static_cast<off_t>(buf.m.offset));
    if (!addr) {
      for (auto& m : maps) io_.munmap(m.address, m.length);
      req.count = 0;
      io_.ioctl(fd_.get(), VIDIOC_REQBUFS, &req);
      return ret < 0 ? ret : -ENOMEM;
    }
    maps.push_back({addr, buf.length});
  }
  pool_ = std::make_shared<V4l2BufferPool>(io_, std::move(maps));
  queued_ = 0;
  return static_cast<int>(pool_->size());
}

void V4l2Device::releaseBuffers() {
  if (!pool_) return;
  const bool lent_out = pool_->outstanding() > 0;
  pool_.reset();
  queued_ = 0;
  // vb2 refuses REQBUFS(0) with EBUSY while a buffer is still mapped; then the queue is
  // freed when the fd is closed and the last frame unmaps its buffer.
  if (!lent_out && fd_.valid()) {
    v4l2_requestbuffers req{};
    req.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    req.memory = V4L2_MEMORY_MMAP;
    io_.ioctl(fd_.get(), VIDIOC_REQBUFS, &req);
  }
}

int V4l2Device::queueBuffer(unsigned index) {
  if (!pool_ || index >= pool_->size()) return -EINVAL;
  v4l2_buffer buf{};
  buf.index = index;
  buf.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  buf.memory = V4L2_MEMORY_MMAP;
  const int ret = io_.ioctl(fd_.get(), VIDIOC_QBUF, &buf);
  if (ret == 0) ++queued_;
  return ret;
}

int V4l2Device::queueReturned() {
  if (!pool_) return 0;
  int first_error = 0;
  for (unsigned index : pool_->takeReturned()) {
    const int ret = queueBuffer(index);
    if (ret < 0 && first_error == 0) first_error = ret;
  }
  return first_error;
}

int V4l2Device::dequeueBuffer(Dequeued& out) {
  v4l2_buffer buf{};
  buf.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  buf.memory = V4L2_MEMORY_MMAP;
  const int ret = io_.ioctl(fd_.get(), VIDIOC_DQBUF, &buf);
  if (ret < 0) return ret;
  if (queued_ > 0) --queued_;
  out.index = buf.index;
  out.bytes_used = buf.bytesused;
  out.sequence = buf.sequence;
  out.error = buf.flags & V4L2_BUF_FLAG_ERROR;
  if ((buf.flags & V4L2_BUF_FLAG_TIMESTAMP_MASK) == V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC) {
    out.timestamp_us =
        static_cast<std::int64_t>(buf.timestamp.tv_sec) * 1000000 + buf.timestamp.tv_usec;
  } else {
    out.timestamp_us = -1;
  }
  return 0;
}

int V4l2Device::streamOn() {
  int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  const int ret = io_.ioctl(fd_.get(), VIDIOC_STREAMON, &type);
  if (ret == 0) streaming_ = true;
  return ret;
}

int V4l2Device::streamOff() {
  int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  streaming_ = false;
  queued_ = 0;  // STREAMOFF returns every queued buffer to user space
  return io_.ioctl(fd_.get(), VIDIOC_STREAMOFF, &type);
}

int V4l2Device::waitReadable(int timeout_ms) {
  short revents = 0;
  const int ret = io_.poll(fd_.get(), timeout_ms, revents);
  if (ret <= 0) return ret;
  // An unplugged device wakes poll with POLLERR/POLLHUP; DQBUF then says ENODEV.
  if ((revents & (POLLERR | POLLHUP | POLLNVAL)) && !(revents & POLLIN)) return -ENODEV;
  return 1;
}

}  // namespace roomcast::worker
