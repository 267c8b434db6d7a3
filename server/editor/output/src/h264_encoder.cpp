#include "roomcast/output/h264_encoder.hpp"

#include <cmath>
#include <cstdio>
#include <cstring>
#include <mutex>

#include <spdlog/spdlog.h>
#include <opencv2/imgproc.hpp>

extern "C" {
#include <libavcodec/avcodec.h>
#include <libavutil/error.h>
#include <libavutil/log.h>
#include <libavutil/opt.h>
#include <libavutil/rational.h>
}

namespace roomcast::output {

std::string avErrorText(int err) {
  char buf[AV_ERROR_MAX_STRING_SIZE] = {};
  av_strerror(err, buf, sizeof buf);
  return buf;
}

namespace {
void libavLog(void* /*avcl*/, int level, const char* fmt, va_list args) {
  if (level > AV_LOG_WARNING) return;
  char line[1024];
  std::vsnprintf(line, sizeof line, fmt, args);
  std::size_t n = std::strlen(line);
  while (n > 0 && (line[n - 1] == '\n' || line[n - 1] == '\r')) line[--n] = '\0';
  if (n > 0) spdlog::debug("libav: {}", line);
}
}  // namespace

void routeLibavLogToDebug() {
  static std::once_flag once;
  std::call_once(once, [] { av_log_set_callback(&libavLog); });
}

H264Encoder::~H264Encoder() {
  close();
}

void H264Encoder::close() {
  if (ctx_) avcodec_free_context(&ctx_);
  if (frame_) av_frame_free(&frame_);
  if (packet_) av_packet_free(&packet_);
}

std::string H264Encoder::open(const Params& params) {
  close();
  routeLibavLogToDebug();
  params_ = params;
  if (params.width < 16 || params.height < 16 || params.width % 2 || params.height % 2)
    return "frame size " + std::to_string(params.width) + "x" + std::to_string(params.height) +
           " is not even and at least 16x16";
  const AVCodec* codec = avcodec_find_encoder_by_name("libx264");
  if (!codec) return "libavcodec has no libx264 encoder (install libavcodec59 built with x264)";
  ctx_ = avcodec_alloc_context3(codec);
  frame_ = av_frame_alloc();
  packet_ = av_packet_alloc();
  if (!ctx_ || !frame_ || !packet_) {
    close();
    return "out of memory";
  }
  const AVRational rate = av_d2q(params.fps, 100000);
  ctx_->width = params.width;
  ctx_->height = params.height;
  ctx_->pix_fmt = AV_PIX_FMT_YUV420P;
  ctx_->time_base = av_inv_q(rate);
  ctx_->framerate = rate;
  ctx_->bit_rate = static_cast<std::int64_t>(params.bitrate_kbps) * 1000;
  ctx_->rc_max_rate = ctx_->bit_rate;
  ctx_->rc_buffer_size = static_cast<int>(ctx_->bit_rate);  // one second of VBV buffer
  ctx_->gop_size = std::max(1, static_cast<int>(std::lround(params.keyint_s * params.fps)));
  ctx_->keyint_min = ctx_->gop_size;
  ctx_->max_b_frames = 0;
  ctx_->flags |= AV_CODEC_FLAG_GLOBAL_HEADER;
  ctx_->thread_count = 1;  // sliced threads buy nothing at these sizes on a busy 2-core host
  av_opt_set(ctx_->priv_data, "preset", params.preset.c_str(), 0);
  av_opt_set(ctx_->priv_data, "tune", "zerolatency", 0);
  av_opt_set(ctx_->priv_data, "profile", params.profile.c_str(), 0);
  // With a global header libavcodec turns x264's repeated headers off; every key frame keeps
  // its SPS/PPS anyway (x264-params is applied last), and no scene cut adds key frames.
  av_opt_set(ctx_->priv_data, "x264-params", "repeat-headers=1:scenecut=0", 0);
  if (int err = avcodec_open2(ctx_, codec, nullptr); err < 0) {
    close();
    return "cannot open libx264 (" + params.preset + ", " + params.profile +
           "): " + avErrorText(err);
  }
  frame_->format = AV_PIX_FMT_YUV420P;
  frame_->width = params.width;
  frame_->height = params.height;
  if (int err = av_frame_get_buffer(frame_, 0); err < 0) {
    close();
    return "cannot allocate a frame: " + avErrorText(err);
  }
  info_ = StreamInfo{};
  info_.width = params.width;
  info_.height = params.height;
  info_.fps_num = rate.num;
  info_.fps_den = rate.den;
  info_.bitrate_bps = static_cast<int>(ctx_->bit_rate);
  if (ctx_->extradata && ctx_->extradata_size > 0)
    info_.extradata.assign(reinterpret_cast<const char*>(ctx_->extradata),
                           static_cast<std::size_t>(ctx_->extradata_size));
  return {};
}

std::string H264Encoder::encode(const cv::Mat& bgr, std::int64_t pts, bool force_key,
                                std::vector<EncodedPacket>& out) {
  if (!ctx_) return "encoder not open";
  if (bgr.type() != CV_8UC3 || bgr.cols != params_.width || bgr.rows != params_.height)
    return "frame is not " + std::to_string(params_.width) + "x" + std::to_string(params_.height) +
           " BGR";
  if (int err = av_frame_make_writable(frame_); err < 0) return avErrorText(err);
  cv::cvtColor(bgr, i420_, cv::COLOR_BGR2YUV_I420);
  const int w = params_.width, h = params_.height;
  const std::uint8_t* src = i420_.ptr<std::uint8_t>();
  for (int y = 0; y < h; ++y)
    std::memcpy(frame_->data[0] + y * frame_->linesize[0], src + y * w, w);
  src += static_cast<std::size_t>(w) * h;
  for (int plane = 1; plane <= 2; ++plane) {
    for (int y = 0; y < h / 2; ++y)
      std::memcpy(frame_->data[plane] + y * frame_->linesize[plane], src + y * (w / 2), w / 2);
    src += static_cast<std::size_t>(w / 2) * (h / 2);
  }
  frame_->pts = pts;
  frame_->pict_type = force_key ? AV_PICTURE_TYPE_I : AV_PICTURE_TYPE_NONE;
  frame_->key_frame = force_key ? 1 : 0;
  if (int err = avcodec_send_frame(ctx_, frame_); err < 0) return avErrorText(err);
  return receive(out);
}

std::string H264Encoder::receive(std::vector<EncodedPacket>& out) {
  for (;;) {
    const int err = avcodec_receive_packet(ctx_, packet_);
    if (err == AVERROR(EAGAIN) || err == AVERROR_EOF) return {};
    if (err < 0) return avErrorText(err);
    EncodedPacket p;
    p.data.assign(reinterpret_cast<const char*>(packet_->data),
                  static_cast<std::size_t>(packet_->size));
    p.pts = packet_->pts;
    p.dts = packet_->dts;
    p.key = (packet_->flags & AV_PKT_FLAG_KEY) != 0;
    out.push_back(std::move(p));
    av_packet_unref(packet_);
  }
}

}  // namespace roomcast::output
