// roomcast-eval h264: the editor's H.264 encode of the programme (roomcast_output's
// H264Encoder with the room's output.h264 settings) on frames of the synthetic classroom, as
// the encoder thread does it without reframing: the programme's JPEG decoded, converted and
// encoded. Reports the thread CPU time per frame as a share of one core at the programme's
// rate, the encode latency (decode + convert + encode, wall time) p50/p99, the H.264 bytes
// against the MJPEG programme's bytes (the same frames as JPEG at output.jpeg_quality), and the
// PSNR of both against the rendered source frames. The frames are rendered outside the
// measurement; the machine's other load counts in the wall times, not in the CPU time.
#include <time.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>

extern "C" {
#include <libavcodec/avcodec.h>
}

#include "eval_registry.hpp"
#include "roomcast/common/clock.hpp"
#include "roomcast/common/image_codec.hpp"
#include "roomcast/common/room_config.hpp"
#include "roomcast/common/synthetic_scene.hpp"
#include "roomcast/output/h264_encoder.hpp"
#include "roomcast/output/programme_encoder.hpp"

namespace roomcast::eval {
namespace {

struct Options {
  std::string scene = "config/classroom.yaml";
  std::string camera = "cam1";
  double seconds = 10;
  int width = 0, height = 0;  // 0: output.h264's size, else the camera's
  int bitrate_kbps = 0;       // 0: output.h264.bitrate_kbps
  std::string preset;         // "": output.h264.preset
  bool json = false;
};

double threadCpuS() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + ts.tv_nsec * 1e-9;
}

double psnr(const cv::Mat& a, const cv::Mat& b) {
  const double mse = cv::norm(a, b, cv::NORM_L2SQR) / static_cast<double>(a.total() * a.channels());
  return mse <= 1e-10 ? 99.0 : 10.0 * std::log10(255.0 * 255.0 / mse);
}

double pct(std::vector<double> v, double p) {
  if (v.empty()) return -1;
  const auto k = static_cast<std::size_t>(p / 100.0 * static_cast<double>(v.size() - 1) + 0.5);
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return v[k];
}

// libavcodec's H.264 decoder, to measure what a viewer sees.
class Decoder {
 public:
  Decoder() {
    const AVCodec* c = avcodec_find_decoder(AV_CODEC_ID_H264);
    ctx_ = avcodec_alloc_context3(c);
    avcodec_open2(ctx_, c, nullptr);
  }
  ~Decoder() {
    avcodec_free_context(&ctx_);
    av_packet_free(&pkt_);
    av_frame_free(&frame_);
  }
  // The BGR picture of one packet (zero latency: one in, one out), empty if none.
  cv::Mat decode(const std::string& data) {
    pkt_->data = reinterpret_cast<std::uint8_t*>(const_cast<char*>(data.data()));
    pkt_->size = static_cast<int>(data.size());
    if (avcodec_send_packet(ctx_, pkt_) < 0) return {};
    if (avcodec_receive_frame(ctx_, frame_) != 0) return {};
    const int w = frame_->width, h = frame_->height;
    cv::Mat i420(h * 3 / 2, w, CV_8UC1);
    for (int y = 0; y < h; ++y)
      std::copy_n(frame_->data[0] + y * frame_->linesize[0], w, i420.ptr(y));
    std::uint8_t* dst = i420.ptr(h);
    for (int plane = 1; plane <= 2; ++plane)
      for (int y = 0; y < h / 2; ++y, dst += w / 2)
        std::copy_n(frame_->data[plane] + y * frame_->linesize[plane], w / 2, dst);
    cv::Mat bgr;
    cv::cvtColor(i420, bgr, cv::COLOR_YUV2BGR_I420);
    return bgr;
  }

 private:
  AVCodecContext* ctx_ = nullptr;
  AVPacket* pkt_ = av_packet_alloc();
  AVFrame* frame_ = av_frame_alloc();
};

int run(const Options& o) {
  const RoomConfig room = loadRoomConfig(o.scene);
  SyntheticScene scene(room, 1);
  const int cam = scene.cameraIndex(o.camera);
  if (cam < 0) {
    std::cerr << "roomcast-eval h264: no camera " << o.camera << " in " << o.scene << "\n";
    return 2;
  }
  output::H264Encoder::Params p;
  cv::Mat probe;
  scene.render(0, cam, probe);
  p.width = o.width > 0                     ? o.width
            : room.output.h264.width_px > 0 ? room.output.h264.width_px
                                            : probe.cols;
  p.height = o.height > 0                     ? o.height
             : room.output.h264.height_px > 0 ? room.output.h264.height_px
                                              : probe.rows;
  p.fps = room.output.programme_fps;
  p.bitrate_kbps = o.bitrate_kbps > 0 ? o.bitrate_kbps : room.output.h264.bitrate_kbps;
  p.keyint_s = room.output.h264.keyint_s;
  p.preset = o.preset.empty() ? room.output.h264.preset : o.preset;
  p.profile = room.output.h264.profile;
  output::H264Encoder encoder;
  if (std::string err = encoder.open(p); !err.empty()) {
    std::cerr << "roomcast-eval h264: " << err << "\n";
    return 1;
  }
  Decoder decoder;
  const auto frames = static_cast<std::int64_t>(o.seconds * p.fps);
  std::uint64_t h264_bytes = 0, mjpeg_bytes = 0;
  double cpu_s = 0, psnr_h264 = 0, psnr_mjpeg = 0;
  std::vector<double> latency_ms;
  std::vector<output::EncodedPacket> packets;
  for (std::int64_t i = 0; i < frames; ++i) {
    cv::Mat rendered, source;
    scene.render(i % scene.frameCount(), cam, rendered);
    source = output::fitToSize(rendered, cv::Size(p.width, p.height));
    // The MJPEG programme carries this JPEG; the encoder thread starts from it.
    const std::string jpeg = encodeJpeg(source, room.output.jpeg_quality);
    mjpeg_bytes += jpeg.size();
    const double c0 = threadCpuS();
    const std::int64_t t0 = monotonicUs();
    const cv::Mat decoded = decodeJpeg(jpeg);
    packets.clear();
    if (std::string err = encoder.encode(decoded, i, false, packets); !err.empty()) {
      std::cerr << "roomcast-eval h264: " << err << "\n";
      return 1;
    }
    latency_ms.push_back(static_cast<double>(monotonicUs() - t0) * 1e-3);
    cpu_s += threadCpuS() - c0;
    for (const auto& pk : packets) {
      h264_bytes += pk.data.size();
      const cv::Mat shown = decoder.decode(pk.data);
      if (!shown.empty()) psnr_h264 += psnr(shown, source);
    }
    psnr_mjpeg += psnr(decoded, source);
  }
  const double n = static_cast<double>(frames);
  const double core_pct = cpu_s / n * p.fps * 100.0;
  nlohmann::json out = {
      {"size", std::to_string(p.width) + "x" + std::to_string(p.height)},
      {"fps", p.fps},
      {"frames", frames},
      {"preset", p.preset},
      {"bitrate_kbps", p.bitrate_kbps},
      {"cpu_ms_per_frame", cpu_s / n * 1e3},
      {"core_percent", core_pct},
      {"latency_ms_p50", pct(latency_ms, 50)},
      {"latency_ms_p99", pct(latency_ms, 99)},
      {"h264_bytes", h264_bytes},
      {"mjpeg_bytes", mjpeg_bytes},
      {"h264_over_mjpeg", static_cast<double>(h264_bytes) / static_cast<double>(mjpeg_bytes)},
      {"h264_kbit_s", static_cast<double>(h264_bytes) * 8 / o.seconds / 1e3},
      {"mjpeg_kbit_s", static_cast<double>(mjpeg_bytes) * 8 / o.seconds / 1e3},
      {"psnr_h264_db", psnr_h264 / n},
      {"psnr_mjpeg_db", psnr_mjpeg / n}};
  if (o.json) {
    std::cout << out.dump() << "\n";
  } else {
    std::printf(
        "H.264 %s at %.0f fps (%s, %d kbit/s), %lld frames: %.2f ms CPU per frame = %.1f %% of "
        "one core; decode+encode p50 %.2f ms, p99 %.2f ms\n"
        "bytes: H.264 %llu (%.0f kbit/s), MJPEG %llu (%.0f kbit/s), ratio 1/%.1f; PSNR H.264 "
        "%.2f dB, MJPEG %.2f dB\n",
        out["size"].get<std::string>().c_str(), p.fps, p.preset.c_str(), p.bitrate_kbps,
        static_cast<long long>(frames), cpu_s / n * 1e3, core_pct, pct(latency_ms, 50),
        pct(latency_ms, 99), static_cast<unsigned long long>(h264_bytes),
        out["h264_kbit_s"].get<double>(), static_cast<unsigned long long>(mjpeg_bytes),
        out["mjpeg_kbit_s"].get<double>(),
        static_cast<double>(mjpeg_bytes) /
            static_cast<double>(std::max<std::uint64_t>(h264_bytes, 1)),
        psnr_h264 / n, psnr_mjpeg / n);
  }
  return 0;
}

Registrar registrar(
    "h264", "the programme's H.264 encode: CPU share of a core, latency p99, bytes vs MJPEG, PSNR",
    [](CLI::App& app) -> Runner {
      auto o = std::make_shared<Options>();
      app.add_option("--scene", o->scene, "room file of the synthetic classroom")
          ->check(CLI::ExistingFile)
          ->capture_default_str();
      app.add_option("--camera", o->camera, "camera whose frames make the programme")
          ->capture_default_str();
      app.add_option("--seconds", o->seconds, "programme seconds to encode")
          ->check(CLI::Range(0.5, 3600.0))
          ->capture_default_str();
      app.add_option("--width", o->width, "output width (0: output.h264, else the camera's)");
      app.add_option("--height", o->height, "output height");
      app.add_option("--bitrate-kbps", o->bitrate_kbps, "overrides output.h264.bitrate_kbps");
      app.add_option("--preset", o->preset, "overrides output.h264.preset");
      app.add_flag("--json", o->json, "one JSON object");
      return [o] { return run(*o); };
    });

}  // namespace
}  // namespace roomcast::eval
