#pragma once
// H264Encoder: one libavcodec/libx264 encoder of BGR frames of a fixed size, at a constant
// frame rate: zero-latency tuning (no look-ahead, no B-frames), a key frame every keyint_s
// (no scene-cut key frames in between, so recordings can be cut at predictable places),
// constrained baseline or main profile (what browsers' WebRTC decoders take), SPS/PPS both in
// the stream's extradata (for FLV/MP4 muxers) and before every key frame (so a viewer or a
// segment starting at any key frame decodes). Packets are Annex B.
//
// Lifecycle: construct (nothing opened), open() creates the codec (returns "" or why not),
// encode() per frame, close() frees it (safe twice; the destructor calls it). One thread.

#include <cstdint>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

struct AVCodecContext;
struct AVFrame;
struct AVPacket;

namespace roomcast::output {

// One encoded access unit. pts and dts count frames of the stream's rate (time base 1/fps).
struct EncodedPacket {
  std::string data;  // Annex B NAL units
  std::int64_t pts = 0;
  std::int64_t dts = 0;
  bool key = false;
  // Capture time (editor wall time, us) of the programme frame this packet shows, 0 when it
  // repeats an earlier frame; for the capture -> packet-out latency.
  std::int64_t capture_time_us = 0;
};

// What a muxer needs to know about the stream.
struct StreamInfo {
  int width = 0;
  int height = 0;
  int fps_num = 30;  // frame rate fps_num / fps_den; the time base is its inverse
  int fps_den = 1;
  int bitrate_bps = 0;
  std::string extradata;  // SPS and PPS, Annex B
};

class H264Encoder {
 public:
  struct Params {
    int width = 640;
    int height = 480;
    double fps = 30.0;
    int bitrate_kbps = 1000;
    double keyint_s = 1.0;
    std::string preset = "superfast";
    std::string profile = "main";  // or "baseline" (x264's is constrained baseline)
  };

  H264Encoder() = default;
  ~H264Encoder();
  H264Encoder(const H264Encoder&) = delete;
  H264Encoder& operator=(const H264Encoder&) = delete;

  std::string open(const Params& params);
  void close();
  bool isOpen() const { return ctx_ != nullptr; }

  // Encodes `bgr` (CV_8UC3 of the opened size) as frame `pts`, a key frame when `force_key`;
  // appends what the encoder gives back (with zero latency: this frame's packet). Returns ""
  // or the encoder's error.
  std::string encode(const cv::Mat& bgr, std::int64_t pts, bool force_key,
                     std::vector<EncodedPacket>& out);

  const StreamInfo& info() const { return info_; }
  const Params& params() const { return params_; }

 private:
  std::string receive(std::vector<EncodedPacket>& out);

  Params params_;
  StreamInfo info_;
  AVCodecContext* ctx_ = nullptr;
  AVFrame* frame_ = nullptr;
  AVPacket* packet_ = nullptr;
  cv::Mat i420_;
};

// The libav* error text of `err` (a negative AVERROR).
std::string avErrorText(int err);

// Sends libav*'s own log lines (which may quote a URL with its stream key) to spdlog at debug
// level instead of standard error. Idempotent, any thread.
void routeLibavLogToDebug();

}  // namespace roomcast::output
