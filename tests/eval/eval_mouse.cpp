// roomcast-eval mouse-latency: "motion vector received -> injected" of the mouse service at a
// paced rate (default 100 vectors/s), with a real injector. --transport inproc measures the
// service alone (the editor's share after its socket read); --transport loopback sends the
// vectors as framed Envelopes over a 127.0.0.1 TCP connection to a receiver thread that
// decodes them and calls MouseService::onMotion the way the editor's session does, and also
// reports sent -> injected (both ends share the host's monotonic clock).
#include <arpa/inet.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <iostream>
#include <mutex>
#include <thread>

#include <nlohmann/json.hpp>

#include "eval_registry.hpp"
#include "roomcast/common/clock.hpp"
#include "roomcast/common/framing.hpp"
#include "roomcast/common/room_config.hpp"
#include "roomcast/input/mouse_service.hpp"

namespace roomcast::eval {
namespace {

using input::LatencyRecorder;
using input::LatencySummary;
using input::MouseService;

struct Options {
  std::string injector = "none";
  std::string display;
  std::string transport = "inproc";
  std::string config;
  bool x_sync = false;
  double rate_hz = 100;
  double seconds = 5;
  bool json = false;
};

// The scripted hand: sweeps left and right so the pointer stays on screen, and moves at
// least a few pointer pixels per vector so every vector is injected.
v1::MotionVector scripted(std::uint64_t seq, std::int64_t stamp_us) {
  v1::MotionVector v;
  v.set_seq(seq);
  v.set_capture_time_us(stamp_us);
  const bool right = (seq / 50) % 2 == 0;
  v.set_dx_px(right ? 4.0f : -4.0f);
  v.set_dy_px(seq % 2 ? 1.0f : -1.0f);
  v.set_confidence(1.0f);
  v.set_buttons(0);
  return v;
}

void sleepUntil(std::int64_t t_us) {
  const std::int64_t d = t_us - monotonicUs();
  if (d > 0) std::this_thread::sleep_for(std::chrono::microseconds(d));
}

nlohmann::json toJson(const LatencySummary& s) {
  return {{"count", s.count}, {"p50", s.p50_us}, {"p90", s.p90_us},
          {"p99", s.p99_us},  {"max", s.max_us}, {"mean", s.mean_us}};
}

int run(const Options& o) {
  MouseSection mouse;
  if (!o.config.empty()) mouse = loadRoomConfig(o.config).mouse;
  input::InjectorOptions io;
  io.x_display = o.display;
  io.x_sync = o.x_sync;
  auto injector = input::makeInjector(o.injector, io);
  if (!injector) {
    std::cerr << "roomcast-eval mouse-latency: injector '" << o.injector << "' not usable\n";
    return 77;
  }
  MouseService service(MouseService::Params::fromConfig(mouse), std::move(injector));
  service.registerSession(1, "eval handheld", o.rate_hz);
  const auto n = static_cast<std::uint64_t>(o.rate_hz * o.seconds);
  const auto period_us = static_cast<std::int64_t>(1e6 / o.rate_hz);
  LatencyRecorder sent_to_injected(static_cast<std::size_t>(n) + 1);
  std::uint64_t results[6] = {};
  const std::int64_t start = monotonicUs();

  if (o.transport == "inproc") {
    for (std::uint64_t i = 1; i <= n; ++i) {
      sleepUntil(start + static_cast<std::int64_t>(i) * period_us);
      const std::int64_t received = monotonicUs();
      auto r = service.onMotion(1, scripted(i, received), received);
      ++results[static_cast<int>(r)];
      service.tick(monotonicUs());
    }
  } else {
    int lfd = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
    sockaddr_in addr{};
    addr.sin_family = AF_INET;
    addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    socklen_t len = sizeof addr;
    if (lfd < 0 || ::bind(lfd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) < 0 ||
        ::listen(lfd, 1) < 0 || ::getsockname(lfd, reinterpret_cast<sockaddr*>(&addr), &len) < 0)
      throw std::runtime_error("cannot listen on 127.0.0.1");
    int cfd = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
    if (::connect(cfd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) < 0)
      throw std::runtime_error("cannot connect to 127.0.0.1");
    int sfd = ::accept(lfd, nullptr, nullptr);
    const int one = 1;
    ::setsockopt(cfd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);

    // Receiver: the editor's read loop in miniature (read, stamp, decode, onMotion).
    std::thread receiver([&] {
      FrameDecoder decoder;
      char buf[4096];
      v1::Envelope env;
      for (;;) {
        const ssize_t got = ::read(sfd, buf, sizeof buf);
        if (got <= 0) break;
        const std::int64_t received = monotonicUs();
        decoder.feed(std::string_view(buf, static_cast<std::size_t>(got)));
        while (decoder.next(env) == FrameDecoder::Status::Message) {
          if (!env.has_motion_vector()) continue;
          const auto& v = env.motion_vector();
          auto r = service.onMotion(1, v, received);
          const std::int64_t done = monotonicUs();
          ++results[static_cast<int>(r)];
          if (r == MouseService::MotionResult::Injected)
            sent_to_injected.record(static_cast<double>(done - v.capture_time_us()));
          service.tick(done);
        }
      }
    });
    v1::Envelope env;
    for (std::uint64_t i = 1; i <= n; ++i) {
      sleepUntil(start + static_cast<std::int64_t>(i) * period_us);
      *env.mutable_motion_vector() = scripted(i, monotonicUs());
      const std::string frame = encodeFrame(env);
      if (::write(cfd, frame.data(), frame.size()) != static_cast<ssize_t>(frame.size()))
        throw std::runtime_error("short write on the loopback connection");
    }
    ::shutdown(cfd, SHUT_WR);
    receiver.join();
    ::close(cfd);
    ::close(sfd);
    ::close(lfd);
  }
  const double elapsed_s = static_cast<double>(monotonicUs() - start) * 1e-6;
  const auto lat = service.latency();
  const auto c = service.counters();
  if (o.json) {
    nlohmann::json j;
    j["injector"] = service.injectorName();
    j["transport"] = o.transport;
    j["x_sync"] = o.x_sync;
    j["rate_hz_achieved"] = static_cast<double>(c.vectors) / elapsed_s;
    j["vectors"] = c.vectors;
    j["injected"] = c.injected;
    for (int r = 0; r < 6; ++r)
      j["results"][input::toString(static_cast<MouseService::MotionResult>(r))] = results[r];
    j["watchdog_trips"] = c.watchdog_trips;
    j["received_to_injected_us"] = toJson(lat);
    if (o.transport == "loopback") j["sent_to_injected_us"] = toJson(sent_to_injected.summary());
    std::cout << j.dump() << "\n";
  } else {
    std::cout << "injector " << service.injectorName() << (o.x_sync ? " (XSync)" : "")
              << ", transport " << o.transport << ", " << c.vectors << " vectors at "
              << static_cast<double>(c.vectors) / elapsed_s << "/s, " << c.injected << " injected\n"
              << "received -> injected: p50 " << lat.p50_us << " us, p99 " << lat.p99_us
              << " us, max " << lat.max_us << " us\n";
    std::cout << "results:";
    for (int r = 0; r < 6; ++r)
      if (results[r])
        std::cout << " " << input::toString(static_cast<MouseService::MotionResult>(r)) << " "
                  << results[r];
    std::cout << ", speed clipped " << c.speed_clipped << ", accel clipped " << c.accel_clipped
              << ", watchdog trips " << c.watchdog_trips << "\n";
    if (o.transport == "loopback") {
      const auto e = sent_to_injected.summary();
      std::cout << "sent -> injected (loopback TCP): p50 " << e.p50_us << " us, p99 " << e.p99_us
                << " us, max " << e.max_us << " us\n";
    }
  }
  return c.vectors == n ? 0 : 1;
}

Registrar registrar(
    "mouse-latency", "mouse service: motion vector received -> injected, p50/p99 at a paced rate",
    [](CLI::App& app) -> Runner {
      auto o = std::make_shared<Options>();
      app.add_option("--injector", o->injector, "none, uinput, xtest or auto")
          ->check(CLI::IsMember({"none", "uinput", "xtest", "auto"}))
          ->capture_default_str();
      app.add_option("--display", o->display, "X display for xtest (default $DISPLAY)");
      app.add_flag("--x-sync", o->x_sync,
                   "xtest: XSync per report, so 'injected' means the X server processed it");
      app.add_option("--transport", o->transport, "inproc or loopback (127.0.0.1 TCP)")
          ->check(CLI::IsMember({"inproc", "loopback"}))
          ->capture_default_str();
      app.add_option("--config", o->config, "room file whose mouse section to use")
          ->check(CLI::ExistingFile);
      app.add_option("--rate-hz", o->rate_hz, "vectors per second")
          ->check(CLI::Range(1.0, 10000.0))
          ->capture_default_str();
      app.add_option("--seconds", o->seconds, "duration")
          ->check(CLI::Range(0.1, 3600.0))
          ->capture_default_str();
      app.add_flag("--json", o->json, "one JSON object");
      return [o] { return run(*o); };
    });

}  // namespace
}  // namespace roomcast::eval
