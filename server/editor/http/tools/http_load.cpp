// roomcast-http-load: measures what concurrent MJPEG viewers add to the publish -> served
// path of the HTTP output. In one process: a FrameHub and an HttpServer on a free loopback
// port, a publisher at the programme rate (a real JPEG frame), one probe viewer, and
// --viewers more viewers (optionally reading slowly). Each viewer parses the multipart
// stream and records, per part, monotonic now minus the part's X-Timestamp (the publisher
// stamps frames with the monotonic clock here). Phase 1: the probe alone; phase 2: the
// probe plus the viewers. Prints latency percentiles of both and the difference.
// The viewers' clients run in this process on their own thread, so on a small machine they
// compete with the server for CPU: the figure is an upper bound for remote viewers.
#include <sys/resource.h>
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <mutex>
#include <random>
#include <thread>
#include <utility>

#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>
#include <boost/asio.hpp>
#include <opencv2/imgproc.hpp>

#include "roomcast/common/clock.hpp"
#include "roomcast/common/image_codec.hpp"
#include "roomcast/common/log.hpp"
#include "roomcast/http/http_server.hpp"

using namespace roomcast;
using namespace roomcast::http;
namespace net = boost::asio;
using tcp = net::ip::tcp;

namespace {

// One MJPEG viewer over a real socket; records latency (ms) of each complete part.
class Viewer : public std::enable_shared_from_this<Viewer> {
 public:
  Viewer(net::io_context& io, int port, double slow_kbps)
      : socket_(io), timer_(io), port_(port), slow_kbps_(slow_kbps) {}

  void start() {
    socket_.async_connect(
        tcp::endpoint(net::ip::make_address("127.0.0.1"), static_cast<unsigned short>(port_)),
        [self = shared_from_this()](boost::system::error_code ec) {
          if (ec) return self->fail("connect", ec);
          self->sendRequest();
        });
  }
  void stop() {
    boost::system::error_code ec;
    socket_.close(ec);
    timer_.cancel();
  }
  void setRecording(bool on) { recording_ = on; }
  std::vector<double> takeSamples() {
    std::lock_guard lock(mutex_);
    return std::exchange(samples_, {});
  }
  bool failed() const { return failed_; }

 private:
  void fail(const char* what, boost::system::error_code ec) {
    if (ec == net::error::operation_aborted) return;
    failed_ = true;
    spdlog::warn("Viewer {} failed: {}", what, ec.message());
  }
  void sendRequest() {
    request_ = "GET /stream.mjpg HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n";
    net::async_write(socket_, net::buffer(request_),
                     [self = shared_from_this()](boost::system::error_code ec, std::size_t) {
                       if (ec) return self->fail("request", ec);
                       self->readHead(true);
                     });
  }
  void readHead(bool response) {
    net::async_read_until(
        socket_, buffer_, "\r\n\r\n",
        [self = shared_from_this(), response](boost::system::error_code ec, std::size_t n) {
          if (ec) return self->fail("head", ec);
          std::string head(static_cast<const char*>(self->buffer_.data().data()), n);
          self->buffer_.consume(n);
          if (response) {
            if (head.rfind("HTTP/1.1 200", 0) != 0) {
              self->failed_ = true;
              spdlog::warn("Viewer got {}", head.substr(0, head.find('\r')));
              return;
            }
            return self->readHead(false);
          }
          const auto cl = head.find("Content-Length: ");
          const auto ts = head.find("X-Timestamp: ");
          if (cl == std::string::npos || ts == std::string::npos) {
            self->failed_ = true;
            spdlog::warn("Viewer: part without Content-Length/X-Timestamp");
            return;
          }
          const std::size_t length = std::stoul(head.substr(cl + 16));
          const std::string stamp = head.substr(ts + 13, head.find('\r', ts) - ts - 13);
          const auto dot = stamp.find('.');
          const std::int64_t stamp_us =
              std::stoll(stamp.substr(0, dot)) * 1000000 + std::stoll(stamp.substr(dot + 1));
          self->readBody(length + 2, stamp_us);
        });
  }
  void readBody(std::size_t bytes, std::int64_t stamp_us) {
    const std::size_t have = buffer_.size();
    const std::size_t need = bytes > have ? bytes - have : 0;
    net::async_read(
        socket_, buffer_, net::transfer_exactly(need),
        [self = shared_from_this(), bytes, stamp_us](boost::system::error_code ec, std::size_t) {
          if (ec) return self->fail("body", ec);
          const double latency_ms = static_cast<double>(monotonicUs() - stamp_us) / 1000.0;
          self->buffer_.consume(bytes);
          if (self->recording_) {
            std::lock_guard lock(self->mutex_);
            self->samples_.push_back(latency_ms);
          }
          if (self->slow_kbps_ > 0) {
            // A slow link: wait as long as these bytes take at slow_kbps.
            self->timer_.expires_after(std::chrono::microseconds(
                static_cast<std::int64_t>(bytes * 8.0 / self->slow_kbps_ * 1000.0)));
            self->timer_.async_wait([self](boost::system::error_code tec) {
              if (!tec) self->readHead(false);
            });
          } else {
            self->readHead(false);
          }
        });
  }

  tcp::socket socket_;
  net::steady_timer timer_;
  int port_;
  double slow_kbps_;
  std::string request_;
  net::streambuf buffer_;
  std::atomic<bool> recording_{false};
  std::atomic<bool> failed_{false};
  std::mutex mutex_;
  std::vector<double> samples_;
};

struct Summary {
  std::size_t n = 0;
  double p50 = 0, p95 = 0, p99 = 0, max = 0;
};

Summary summarise(std::vector<double> v) {
  Summary s;
  s.n = v.size();
  if (v.empty()) return s;
  std::sort(v.begin(), v.end());
  auto at = [&](double q) {
    return v[std::min(v.size() - 1, static_cast<std::size_t>(q * static_cast<double>(v.size())))];
  };
  s.p50 = at(0.50);
  s.p95 = at(0.95);
  s.p99 = at(0.99);
  s.max = v.back();
  return s;
}

double cpuSeconds() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return static_cast<double>(usage.ru_utime.tv_sec + usage.ru_stime.tv_sec) +
         static_cast<double>(usage.ru_utime.tv_usec + usage.ru_stime.tv_usec) * 1e-6;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"roomcast-http-load: latency that concurrent MJPEG viewers add (publish -> served)"};
  int viewers = 50;
  double fps = 30;
  double duration_s = 5;
  int width = 640, height = 480;
  double slow_kbps = 0;
  int threads = 1;
  int rounds = 3;
  bool json = false;
  std::string log_level = "warn";
  app.add_option("--viewers", viewers, "viewers besides the probe in phase 2")
      ->check(CLI::Range(0, 1000));
  app.add_option("--fps", fps, "publish rate")->check(CLI::Range(1.0, 240.0));
  app.add_option("--duration-s", duration_s, "measured time per phase and round")
      ->check(CLI::Range(1.0, 600.0));
  app.add_option("--width", width, "frame width (px)")->check(CLI::Range(16, 4096));
  app.add_option("--height", height, "frame height (px)")->check(CLI::Range(16, 4096));
  app.add_option("--slow-kbps", slow_kbps,
                 "the extra viewers read at this rate (0: as fast as they can)");
  app.add_option("--rounds", rounds, "alternations of the two phases")->check(CLI::Range(1, 100));
  app.add_option("--threads", threads, "HTTP server threads")->check(CLI::Range(1, 16));
  app.add_flag("--json", json, "one JSON object instead of text");
  app.add_option("--log-level", log_level, "trace .. off");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return e.get_exit_code() == 0 ? code : 2;
  }
  initLogging("http-load", log_level);

  // A camera-like frame: gradient, shapes and sensor noise (noise sets a realistic size).
  cv::Mat image(height, width, CV_8UC3);
  cv::randn(image, cv::Scalar(110, 120, 130), cv::Scalar(6, 6, 6));
  cv::circle(image, {width / 2, height / 3}, height / 8, cv::Scalar(120, 160, 215), -1);
  cv::rectangle(image, {width / 8, height / 8}, {width * 7 / 8, height / 2}, cv::Scalar(40, 70, 45),
                3);
  const auto jpeg = std::make_shared<const std::string>(encodeJpeg(image, 80));

  FrameHub hub;
  HttpServer::Options options;
  options.port = 0;
  options.threads = threads;
  options.max_viewers = viewers + 8;
  HttpServer server(options, hub, {});
  if (auto ec = server.start()) {
    spdlog::error("Cannot listen on 127.0.0.1: {}", ec.message());
    return 1;
  }

  std::atomic<bool> publishing{true};
  std::thread publisher([&] {
    const auto period = std::chrono::microseconds(static_cast<std::int64_t>(1e6 / fps));
    auto next = std::chrono::steady_clock::now();
    while (publishing) {
      hub.publish(kProgrammeStream, jpeg, monotonicUs());
      next += period;
      std::this_thread::sleep_until(next);
    }
  });

  net::io_context io;
  auto guard = net::make_work_guard(io);
  std::thread client_thread([&] { io.run(); });

  auto waitViewers = [&](int n) {
    for (int i = 0; i < 500 && hub.consumers(kProgrammeStream) < n; ++i) {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    return hub.consumers(kProgrammeStream) >= n;
  };
  auto probe = std::make_shared<Viewer>(io, server.port(), 0);
  probe->start();
  if (!waitViewers(1)) {
    spdlog::error("The probe viewer did not connect");
    return 1;
  }

  // Phases alternate (alone, with the crowd) for --rounds rounds, so that background load
  // on a shared machine weighs on both alike; samples are pooled per phase.
  std::vector<std::shared_ptr<Viewer>> crowd;
  std::vector<double> alone_samples, probe_loaded_samples, all_loaded_samples;
  double alone_cpu = 0, loaded_cpu = 0;
  int failed = 0;
  auto record = [&](bool with_crowd) {
    std::this_thread::sleep_for(std::chrono::seconds(1));  // settle
    for (auto& v : crowd) v->takeSamples();
    probe->takeSamples();
    for (auto& v : crowd) v->setRecording(true);
    probe->setRecording(true);
    const double cpu0 = cpuSeconds();
    std::this_thread::sleep_for(std::chrono::duration<double>(duration_s));
    const double cpu = cpuSeconds() - cpu0;
    probe->setRecording(false);
    for (auto& v : crowd) v->setRecording(false);
    auto p = probe->takeSamples();
    if (!with_crowd) {
      alone_samples.insert(alone_samples.end(), p.begin(), p.end());
      alone_cpu += cpu;
      return;
    }
    loaded_cpu += cpu;
    probe_loaded_samples.insert(probe_loaded_samples.end(), p.begin(), p.end());
    all_loaded_samples.insert(all_loaded_samples.end(), p.begin(), p.end());
    for (auto& v : crowd) {
      auto s = v->takeSamples();
      all_loaded_samples.insert(all_loaded_samples.end(), s.begin(), s.end());
    }
  };
  for (int round = 0; round < rounds; ++round) {
    record(false);
    for (int i = 0; i < viewers; ++i) {
      crowd.push_back(std::make_shared<Viewer>(io, server.port(), slow_kbps));
      crowd.back()->start();
    }
    if (!waitViewers(1 + viewers)) {
      spdlog::error("Only {} of {} viewers connected", hub.consumers(kProgrammeStream),
                    1 + viewers);
      return 1;
    }
    record(true);
    for (auto& v : crowd) failed += v->failed() ? 1 : 0;
    net::post(io, [c = crowd] {
      for (auto& v : c) v->stop();
    });
    crowd.clear();
    for (int i = 0; i < 500 && hub.consumers(kProgrammeStream) > 1; ++i) {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
  }
  struct Phase {
    Summary probe, all;
    double cpu_percent = 0;
    std::size_t expected = 0;
  };
  Phase alone, loaded;
  alone.probe = summarise(alone_samples);
  alone.cpu_percent = alone_cpu / (duration_s * rounds) * 100.0;
  alone.expected = static_cast<std::size_t>(duration_s * fps * rounds);
  loaded.probe = summarise(probe_loaded_samples);
  loaded.all = summarise(all_loaded_samples);
  loaded.cpu_percent = loaded_cpu / (duration_s * rounds) * 100.0;
  loaded.expected = alone.expected;
  const auto server_hist = server.stats()->latency();
  const auto counters = server.stats()->streamCounters();

  publishing = false;
  publisher.join();
  net::post(io, [&] {
    probe->stop();
    for (auto& v : crowd) v->stop();
  });
  guard.reset();
  server.stop();
  client_thread.join();

  const double delta_p50 = loaded.probe.p50 - alone.probe.p50;
  const double delta_p99 = loaded.probe.p99 - alone.probe.p99;
  const auto skipped = counters.count(kProgrammeStream) ? counters.at(kProgrammeStream).skipped : 0;
  if (json) {
    nlohmann::json out = {{"frame_bytes", jpeg->size()},
                          {"fps", fps},
                          {"viewers", viewers},
                          {"slow_kbps", slow_kbps},
                          {"duration_s", duration_s},
                          {"server_threads", threads},
                          {"alone",
                           {{"frames", alone.probe.n},
                            {"expected", alone.expected},
                            {"p50_ms", alone.probe.p50},
                            {"p95_ms", alone.probe.p95},
                            {"p99_ms", alone.probe.p99},
                            {"max_ms", alone.probe.max},
                            {"cpu_percent", alone.cpu_percent}}},
                          {"loaded",
                           {{"probe_frames", loaded.probe.n},
                            {"expected", loaded.expected},
                            {"probe_p50_ms", loaded.probe.p50},
                            {"probe_p95_ms", loaded.probe.p95},
                            {"probe_p99_ms", loaded.probe.p99},
                            {"probe_max_ms", loaded.probe.max},
                            {"all_p50_ms", loaded.all.p50},
                            {"all_p99_ms", loaded.all.p99},
                            {"all_frames", loaded.all.n},
                            {"cpu_percent", loaded.cpu_percent}}},
                          {"added_p50_ms", delta_p50},
                          {"added_p99_ms", delta_p99},
                          {"frames_skipped", skipped},
                          {"viewers_failed", failed}};
    std::printf("%s\n", out.dump(2).c_str());
  } else {
    std::printf("frame %zu bytes %dx%d at %.0f fps, %d rounds of 2 x %.0f s, %d server thread(s)\n",
                jpeg->size(), width, height, fps, rounds, duration_s, threads);
    std::printf(
        "probe alone:          %zu/%zu frames  p50 %.2f  p95 %.2f  p99 %.2f  max %.2f ms  cpu "
        "%.0f%%\n",
        alone.probe.n, alone.expected, alone.probe.p50, alone.probe.p95, alone.probe.p99,
        alone.probe.max, alone.cpu_percent);
    std::printf(
        "probe + %d viewers:   %zu/%zu frames  p50 %.2f  p95 %.2f  p99 %.2f  max %.2f ms  cpu "
        "%.0f%%\n",
        viewers, loaded.probe.n, loaded.expected, loaded.probe.p50, loaded.probe.p95,
        loaded.probe.p99, loaded.probe.max, loaded.cpu_percent);
    std::printf("all %d viewers:       %zu frames  p50 %.2f  p99 %.2f ms\n", viewers + 1,
                loaded.all.n, loaded.all.p50, loaded.all.p99);
    std::printf(
        "added by %d viewers:  p50 %+.2f ms  p99 %+.2f ms  (frames skipped %llu, failed viewers "
        "%d)\n",
        viewers, delta_p50, delta_p99, static_cast<unsigned long long>(skipped), failed);
    std::printf(
        "server publish->socket histogram: %llu parts, mean %.2f ms\n",
        static_cast<unsigned long long>(server_hist.count),
        server_hist.count ? server_hist.sum / static_cast<double>(server_hist.count) * 1000 : 0.0);
  }
  return failed == 0 ? 0 : 1;
}
