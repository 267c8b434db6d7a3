#pragma once
// A fake V4L2 capture device behind the V4l2Io seam: it answers the ioctls the worker uses
// the way the kernel's vb2/UVC code does (S_FMT picks the nearest size and substitutes an
// unknown pixel format, poll() reports POLLERR when no buffer is queued, DQBUF on an
// unplugged device fails with ENODEV), fills dequeued buffers with a JPEG or YUYV image,
// and counts what was called. Tests flip `present`, `stalled` and `next_error_flag`.
#include <linux/videodev2.h>
#include <poll.h>

#include <cerrno>
#include <cstring>
#include <deque>
#include <map>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "roomcast/common/clock.hpp"
#include "roomcast/worker/v4l2_io.hpp"

namespace fake {

struct Size {
  std::uint32_t w, h;
};

class FakeV4l2 : public roomcast::worker::V4l2Io {
 public:
  std::string path = "/dev/video0";
  bool present = true;
  bool capture_capable = true;
  bool stalled = false;          // streaming but no frame ever arrives (no signal)
  bool next_error_flag = false;  // the next dequeued buffer carries V4L2_BUF_FLAG_ERROR
  std::vector<std::uint32_t> formats{V4L2_PIX_FMT_YUYV, V4L2_PIX_FMT_MJPEG};
  std::vector<Size> sizes{{640, 480}, {1280, 720}, {320, 240}};
  std::vector<double> rates{30, 15};
  unsigned max_buffers = 8;
  std::map<std::uint32_t, v4l2_queryctrl> controls;
  std::map<std::uint32_t, std::int32_t> values;
  std::vector<std::pair<std::uint32_t, std::int32_t>> control_writes;

  // Observations.
  int opens = 0, closes = 0, qbufs = 0, dqbufs = 0, streamons = 0, streamoffs = 0, munmaps = 0;
  int open_fds = 0;
  std::string last_jpeg;  // the bytes of the last MJPEG frame handed out

  FakeV4l2() {}

  void addControl(std::uint32_t id, const char* name, std::int32_t min, std::int32_t max,
                  std::int32_t def, std::uint32_t type = V4L2_CTRL_TYPE_INTEGER) {
    v4l2_queryctrl q{};
    q.id = id;
    q.type = type;
    std::snprintf(reinterpret_cast<char*>(q.name), sizeof(q.name), "%s", name);
    q.minimum = min;
    q.maximum = max;
    q.step = 1;
    q.default_value = def;
    controls[id] = q;
    values[id] = def;
  }

  int open(const std::string& p, int) override {
    std::lock_guard lock(mutex_);
    if (!present || p != path) return -ENOENT;
    ++opens;
    ++open_fds;
    return 42;
  }
  int close(int) override {
    std::lock_guard lock(mutex_);
    ++closes;
    --open_fds;
    streaming_ = false;
    queue_.clear();
    // Closing frees the queue; memory still mapped by the process stays valid (as in vb2).
    for (auto& b : buffers_) retired_.push_back(std::move(b));
    buffers_.clear();
    return 0;
  }
  void* mmap(std::size_t length, int, off_t offset) override {
    std::lock_guard lock(mutex_);
    const auto index = static_cast<std::size_t>(offset / kPage);
    if (!present || index >= buffers_.size() || length != buffers_[index].size()) return nullptr;
    return buffers_[index].data();
  }
  int munmap(void*, std::size_t) override {
    std::lock_guard lock(mutex_);
    ++munmaps;
    return 0;
  }
  int poll(int fd, int timeout_ms, short& revents) override {
    const int ready = pollNow(revents);
    if (ready == 0 && timeout_ms > 0) {  // nothing will arrive: time out as the kernel would
      std::this_thread::sleep_for(std::chrono::milliseconds(timeout_ms));
    }
    (void)fd;
    return ready;
  }
  int pollNow(short& revents) {
    std::lock_guard lock(mutex_);
    revents = 0;
    if (!present) {
      revents = POLLERR | POLLHUP;
      return 1;
    }
    if (streaming_ && queue_.empty()) {  // vb2: nothing queued -> POLLERR at once
      revents = POLLERR;
      return 1;
    }
    if (!streaming_ || stalled) return 0;
    revents = POLLIN;
    return 1;
  }

  int ioctl(int, unsigned long request, void* arg) override {
    std::lock_guard lock(mutex_);
    if (!present) return -ENODEV;
    switch (request) {
      case VIDIOC_QUERYCAP: {
        auto* c = static_cast<v4l2_capability*>(arg);
        *c = {};
        std::snprintf(reinterpret_cast<char*>(c->driver), sizeof(c->driver), "fakecam");
        std::snprintf(reinterpret_cast<char*>(c->card), sizeof(c->card), "Fake Camera");
        std::snprintf(reinterpret_cast<char*>(c->bus_info), sizeof(c->bus_info), "usb-fake-1");
        const std::uint32_t node =
            capture_capable ? (V4L2_CAP_VIDEO_CAPTURE | V4L2_CAP_STREAMING) : V4L2_CAP_META_CAPTURE;
        c->capabilities = node | V4L2_CAP_DEVICE_CAPS;
        c->device_caps = node;
        return 0;
      }
      case VIDIOC_ENUM_FMT: {
        auto* d = static_cast<v4l2_fmtdesc*>(arg);
        if (d->index >= formats.size()) return -EINVAL;
        d->pixelformat = formats[d->index];
        d->flags = formats[d->index] == V4L2_PIX_FMT_MJPEG ? V4L2_FMT_FLAG_COMPRESSED : 0;
        std::snprintf(reinterpret_cast<char*>(d->description), sizeof(d->description), "%s",
                      formats[d->index] == V4L2_PIX_FMT_MJPEG ? "Motion-JPEG" : "YUYV 4:2:2");
        return 0;
      }
      case VIDIOC_ENUM_FRAMESIZES: {
        auto* s = static_cast<v4l2_frmsizeenum*>(arg);
        if (s->index >= sizes.size()) return -EINVAL;
        s->type = V4L2_FRMSIZE_TYPE_DISCRETE;
        s->discrete.width = sizes[s->index].w;
        s->discrete.height = sizes[s->index].h;
        return 0;
      }
      case VIDIOC_ENUM_FRAMEINTERVALS: {
        auto* i = static_cast<v4l2_frmivalenum*>(arg);
        if (i->index >= rates.size()) return -EINVAL;
        i->type = V4L2_FRMIVAL_TYPE_DISCRETE;
        i->discrete.numerator = 1;
        i->discrete.denominator = static_cast<std::uint32_t>(rates[i->index]);
        return 0;
      }
      case VIDIOC_S_FMT: {
        if (streaming_ || !buffers_.empty()) return -EBUSY;
        auto* f = static_cast<v4l2_format*>(arg);
        std::uint32_t fourcc = f->fmt.pix.pixelformat;
        if (std::find(formats.begin(), formats.end(), fourcc) == formats.end())
          fourcc = formats.front();
        Size best = sizes.front();
        long best_d = -1;
        for (const auto& s : sizes) {
          const long d = std::labs(static_cast<long>(s.w) - static_cast<long>(f->fmt.pix.width)) +
                         std::labs(static_cast<long>(s.h) - static_cast<long>(f->fmt.pix.height));
          if (best_d < 0 || d < best_d) {
            best = s;
            best_d = d;
          }
        }
        fmt_ = {};
        fmt_.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
        fmt_.fmt.pix.pixelformat = fourcc;
        fmt_.fmt.pix.width = best.w;
        fmt_.fmt.pix.height = best.h;
        fmt_.fmt.pix.bytesperline = fourcc == V4L2_PIX_FMT_YUYV ? best.w * 2 : 0;
        fmt_.fmt.pix.sizeimage =
            fourcc == V4L2_PIX_FMT_YUYV ? best.w * best.h * 2 : best.w * best.h;
        *f = fmt_;
        return 0;
      }
      case VIDIOC_G_FMT:
        *static_cast<v4l2_format*>(arg) = fmt_;
        return 0;
      case VIDIOC_G_PARM: {
        auto* p = static_cast<v4l2_streamparm*>(arg);
        p->parm.capture.capability = V4L2_CAP_TIMEPERFRAME;
        p->parm.capture.timeperframe = {1, static_cast<std::uint32_t>(rate_)};
        return 0;
      }
      case VIDIOC_S_PARM: {
        auto* p = static_cast<v4l2_streamparm*>(arg);
        const double asked = static_cast<double>(p->parm.capture.timeperframe.denominator) /
                             std::max<std::uint32_t>(1, p->parm.capture.timeperframe.numerator);
        double best = rates.front();
        for (double r : rates)
          if (std::abs(r - asked) < std::abs(best - asked)) best = r;
        rate_ = best;
        p->parm.capture.capability = V4L2_CAP_TIMEPERFRAME;
        p->parm.capture.timeperframe = {1, static_cast<std::uint32_t>(rate_)};
        return 0;
      }
      case VIDIOC_QUERYCTRL: {
        auto* q = static_cast<v4l2_queryctrl*>(arg);
        auto it = controls.find(q->id);
        if (it == controls.end()) return -EINVAL;
        *q = it->second;
        return 0;
      }
      case VIDIOC_G_CTRL: {
        auto* c = static_cast<v4l2_control*>(arg);
        if (!controls.count(c->id)) return -EINVAL;
        c->value = values[c->id];
        return 0;
      }
      case VIDIOC_S_CTRL: {
        auto* c = static_cast<v4l2_control*>(arg);
        if (!controls.count(c->id)) return -EINVAL;
        const auto& q = controls[c->id];
        if (c->value < q.minimum || c->value > q.maximum) return -ERANGE;
        values[c->id] = c->value;
        control_writes.emplace_back(c->id, c->value);
        return 0;
      }
      case VIDIOC_REQBUFS: {
        auto* r = static_cast<v4l2_requestbuffers*>(arg);
        if (r->memory != V4L2_MEMORY_MMAP) return -EINVAL;
        if (streaming_) return -EBUSY;
        queue_.clear();
        buffers_.clear();
        r->count = std::min(r->count, max_buffers);
        for (unsigned i = 0; i < r->count; ++i)
          buffers_.emplace_back(fmt_.fmt.pix.sizeimage + 4096);
        queued_flags_.assign(r->count, false);
        return 0;
      }
      case VIDIOC_QUERYBUF: {
        auto* b = static_cast<v4l2_buffer*>(arg);
        if (b->index >= buffers_.size()) return -EINVAL;
        b->length = static_cast<std::uint32_t>(buffers_[b->index].size());
        b->m.offset = static_cast<std::uint32_t>(b->index * kPage);
        return 0;
      }
      case VIDIOC_QBUF: {
        auto* b = static_cast<v4l2_buffer*>(arg);
        if (b->index >= buffers_.size() || queued_flags_[b->index]) return -EINVAL;
        queued_flags_[b->index] = true;
        queue_.push_back(b->index);
        ++qbufs;
        return 0;
      }
      case VIDIOC_DQBUF: {
        auto* b = static_cast<v4l2_buffer*>(arg);
        if (!streaming_ || queue_.empty() || stalled) return -EAGAIN;
        const unsigned index = queue_.front();
        queue_.pop_front();
        queued_flags_[index] = false;
        ++dqbufs;
        b->index = index;
        b->bytesused = fill(index);
        b->sequence = static_cast<std::uint32_t>(sequence_++);
        b->flags = V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC | (next_error_flag ? V4L2_BUF_FLAG_ERROR : 0);
        next_error_flag = false;
        const std::int64_t now = roomcast::monotonicUs() - 500;  // exposed a little earlier
        b->timestamp.tv_sec = now / 1000000;
        b->timestamp.tv_usec = now % 1000000;
        return 0;
      }
      case VIDIOC_STREAMON:
        if (buffers_.empty()) return -EINVAL;
        streaming_ = true;
        ++streamons;
        return 0;
      case VIDIOC_STREAMOFF:
        streaming_ = false;
        queue_.clear();
        std::fill(queued_flags_.begin(), queued_flags_.end(), false);
        ++streamoffs;
        return 0;
      default:
        return -ENOTTY;
    }
  }

  unsigned queuedNow() {
    std::lock_guard lock(mutex_);
    return static_cast<unsigned>(queue_.size());
  }
  unsigned buffersNow() {
    std::lock_guard lock(mutex_);
    return static_cast<unsigned>(buffers_.size());
  }

 private:
  static constexpr off_t kPage = 1 << 24;

  // Fills buffer `index` with a frame: a blue-ish JPEG, or YUYV mid grey with the frame
  // number in the first luma byte. Returns bytesused.
  std::uint32_t fill(unsigned index) {
    auto& buf = buffers_[index];
    const int w = static_cast<int>(fmt_.fmt.pix.width), h = static_cast<int>(fmt_.fmt.pix.height);
    if (fmt_.fmt.pix.pixelformat == V4L2_PIX_FMT_MJPEG) {
      cv::Mat img(h, w, CV_8UC3, cv::Scalar(200, 60, 30));
      cv::putText(img, std::to_string(sequence_), {20, 60}, cv::FONT_HERSHEY_SIMPLEX, 2,
                  {255, 255, 255}, 3);
      std::vector<std::uint8_t> jpeg;
      cv::imencode(".jpg", img, jpeg);
      std::memcpy(buf.data(), jpeg.data(), std::min(jpeg.size(), buf.size()));
      last_jpeg.assign(jpeg.begin(), jpeg.end());
      return static_cast<std::uint32_t>(std::min(jpeg.size(), buf.size()));
    }
    for (std::size_t i = 0; i + 1 < static_cast<std::size_t>(w) * h * 2; i += 2) {
      buf[i] = 128;      // Y
      buf[i + 1] = 128;  // U or V
    }
    buf[0] = static_cast<std::uint8_t>(sequence_ & 0xff);
    return static_cast<std::uint32_t>(w * h * 2);
  }

  std::mutex mutex_;
  v4l2_format fmt_{};
  double rate_ = 30;
  bool streaming_ = false;
  std::vector<std::vector<std::uint8_t>> buffers_;
  std::deque<std::vector<std::uint8_t>> retired_;
  std::vector<bool> queued_flags_;
  std::deque<unsigned> queue_;
  std::uint64_t sequence_ = 0;
};

}  // namespace fake
