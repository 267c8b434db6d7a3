#include "roomcast/output/muxer.hpp"

#include <cstring>

extern "C" {
#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
#include <libavutil/mathematics.h>
#include <libavutil/mem.h>
}

#include "roomcast/common/clock.hpp"

namespace roomcast::output {

std::string formatForUrl(const std::string& url) {
  auto starts = [&](const char* p) { return url.rfind(p, 0) == 0; };
  if (starts("rtmp://") || starts("rtmps://")) return "flv";
  if (starts("rtsp://")) return "rtsp";
  if (starts("srt://")) return "mpegts";
  return {};
}

std::string redactUrl(const std::string& url) {
  const auto scheme_end = url.find("://");
  if (scheme_end == std::string::npos) return url;
  const std::string scheme = url.substr(0, scheme_end);
  std::string rest = url.substr(scheme_end + 3);
  std::string query;
  if (const auto q = rest.find('?'); q != std::string::npos) {
    query = rest.substr(q + 1);
    rest.resize(q);
  }
  std::string authority = rest, path;
  if (const auto slash = rest.find('/'); slash != std::string::npos) {
    authority = rest.substr(0, slash);
    path = rest.substr(slash);
  }
  if (const auto at = authority.rfind('@'); at != std::string::npos) {
    const std::string user = authority.substr(0, at);
    const auto colon = user.find(':');
    authority = (colon == std::string::npos ? std::string("***") : user.substr(0, colon) + ":***") +
                authority.substr(at);
  }
  if ((scheme == "rtmp" || scheme == "rtmps") && path.size() > 1) {
    // rtmp://host/app/key: the application is public, what follows it is the stream key.
    const auto second = path.find('/', 1);
    if (second != std::string::npos && second + 1 < path.size())
      path = path.substr(0, second) + "/***";
  }
  std::string out = scheme + "://" + authority + path;
  if (!query.empty()) {
    std::string redacted;
    std::size_t from = 0;
    while (from <= query.size()) {
      const auto amp = query.find('&', from);
      const std::string item =
          query.substr(from, amp == std::string::npos ? std::string::npos : amp - from);
      const auto eq = item.find('=');
      const std::string key = item.substr(0, eq);
      const bool harmless = key == "mode" || key == "latency" || key == "transtype" ||
                            key == "rtsp_transport" || key == "pkt_size";
      if (!redacted.empty()) redacted += '&';
      redacted += eq == std::string::npos || harmless ? item : key + "=***";
      if (amp == std::string::npos) break;
      from = amp + 1;
    }
    out += "?" + redacted;
  }
  return out;
}

Muxer::~Muxer() {
  close(false);
}

int Muxer::interrupt(void* self) {
  auto* m = static_cast<Muxer*>(self);
  if (m->options_.cancel && m->options_.cancel()) return 1;
  const std::int64_t deadline = m->deadline_us_.load();
  return deadline != 0 && monotonicUs() > deadline ? 1 : 0;
}

void Muxer::armDeadline() {
  deadline_us_ = monotonicUs() + static_cast<std::int64_t>(options_.io_timeout_s * 1e6);
}

std::string Muxer::open(const std::string& url, const StreamInfo& stream, const Options& options) {
  close(false);
  routeLibavLogToDebug();
  options_ = options;
  based_ = false;
  last_dts_ = -1;
  enc_tb_num_ = stream.fps_den;
  enc_tb_den_ = stream.fps_num;
  int err = avformat_alloc_output_context2(&ctx_, nullptr, options.format.c_str(), url.c_str());
  if (err < 0 || !ctx_) {
    ctx_ = nullptr;
    return "no muxer '" + options.format + "': " + avErrorText(err);
  }
  ctx_->interrupt_callback.callback = &Muxer::interrupt;
  ctx_->interrupt_callback.opaque = this;
  ctx_->flush_packets = 1;  // every packet leaves at once (latency), not when AVIO's buffer fills
  AVStream* st = avformat_new_stream(ctx_, nullptr);
  packet_ = av_packet_alloc();
  if (!st || !packet_) {
    close(false);
    return "out of memory";
  }
  st->codecpar->codec_type = AVMEDIA_TYPE_VIDEO;
  st->codecpar->codec_id = AV_CODEC_ID_H264;
  st->codecpar->width = stream.width;
  st->codecpar->height = stream.height;
  st->codecpar->format = AV_PIX_FMT_YUV420P;
  st->codecpar->bit_rate = stream.bitrate_bps;
  if (!stream.extradata.empty()) {
    st->codecpar->extradata = static_cast<std::uint8_t*>(
        av_mallocz(stream.extradata.size() + AV_INPUT_BUFFER_PADDING_SIZE));
    std::memcpy(st->codecpar->extradata, stream.extradata.data(), stream.extradata.size());
    st->codecpar->extradata_size = static_cast<int>(stream.extradata.size());
  }
  st->time_base = AVRational{stream.fps_den, stream.fps_num};
  st->avg_frame_rate = AVRational{stream.fps_num, stream.fps_den};
  AVDictionary* opts = nullptr;
  for (const auto& [k, v] : options.options) av_dict_set(&opts, k.c_str(), v.c_str(), 0);
  armDeadline();
  if (!(ctx_->oformat->flags & AVFMT_NOFILE)) {
    err = avio_open2(&ctx_->pb, url.c_str(), AVIO_FLAG_WRITE, &ctx_->interrupt_callback, &opts);
    if (err < 0) {
      av_dict_free(&opts);
      close(false);
      return avErrorText(err);
    }
  }
  err = avformat_write_header(ctx_, &opts);
  av_dict_free(&opts);
  deadline_us_ = 0;
  if (err < 0) {
    close(false);
    return avErrorText(err);
  }
  header_written_ = true;
  return {};
}

std::string Muxer::write(const EncodedPacket& p) {
  if (!ctx_) return "not open";
  if (!based_) {
    base_pts_ = p.dts;
    based_ = true;
  }
  AVStream* st = ctx_->streams[0];
  const AVRational enc_tb{enc_tb_num_, enc_tb_den_};
  packet_->data = reinterpret_cast<std::uint8_t*>(const_cast<char*>(p.data.data()));
  packet_->size = static_cast<int>(p.data.size());
  packet_->pts = av_rescale_q(p.pts - base_pts_, enc_tb, st->time_base);
  packet_->dts = av_rescale_q(p.dts - base_pts_, enc_tb, st->time_base);
  if (packet_->dts <= last_dts_) return {};  // never out of order (a muxer refuses it)
  last_dts_ = packet_->dts;
  packet_->duration = av_rescale_q(1, enc_tb, st->time_base);
  packet_->flags = p.key ? AV_PKT_FLAG_KEY : 0;
  packet_->stream_index = 0;
  armDeadline();
  // av_write_frame: one stream, in order, nothing to interleave; it leaves the packet's
  // (borrowed) data alone.
  const int err = av_write_frame(ctx_, packet_);
  deadline_us_ = 0;
  packet_->data = nullptr;
  packet_->size = 0;
  if (err < 0) return avErrorText(err);
  return {};
}

std::uint64_t Muxer::bytesWritten() const {
  if (!ctx_ || !ctx_->pb) return 0;
  const std::int64_t pos = avio_tell(ctx_->pb);
  return pos > 0 ? static_cast<std::uint64_t>(pos) : 0;
}

std::string Muxer::close(bool trailer) {
  if (!ctx_) {
    if (packet_) av_packet_free(&packet_);
    return {};
  }
  std::string err;
  if (header_written_ && trailer) {
    armDeadline();
    if (int e = av_write_trailer(ctx_); e < 0) err = avErrorText(e);
    deadline_us_ = 0;
  }
  header_written_ = false;
  if (!(ctx_->oformat->flags & AVFMT_NOFILE) && ctx_->pb) avio_closep(&ctx_->pb);
  avformat_free_context(ctx_);
  ctx_ = nullptr;
  if (packet_) av_packet_free(&packet_);
  return err;
}

}  // namespace roomcast::output
