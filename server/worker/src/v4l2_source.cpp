#include "roomcast/worker/v4l2_source.hpp"

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <ostream>
#include <thread>

#include <spdlog/spdlog.h>

#include "roomcast/common/clock.hpp"

namespace roomcast::worker {

namespace {

std::string errnoText(int err) {
  return std::strerror(err < 0 ? -err : err);
}

std::string describeFormats(const std::vector<V4l2Device::FormatDesc>& formats) {
  std::string s;
  for (const auto& f : formats) {
    if (!s.empty()) s += ", ";
    s += fourccName(f.fourcc);
  }
  return s.empty() ? "none" : s;
}

}  // namespace

std::optional<V4l2Source::Params> V4l2Source::parseParams(SourceUri& uri, std::string& error) {
  Params p;
  p.path = uri.path();
  p.width_px = uri.getInt("width", p.width_px, 16, 8192);
  p.height_px = uri.getInt("height", p.height_px, 16, 8192);
  p.fps = uri.getDouble("fps", p.fps, 0.5, 500);
  p.format = uri.getString("format", p.format);
  if (p.format != "auto" && p.format != "mjpeg" && p.format != "yuyv") {
    error = "source '" + uri.text() + "': format=" + p.format + " (expected mjpeg, yuyv or auto)";
    return std::nullopt;
  }
  p.buffers = uri.getInt("buffers", p.buffers, 2, 32);
  p.lock_colour = uri.getBool("lock", p.lock_colour);
  p.settle_frames = uri.getInt("settle_frames", p.settle_frames, 0, 100000);
  if (uri.has("pan")) p.pan = uri.getInt("pan", 0, -648000, 648000);
  if (uri.has("tilt")) p.tilt = uri.getInt("tilt", 0, -648000, 648000);
  p.no_data_ms = uri.getInt("no_data_ms", p.no_data_ms, 100, 600000);
  error = uri.finish();
  if (!error.empty()) return std::nullopt;
  return p;
}

V4l2Source::V4l2Source(Params params, V4l2Io& io) : params_(std::move(params)), io_(io) {
  info_.uri = "v4l2:" + params_.path;
}

V4l2Source::~V4l2Source() {
  close();
}

int V4l2Source::fail(int err, const std::string& reason) {
  reason_ = reason;
  state_ = SourceState::Offline;
  if (device_) device_->close();
  device_.reset();
  return err;
}

void V4l2Source::goOffline(const std::string& reason) {
  fail(-EIO, reason);
}

int V4l2Source::open() {
  close();
  device_ = std::make_unique<V4l2Device>(params_.path, io_);
  int ret = device_->open();
  if (ret == -ENOENT) return fail(ret, "no device: " + params_.path);
  if (ret == -ENOTTY) return fail(ret, params_.path + " is not a V4L2 device");
  if (ret == -ENODEV) return fail(ret, params_.path + " cannot capture video with streaming I/O");
  if (ret < 0) return fail(ret, "cannot open " + params_.path + ": " + errnoText(ret));

  const auto formats = device_->enumerateFormats();
  auto offers = [&](std::uint32_t fourcc) {
    return std::any_of(formats.begin(), formats.end(),
                       [&](const auto& f) { return f.fourcc == fourcc; });
  };
  std::uint32_t fourcc = 0;
  if (params_.format == "mjpeg" || (params_.format == "auto" && offers(V4L2_PIX_FMT_MJPEG))) {
    fourcc = V4L2_PIX_FMT_MJPEG;
  } else if (params_.format == "yuyv" || (params_.format == "auto" && offers(V4L2_PIX_FMT_YUYV))) {
    fourcc = V4L2_PIX_FMT_YUYV;
  } else {
    return fail(-EINVAL, params_.path + " offers neither MJPEG nor YUYV (it offers " +
                             describeFormats(formats) + ")");
  }
  if (!offers(fourcc)) {
    return fail(-EINVAL, params_.path + " does not offer " + fourccName(fourcc) + " (it offers " +
                             describeFormats(formats) + ")");
  }

  V4l2Device::Format fmt{fourcc, params_.width_px, params_.height_px, 0, 0};
  ret = device_->setFormat(fmt);
  if (ret < 0)
    return fail(ret, "cannot set format " + fourccName(fourcc) + " on " + params_.path + ": " +
                         errnoText(ret));
  // Drivers adjust S_FMT to what they can do; a substituted pixel format we cannot read is fatal.
  if (fmt.fourcc != fourcc) {
    return fail(-EINVAL, params_.path + " substituted " + fourccName(fmt.fourcc) + " for " +
                             fourccName(fourcc));
  }
  if (fmt.width <= 0 || fmt.height <= 0)
    return fail(-EINVAL, params_.path + " reported an empty frame size");
  if (fourcc == V4L2_PIX_FMT_YUYV && fmt.bytes_per_line != 0 &&
      fmt.bytes_per_line != static_cast<std::uint32_t>(fmt.width) * 2) {
    return fail(-EINVAL, params_.path + " pads YUYV lines (" + std::to_string(fmt.bytes_per_line) +
                             " bytes per line)");
  }
  double fps = params_.fps;
  ret = device_->setFrameRate(fps);
  if (ret < 0 && ret != -ENOTSUP)
    return fail(ret, "cannot set frame rate on " + params_.path + ": " + errnoText(ret));

  info_.width_px = fmt.width;
  info_.height_px = fmt.height;
  info_.fps = fps > 0 ? fps : params_.fps;
  info_.live = true;
  info_.jpeg_passthrough = fourcc == V4L2_PIX_FMT_MJPEG;
  pixel_format_ = fourcc == V4L2_PIX_FMT_MJPEG ? PixelFormat::Mjpeg : PixelFormat::Yuyv;

  const auto pan = device_->queryControl(V4L2_CID_PAN_ABSOLUTE);
  const auto tilt = device_->queryControl(V4L2_CID_TILT_ABSOLUTE);
  info_.has_pan_tilt = pan && tilt;
  if (info_.has_pan_tilt && (params_.pan || params_.tilt)) {
    setPanTilt(params_.pan.value_or(pan->default_value),
               params_.tilt.value_or(tilt->default_value));
  }

  const int buffers = device_->allocateBuffers(static_cast<unsigned>(params_.buffers));
  if (buffers < 0)
    return fail(buffers, "cannot allocate buffers on " + params_.path + ": " + errnoText(buffers));
  for (unsigned i = 0; i < static_cast<unsigned>(buffers); ++i) {
    const int q = device_->queueBuffer(i);
    if (q < 0) return fail(q, "cannot queue buffer on " + params_.path + ": " + errnoText(q));
  }
  ret = device_->streamOn();
  if (ret < 0)
    return fail(ret, "failed to start streaming on " + params_.path + ": " + errnoText(ret));

  spdlog::info("Opened {} ({}, {}): {} {}x{} at {:.1f} fps, {} buffers{}", params_.path,
               device_->capability().card, device_->capability().driver, fourccName(fourcc),
               fmt.width, fmt.height, info_.fps, buffers, info_.has_pan_tilt ? ", pan/tilt" : "");
  frames_ = 0;
  exposure_locked_ = white_balance_locked_ = false;
  lock_pending_ = params_.lock_colour;
  last_frame_mono_us_ = monotonicUs();
  reason_.clear();
  state_ = SourceState::Online;
  return 0;
}

void V4l2Source::close() {
  if (device_) device_->close();
  device_.reset();
  if (state_ == SourceState::Online) state_ = SourceState::Closed;
}

int V4l2Source::setPanTilt(int pan, int tilt) {
  if (!device_ || !device_->isOpen()) return -ENODEV;
  const auto pc = device_->queryControl(V4L2_CID_PAN_ABSOLUTE);
  const auto tc = device_->queryControl(V4L2_CID_TILT_ABSOLUTE);
  if (!pc || !tc) return -ENOTSUP;
  int ret = device_->setControl(pc->id, std::clamp(pan, pc->minimum, pc->maximum));
  if (ret < 0) return ret;
  return device_->setControl(tc->id, std::clamp(tilt, tc->minimum, tc->maximum));
}

void V4l2Source::lockColour() {
  lock_pending_ = false;
  // Read the value the automatic loop settled on before switching it off, then write it
  // back: some UVC cameras jump to a stale manual value when auto is turned off.
  if (device_->queryControl(V4L2_CID_EXPOSURE_AUTO)) {
    std::int32_t exposure = 0;
    const bool have_abs = device_->queryControl(V4L2_CID_EXPOSURE_ABSOLUTE) &&
                          device_->getControl(V4L2_CID_EXPOSURE_ABSOLUTE, exposure) == 0;
    if (device_->setControl(V4L2_CID_EXPOSURE_AUTO, V4L2_EXPOSURE_MANUAL) == 0) {
      if (have_abs) device_->setControl(V4L2_CID_EXPOSURE_ABSOLUTE, exposure);
      exposure_locked_ = true;
    }
  }
  if (device_->queryControl(V4L2_CID_AUTO_WHITE_BALANCE)) {
    std::int32_t temperature = 0;
    const bool have_temp =
        device_->queryControl(V4L2_CID_WHITE_BALANCE_TEMPERATURE) &&
        device_->getControl(V4L2_CID_WHITE_BALANCE_TEMPERATURE, temperature) == 0;
    if (device_->setControl(V4L2_CID_AUTO_WHITE_BALANCE, 0) == 0) {
      if (have_temp) device_->setControl(V4L2_CID_WHITE_BALANCE_TEMPERATURE, temperature);
      white_balance_locked_ = true;
    }
  }
  spdlog::info("Locked colour controls of {}: exposure {}, white balance {}", params_.path,
               exposure_locked_ ? "manual" : "not available",
               white_balance_locked_ ? "fixed" : "not available");
}

std::shared_ptr<Frame> V4l2Source::grab(std::chrono::milliseconds timeout) {
  if (state_ != SourceState::Online || !device_) return nullptr;
  int ret = device_->queueReturned();
  if (ret == -ENODEV) {
    goOffline("no device: " + params_.path + " was unplugged");
    return nullptr;
  }
  const std::int64_t now_us = monotonicUs();
  if (device_->queuedCount() == 0) {
    // Every buffer is lent to a consumer: poll() on a queue without buffers returns POLLERR
    // at once, so wait for one to come back instead.
    std::this_thread::sleep_for(std::min(timeout, std::chrono::milliseconds(2)));
    return nullptr;
  }
  ret = device_->waitReadable(static_cast<int>(timeout.count()));
  if (ret == 0) {
    if (now_us - last_frame_mono_us_ > static_cast<std::int64_t>(params_.no_data_ms) * 1000) {
      goOffline("no data: no frame from " + params_.path + " for " +
                std::to_string(params_.no_data_ms) + " ms");
    }
    return nullptr;
  }
  if (ret < 0) {
    goOffline(ret == -ENODEV ? "no device: " + params_.path + " was unplugged"
                             : "poll failed on " + params_.path + ": " + errnoText(ret));
    return nullptr;
  }
  V4l2Device::Dequeued dq;
  ret = device_->dequeueBuffer(dq);
  if (ret == -EAGAIN) return nullptr;
  if (ret < 0) {
    goOffline(ret == -ENODEV
                  ? "no device: " + params_.path + " was unplugged"
                  : "failed to dequeue a buffer from " + params_.path + ": " + errnoText(ret));
    return nullptr;
  }
  auto pool = device_->pool();
  const auto bytes = pool->data(dq.index, dq.bytes_used);
  const bool jpeg_ok = pixel_format_ != PixelFormat::Mjpeg ||
                       (bytes.size() >= 4 && bytes[0] == 0xff && bytes[1] == 0xd8);
  const bool yuyv_ok =
      pixel_format_ != PixelFormat::Yuyv ||
      bytes.size() >= static_cast<std::size_t>(info_.width_px) * info_.height_px * 2;
  if (dq.error || bytes.empty() || !jpeg_ok || !yuyv_ok) {
    // A damaged frame (bus error, short USB transfer): give the buffer straight back.
    ++corrupt_frames_;
    device_->queueBuffer(dq.index);
    return nullptr;
  }
  pool->markLent();
  const unsigned index = dq.index;
  auto frame = std::make_shared<Frame>(pixel_format_, info_.width_px, info_.height_px, bytes,
                                       [pool, index] { pool->giveBack(index); });
  const std::int64_t mono = monotonicUs();
  const std::int64_t wall = wallTimeUs();
  // The driver's stamp is the true capture moment (start of exposure / end of transfer).
  const std::int64_t stamp =
      (dq.timestamp_us > 0 && dq.timestamp_us <= mono) ? dq.timestamp_us : mono;
  frame->capture_mono_us = stamp;
  frame->capture_wall_us = wall - (mono - stamp);
  last_frame_mono_us_ = mono;
  ++frames_;
  if (lock_pending_ && frames_ >= static_cast<std::uint64_t>(params_.settle_frames)) lockColour();
  return frame;
}

int listV4l2Devices(const std::vector<std::string>& paths, std::ostream& out, V4l2Io& io) {
  int found = 0;
  for (const auto& path : paths) {
    V4l2Device dev(path, io);
    const int ret = dev.open();
    if (ret < 0) {
      out << path << ": "
          << (ret == -ENODEV ? "not a video capture node (metadata or output)" : errnoText(ret))
          << "\n";
      continue;
    }
    ++found;
    const auto& cap = dev.capability();
    out << path << ": " << cap.card << " (driver " << cap.driver << ", " << cap.bus_info << ")\n";
    for (const auto& f : dev.enumerateFormats()) {
      out << "  " << fourccName(f.fourcc) << " (" << f.description << ")"
          << ((f.fourcc == V4L2_PIX_FMT_MJPEG || f.fourcc == V4L2_PIX_FMT_YUYV)
                  ? ""
                  : " [not used by roomcast]")
          << "\n";
      for (const auto& s : f.sizes) {
        out << "    " << s.width << "x" << s.height;
        if (!s.fps.empty()) {
          out << " @";
          for (double r : s.fps) out << " " << r;
          out << " fps";
        }
        out << "\n";
      }
    }
    const std::pair<std::uint32_t, const char*> controls[] = {
        {V4L2_CID_EXPOSURE_AUTO, "exposure auto"},
        {V4L2_CID_EXPOSURE_ABSOLUTE, "exposure absolute"},
        {V4L2_CID_AUTO_WHITE_BALANCE, "white balance auto"},
        {V4L2_CID_WHITE_BALANCE_TEMPERATURE, "white balance temperature"},
        {V4L2_CID_PAN_ABSOLUTE, "pan absolute"},
        {V4L2_CID_TILT_ABSOLUTE, "tilt absolute"}};
    std::string have;
    for (const auto& [id, name] : controls) {
      if (auto c = dev.queryControl(id)) {
        have += std::string(have.empty() ? "" : ", ") + name + " [" + std::to_string(c->minimum) +
                ".." + std::to_string(c->maximum) + "]";
      }
    }
    out << "  controls: " << (have.empty() ? "none of exposure/white balance/pan/tilt" : have)
        << "\n";
  }
  return found;
}

}  // namespace roomcast::worker
