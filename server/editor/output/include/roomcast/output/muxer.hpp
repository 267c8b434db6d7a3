#pragma once
// Muxer: one libavformat output of the H.264 programme: a streaming server's URL (FLV over
// RTMP, RTSP, MPEG-TS over SRT) or a file (fragmented MP4). Packets keep the encoder's frame
// numbering; the muxer rebases them so that each output starts at 0.
//
// Every blocking call (connect, write, trailer) is bounded: the interrupt callback gives up
// once `io_timeout_s` passed without the call returning, or when `cancel` says so (a stop).
// Lifecycle: construct, open() (returns "" or why not), write() per packet, close() (safe
// twice; the destructor calls it, without waiting for a trailer). One thread.

#include <atomic>
#include <cstdint>
#include <functional>
#include <string>

#include "roomcast/output/h264_encoder.hpp"

struct AVFormatContext;
struct AVPacket;

namespace roomcast::output {

// "flv" for rtmp(s)://, "rtsp" for rtsp://, "mpegts" for srt://, "" for anything else.
std::string formatForUrl(const std::string& url);

// The URL with what may be secret replaced by "***": a password (user:***@), an RTMP stream
// key (every path component after the application's: rtmp://host/live/***), the value of every
// query parameter but a few harmless ones (mode, latency, transport). For logs and /api/state.
std::string redactUrl(const std::string& url);

class Muxer {
 public:
  struct Options {
    std::string format;  // libavformat muxer name ("flv", "rtsp", "mpegts", "mp4")
    double io_timeout_s = 5.0;
    // Extra muxer/protocol options ("movflags" for MP4, "rtsp_transport" for RTSP).
    std::vector<std::pair<std::string, std::string>> options;
    std::function<bool()> cancel;  // true: abandon a blocking call now
  };

  Muxer() = default;
  ~Muxer();
  Muxer(const Muxer&) = delete;
  Muxer& operator=(const Muxer&) = delete;

  std::string open(const std::string& url, const StreamInfo& stream, const Options& options);
  // Writes one packet; the first one written sets the base (pts 0 of this output).
  std::string write(const EncodedPacket& packet);
  // Writes the trailer (bounded by io_timeout_s) when `trailer`, then frees everything.
  std::string close(bool trailer = true);
  bool isOpen() const { return ctx_ != nullptr; }
  std::uint64_t bytesWritten() const;  // what went to the output so far (AVIO position)

 private:
  static int interrupt(void* self);
  void armDeadline();

  Options options_;
  AVFormatContext* ctx_ = nullptr;
  AVPacket* packet_ = nullptr;
  bool header_written_ = false;
  bool based_ = false;
  std::int64_t base_pts_ = 0, last_dts_ = -1;
  int enc_tb_num_ = 1, enc_tb_den_ = 30;
  std::atomic<std::int64_t> deadline_us_{0};
};

}  // namespace roomcast::output
