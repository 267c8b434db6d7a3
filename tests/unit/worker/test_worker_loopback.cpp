// The whole worker against a tiny fake editor on 127.0.0.1, in process: hello -> config ->
// reports stamped in editor time, thumbnails, full frames only after StreamControl, reinit
// hints, reconnect after the editor restarts, malformed messages, an offline source and the
// authentication handshake. Waits are bounded by generous deadlines; nothing asserts speed.
#include <cmath>
#include <condition_variable>
#include <thread>

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>

#include "roomcast/common/clock.hpp"
#include "roomcast/common/framed_connection.hpp"
#include "roomcast/common/image_codec.hpp"
#include "roomcast/common/protocol.hpp"
#include "roomcast/tracking/model_io.hpp"
#include "roomcast/worker/worker.hpp"
#include "roomcast/worker/worker_protocol.hpp"

namespace asio = boost::asio;
using asio::ip::tcp;
using namespace roomcast;
using namespace roomcast::worker;
using namespace std::chrono_literals;

namespace {

constexpr std::int64_t kEditorAhead = 1'000'000'000;  // the editor's clock is 1000 s ahead

int headX(std::int64_t t) {
  return 100 + static_cast<int>(t % 60);
}

// A textured room-like background (fixed) with a red head-sized ellipse moving right.
cv::Mat scene(int t) {
  static const cv::Mat background = [] {
    cv::Mat bg(240, 320, CV_8UC3);
    cv::RNG rng(7);
    for (int y = 0; y < 240; y += 16) {
      for (int x = 0; x < 320; x += 16) {
        const cv::Scalar c(rng.uniform(40, 200), rng.uniform(60, 200), rng.uniform(20, 120));
        cv::rectangle(bg, cv::Rect(x, y, 16, 16), c, -1);
      }
    }
    return bg;
  }();
  cv::Mat img = background.clone();
  cv::ellipse(img, cv::Point(headX(t), 120), cv::Size(18, 24), 0, 0, 360, cv::Scalar(30, 30, 220),
              -1);
  return img;
}

// A live 30 fps source that tests can switch off and on.
struct SourceSwitch {
  std::atomic<bool> offline{false};
};

class ScriptedSource final : public CaptureSource {
 public:
  explicit ScriptedSource(std::shared_ptr<SourceSwitch> sw) : sw_(std::move(sw)) {}
  int open() override {
    if (sw_->offline) {
      state_ = SourceState::Offline;
      return -ENOENT;
    }
    state_ = SourceState::Online;
    return 0;
  }
  void close() override { state_ = SourceState::Closed; }
  std::shared_ptr<Frame> grab(std::chrono::milliseconds) override {
    if (sw_->offline) {
      state_ = SourceState::Offline;
      return nullptr;
    }
    std::this_thread::sleep_for(33ms);
    auto f = std::make_shared<Frame>(scene(n_++));
    f->capture_mono_us = monotonicUs();
    f->capture_wall_us = wallTimeUs();
    return f;
  }
  SourceState state() const override { return state_; }
  std::string offlineReason() const override { return "no device: scripted camera unplugged"; }
  SourceInfo info() const override {
    SourceInfo i;
    i.uri = "scripted:";
    i.width_px = 320;
    i.height_px = 240;
    i.fps = 30;
    i.live = true;
    return i;
  }

 private:
  std::shared_ptr<SourceSwitch> sw_;
  SourceState state_ = SourceState::Closed;
  int n_ = 0;
};

v1::WorkerConfig makeConfig() {
  v1::WorkerConfig c;
  c.set_camera_id("cam1");
  tracking::Tracker::Params p;
  *c.mutable_tracker() = tracking::toProto(p);
  tracking::TargetModel model;
  EXPECT_TRUE(tracking::makeTargetModel("front", scene(0), tracking::Ellipse{100, 120, 18, 24},
                                        p.layout, model));
  *c.add_models() = tracking::toProto(model);
  c.set_thumbnail_width_px(160);
  c.set_thumbnail_fps(10);
  c.set_jpeg_quality(75);
  c.set_report_hypotheses(3);
  return c;
}

// The editor side: accepts workers, answers hello with a config and pings with its clock.
class FakeEditor {
 public:
  std::string secret;          // when set: run the authentication handshake
  bool prove_wrongly = false;  // send a bad editor MAC

  FakeEditor() : work_(asio::make_work_guard(io_)) {
    thread_ = std::thread([this] { io_.run(); });
  }
  ~FakeEditor() {
    stop();
    work_.reset();
    io_.stop();
    thread_.join();
  }

  void listen(std::uint16_t port = 0) {
    std::promise<std::uint16_t> bound;
    asio::post(io_, [this, port, &bound] {
      acceptor_ = std::make_unique<tcp::acceptor>(io_);
      const tcp::endpoint ep(asio::ip::make_address("127.0.0.1"), port);
      acceptor_->open(ep.protocol());
      acceptor_->set_option(tcp::acceptor::reuse_address(true));
      acceptor_->bind(ep);
      acceptor_->listen();
      accept();
      bound.set_value(acceptor_->local_endpoint().port());
    });
    port_ = bound.get_future().get();
  }
  std::uint16_t port() const { return port_; }

  void stop() {
    std::promise<void> done;
    asio::post(io_, [this, &done] {
      if (acceptor_) acceptor_->close();
      if (conn_) conn_->close("editor stopping");
      done.set_value();
    });
    done.get_future().get();
  }

  void send(const v1::Envelope& env) {
    asio::post(io_, [this, env] {
      if (conn_) conn_->send(env);
    });
  }

  template <typename Pred>
  bool waitFor(Pred pred, std::chrono::milliseconds timeout = 10s) {
    std::unique_lock lock(mutex_);
    return cv_.wait_for(lock, timeout, [&] { return pred(); });
  }

  // Guarded views (call with the lock held through waitFor's predicate, or via these).
  std::vector<v1::Envelope> received() {
    std::lock_guard lock(mutex_);
    return received_;
  }
  int count(v1::Envelope::BodyCase body) {
    std::lock_guard lock(mutex_);
    return countLocked(body);
  }
  int countLocked(v1::Envelope::BodyCase body) const {
    int n = 0;
    for (const auto& e : received_) n += e.body_case() == body;
    return n;
  }
  int framesLocked(v1::FrameKind kind) const {
    int n = 0;
    for (const auto& e : received_) n += e.has_frame() && e.frame().kind() == kind;
    return n;
  }
  int frames(v1::FrameKind kind) {
    std::lock_guard lock(mutex_);
    return framesLocked(kind);
  }
  int connections() {
    std::lock_guard lock(mutex_);
    return connections_;
  }
  int connectionsLocked() const { return connections_; }
  int closesLocked() const { return closes_; }
  int closes() {
    std::lock_guard lock(mutex_);
    return closes_;
  }
  std::mutex& mutex() { return mutex_; }
  const std::vector<v1::Envelope>& receivedLocked() const { return received_; }

 private:
  void accept() {
    acceptor_->async_accept([this](boost::system::error_code ec, tcp::socket socket) {
      if (ec) return;
      auto c = std::make_shared<FramedConnection>(std::move(socket), FramedConnection::Options{});
      {
        std::lock_guard lock(mutex_);
        ++connections_;
      }
      conn_ = c;
      std::weak_ptr<FramedConnection> weak = c;
      c->start([this, weak](const v1::Envelope& e) { onMessage(weak.lock(), e); },
               [this](const std::string&) {
                 {
                   std::lock_guard lock(mutex_);
                   ++closes_;
                 }
                 cv_.notify_all();
               });
      accept();
    });
  }

  void onMessage(const std::shared_ptr<FramedConnection>& c, const v1::Envelope& e) {
    if (!c) return;
    if (e.has_clock_ping()) {
      v1::Envelope pong;
      auto* p = pong.mutable_clock_pong();
      p->set_id(e.clock_ping().id());
      p->set_t0_us(e.clock_ping().t0_us());
      p->set_t1_us(wallTimeUs() + kEditorAhead);
      p->set_t2_us(wallTimeUs() + kEditorAhead);
      c->send(pong);
    }
    if (e.has_auth_response() && e.auth_response().mac().empty()) {
      nonce_ = randomBytes(32);
      v1::Envelope ch;
      ch.mutable_auth_challenge()->set_nonce(nonce_);
      ch.mutable_auth_challenge()->set_protocol_version(kProtocolVersion);
      ch.mutable_auth_challenge()->set_mac(
          editorAuthMac(prove_wrongly ? "wrong" : secret, e.auth_response().identity(),
                        e.auth_response().counter_nonce(), nonce_));
      counter_ = e.auth_response().counter_nonce();
      c->send(ch);
    } else if (e.has_auth_response()) {
      authenticated_ =
          e.auth_response().mac() ==
          workerAuthMac(secret, "worker", e.auth_response().identity(), nonce_, counter_);
    }
    if (e.has_worker_hello() && (secret.empty() || authenticated_)) {
      v1::Envelope cfg;
      *cfg.mutable_worker_config() = makeConfig();
      c->send(cfg);
    }
    {
      std::lock_guard lock(mutex_);
      received_.push_back(e);
    }
    cv_.notify_all();
  }

  asio::io_context io_;
  asio::executor_work_guard<asio::io_context::executor_type> work_;
  std::thread thread_;
  std::unique_ptr<tcp::acceptor> acceptor_;
  std::shared_ptr<FramedConnection> conn_;
  std::uint16_t port_ = 0;
  std::string nonce_, counter_;
  bool authenticated_ = false;
  std::mutex mutex_;
  std::condition_variable cv_;
  std::vector<v1::Envelope> received_;
  int connections_ = 0, closes_ = 0;
};

// Polls a condition of the worker (which does not wake the editor's waiters).
template <typename Pred>
bool eventually(Pred pred, std::chrono::milliseconds timeout = 10s) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (!pred()) {
    if (std::chrono::steady_clock::now() > deadline) return false;
    std::this_thread::sleep_for(10ms);
  }
  return true;
}

std::unique_ptr<Worker> makeWorker(std::uint16_t port, std::shared_ptr<SourceSwitch> sw = nullptr,
                                   const std::string& secret = "") {
  WorkerOptions o;
  o.camera_id = "cam1";
  Uplink::Params up;
  up.host = "127.0.0.1";
  up.port = port;
  up.camera_id = "cam1";
  up.secret = secret;
  up.backoff.initial_s = 0.05;
  up.backoff.max_s = 0.3;
  up.status_interval_s = 0.5;
  o.uplink = up;
  o.source_retry_s = 0.1;
  if (!sw) sw = std::make_shared<SourceSwitch>();
  auto src = std::make_unique<ScriptedSource>(sw);
  EXPECT_EQ(src->open(), 0);
  return std::make_unique<Worker>(std::move(o), std::move(src));
}

}  // namespace

TEST(WorkerLoopback, HelloConfigThenReportsInEditorTimeAndThumbnails) {
  FakeEditor editor;
  editor.listen();
  auto worker = makeWorker(editor.port());
  worker->start();
  ASSERT_TRUE(editor.waitFor([&] { return editor.countLocked(v1::Envelope::kTrackReport) >= 20; }));
  ASSERT_TRUE(editor.waitFor([&] { return editor.framesLocked(v1::FRAME_KIND_THUMBNAIL) >= 2; }));
  const auto got = editor.received();
  ASSERT_FALSE(got.empty());
  // The hello comes first and describes the source.
  const v1::Envelope* hello = nullptr;
  for (const auto& e : got) {
    if (e.has_worker_hello()) {
      hello = &e;
      break;
    }
    EXPECT_FALSE(e.has_track_report()) << "report before hello";
  }
  ASSERT_TRUE(hello);
  EXPECT_EQ(hello->worker_hello().camera_id(), "cam1");
  EXPECT_EQ(hello->worker_hello().protocol_version(), kProtocolVersion);
  EXPECT_EQ(hello->worker_hello().width_px(), 320u);
  EXPECT_FLOAT_EQ(hello->worker_hello().fps(), 30);

  const v1::TrackReport* last = nullptr;
  for (const auto& e : got) {
    if (!e.has_track_report()) continue;
    const auto& r = e.track_report();
    EXPECT_EQ(r.camera_id(), "cam1");
    if (last) {
      EXPECT_GT(r.seq(), last->seq());
    }
    last = &r;
    // Stamped in editor time: 1000 s ahead of ours, to within the test's own slack.
    EXPECT_LT(std::llabs(r.capture_time_us() - (wallTimeUs() + kEditorAhead)), 5'000'000);
    EXPECT_NE(r.status(), v1::TRACK_STATUS_UNSPECIFIED);  // the config's model drives a tracker
    ASSERT_EQ(r.scores_size(), 1);
    EXPECT_EQ(r.scores(0).view(), "front");
    EXPECT_LE(r.hypotheses_size(), 3);
    EXPECT_EQ(r.width_px(), 320u);
    EXPECT_EQ(r.height_px(), 240u);
  }
  // The tracker follows the red head (the status thresholds are the tracker's own business).
  ASSERT_TRUE(last);
  EXPECT_LT(std::abs(last->estimate().x_px() - headX(static_cast<std::int64_t>(last->seq()))),
            15.0f);
  EXPECT_LT(std::abs(last->estimate().y_px() - 120.0f), 15.0f);
  EXPECT_GT(last->scores(0).rho(), 0.6f);
  for (const auto& e : got) {
    if (!e.has_frame()) continue;
    EXPECT_EQ(e.frame().kind(), v1::FRAME_KIND_THUMBNAIL) << "full frame without StreamControl";
    EXPECT_EQ(e.frame().width_px(), 160u);
    const cv::Mat img = decodeJpeg(e.frame().jpeg());
    EXPECT_EQ(img.size(), cv::Size(160, 120));
    EXPECT_LT(std::llabs(e.frame().capture_time_us() - (wallTimeUs() + kEditorAhead)), 5'000'000);
  }
  EXPECT_GE(editor.count(v1::Envelope::kCameraStatus), 1);
  const auto status = editor.received();
  for (const auto& e : status) {
    if (e.has_camera_status()) {
      EXPECT_EQ(e.camera_status().state(), v1::SOURCE_STATE_ONLINE);
    }
  }
  worker->stop();
}

TEST(WorkerLoopback, FullFramesOnlyWhileTheEditorAsks) {
  FakeEditor editor;
  editor.listen();
  auto worker = makeWorker(editor.port());
  worker->start();
  ASSERT_TRUE(editor.waitFor([&] { return editor.countLocked(v1::Envelope::kTrackReport) >= 10; }));
  EXPECT_EQ(editor.frames(v1::FRAME_KIND_FULL), 0);
  v1::Envelope on;
  on.mutable_stream_control()->set_full_frames(true);
  on.mutable_stream_control()->set_reason("on air");
  editor.send(on);
  ASSERT_TRUE(editor.waitFor([&] { return editor.framesLocked(v1::FRAME_KIND_FULL) >= 10; }));
  for (const auto& e : editor.received()) {
    if (e.has_frame() && e.frame().kind() == v1::FRAME_KIND_FULL) {
      EXPECT_EQ(decodeJpeg(e.frame().jpeg()).size(), cv::Size(320, 240));
      EXPECT_EQ(e.frame().width_px(), 320u);
    }
  }
  v1::Envelope off;
  off.mutable_stream_control()->set_full_frames(false);
  editor.send(off);
  // Once the request is off, frames already queued may still land; then none.
  const int reports_then = editor.count(v1::Envelope::kTrackReport);
  ASSERT_TRUE(editor.waitFor(
      [&] { return editor.countLocked(v1::Envelope::kTrackReport) >= reports_then + 5; }));
  const int full_after_off = editor.frames(v1::FRAME_KIND_FULL);
  ASSERT_TRUE(editor.waitFor(
      [&] { return editor.countLocked(v1::Envelope::kTrackReport) >= reports_then + 20; }));
  EXPECT_EQ(editor.frames(v1::FRAME_KIND_FULL), full_after_off);
  worker->stop();
}

TEST(WorkerLoopback, ReinitHintReachesTheTracker) {
  FakeEditor editor;
  editor.listen();
  auto worker = makeWorker(editor.port());
  worker->start();
  ASSERT_TRUE(editor.waitFor([&] { return editor.countLocked(v1::Envelope::kTrackReport) >= 5; }));
  v1::Envelope hint;
  auto* h = hint.mutable_reinit_hint();
  h->set_camera_id("cam1");
  h->set_kind(v1::ReinitHint::KIND_POINT);
  h->set_x_px(120);
  h->set_y_px(120);
  h->set_cov_xx(25);
  h->set_cov_yy(25);
  h->set_fraction(0.3f);
  editor.send(hint);
  ASSERT_TRUE(editor.waitFor([&] {
    for (const auto& e : editor.receivedLocked()) {
      if (e.has_track_report() && e.track_report().hint_applied()) return true;
    }
    return false;
  }));
  EXPECT_EQ(editor.connections(), 1);  // a good hint keeps the session
  worker->stop();
}

// The person detector runs on its own thread at the tracker's detector_rate_hz (2 by default)
// while reports keep coming at the camera's rate: the tracking thread hands it frames and never
// waits for it.
TEST(WorkerLoopback, ThePersonDetectorRunsBesideTheTracking) {
  FakeEditor editor;
  editor.listen();
  auto worker = makeWorker(editor.port());
  worker->start();
  ASSERT_TRUE(editor.waitFor([&] { return editor.countLocked(v1::Envelope::kTrackReport) >= 5; }));
  const auto runs = [&] {
    return nlohmann::json::parse(worker->summaryJson())["person_detector"].value("runs", 0);
  };
  ASSERT_TRUE(eventually([&] { return runs() >= 2; }));
  const int reports = editor.count(v1::Envelope::kTrackReport);
  ASSERT_TRUE(editor.waitFor(
      [&] { return editor.countLocked(v1::Envelope::kTrackReport) >= reports + 10; }));
  worker->stop();
  const auto stats = nlohmann::json::parse(worker->summaryJson());
  EXPECT_GE(stats["person_detector"].value("runs", 0), 2);
  EXPECT_GT(stats["cpu"].value("detector_thread_s", 0.0), 0.0);
}

// A well-formed hint far outside the camera's image (a wrong calibration, a hint meant for
// another camera) is refused and counted; the session and the tracking go on.
TEST(WorkerLoopback, AHintOutsideTheImageIsRefusedAndCounted) {
  FakeEditor editor;
  editor.listen();
  auto worker = makeWorker(editor.port());
  worker->start();
  ASSERT_TRUE(editor.waitFor([&] { return editor.countLocked(v1::Envelope::kTrackReport) >= 5; }));
  v1::Envelope hint;
  auto* h = hint.mutable_reinit_hint();
  h->set_camera_id("cam1");
  h->set_kind(v1::ReinitHint::KIND_POINT);
  h->set_x_px(5000);
  h->set_y_px(-3000);
  h->set_cov_xx(25);
  h->set_cov_yy(25);
  h->set_fraction(0.3f);
  editor.send(hint);
  ASSERT_TRUE(eventually([&] {
    return nlohmann::json::parse(worker->summaryJson()).value("hints_outside_image", 0) == 1;
  }));
  const int reports = editor.count(v1::Envelope::kTrackReport);
  ASSERT_TRUE(editor.waitFor(
      [&] { return editor.countLocked(v1::Envelope::kTrackReport) >= reports + 5; }));
  for (const auto& e : editor.received())
    if (e.has_track_report()) EXPECT_FALSE(e.track_report().hint_applied());
  EXPECT_EQ(nlohmann::json::parse(worker->summaryJson()).value("hints_applied", -1), 0);
  EXPECT_EQ(editor.connections(), 1);
  worker->stop();
}

TEST(WorkerLoopback, KeepsTrackingWhileTheEditorIsGoneAndReconnects) {
  FakeEditor editor;
  editor.listen();
  const std::uint16_t port = editor.port();
  auto worker = makeWorker(port);
  worker->start();
  ASSERT_TRUE(editor.waitFor([&] { return editor.countLocked(v1::Envelope::kTrackReport) >= 5; }));
  editor.stop();  // the editor goes away
  ASSERT_TRUE(eventually([&] { return !worker->uplink()->streaming(); }));
  const auto processed = worker->framesProcessed();
  std::this_thread::sleep_for(400ms);
  EXPECT_GT(worker->framesProcessed(), processed);  // capture and tracking go on
  const int reports_before = editor.count(v1::Envelope::kTrackReport);
  editor.listen(port);  // the editor is back
  ASSERT_TRUE(editor.waitFor([&] { return editor.countLocked(v1::Envelope::kWorkerHello) >= 2; }));
  ASSERT_TRUE(editor.waitFor(
      [&] { return editor.countLocked(v1::Envelope::kTrackReport) >= reports_before + 5; }));
  EXPECT_EQ(editor.connections(), 2);
  worker->stop();
}

TEST(WorkerLoopback, MalformedMessageDropsTheConnectionAndReconnects) {
  FakeEditor editor;
  editor.listen();
  auto worker = makeWorker(editor.port());
  worker->start();
  ASSERT_TRUE(editor.waitFor([&] { return editor.countLocked(v1::Envelope::kTrackReport) >= 3; }));
  v1::Envelope bad;
  bad.mutable_reinit_hint()->set_kind(v1::ReinitHint::KIND_LINE);
  bad.mutable_reinit_hint()->set_line_a(std::nan(""));
  bad.mutable_reinit_hint()->set_fraction(0.5f);
  editor.send(bad);
  ASSERT_TRUE(editor.waitFor([&] { return editor.countLocked(v1::Envelope::kWorkerHello) >= 2; }));
  EXPECT_GE(editor.closes(), 1);
  EXPECT_GE(editor.connections(), 2);
  const int reports = editor.count(v1::Envelope::kTrackReport);
  ASSERT_TRUE(editor.waitFor(
      [&] { return editor.countLocked(v1::Envelope::kTrackReport) >= reports + 3; }));
  EXPECT_EQ(worker->uplink()->stats().protocol_errors, 1u);

  // A message the editor must never send (a worker's own TrackReport) is malformed too.
  v1::Envelope wrong;
  wrong.mutable_track_report()->set_seq(1);
  editor.send(wrong);
  ASSERT_TRUE(editor.waitFor([&] { return editor.countLocked(v1::Envelope::kWorkerHello) >= 3; }));
  worker->stop();
}

TEST(WorkerLoopback, GarbageBytesDropTheConnectionAndTheWorkerComesBack) {
  // A raw editor that answers the hello with a frame whose body is not an Envelope.
  asio::io_context io;
  tcp::acceptor acceptor(io, tcp::endpoint(asio::ip::make_address("127.0.0.1"), 0));
  auto worker = makeWorker(acceptor.local_endpoint().port());
  worker->start();
  for (int round = 0; round < 2; ++round) {
    tcp::socket s(io);
    acceptor.accept(s);
    std::uint8_t header[4];
    asio::read(s, asio::buffer(header, 4));  // something from the worker arrived
    const std::uint8_t garbage[] = {0, 0, 0, 6, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff};
    asio::write(s, asio::buffer(garbage));
    // The worker closes: reading runs into EOF (after whatever it had queued).
    boost::system::error_code ec;
    std::array<std::uint8_t, 4096> sink;
    while (!ec) s.read_some(asio::buffer(sink), ec);
    EXPECT_TRUE(ec == asio::error::eof || ec == asio::error::connection_reset) << ec.message();
  }
  worker->stop();
}

TEST(WorkerLoopback, AnOfflineSourceIsReportedAndRecovers) {
  FakeEditor editor;
  editor.listen();
  auto sw = std::make_shared<SourceSwitch>();
  auto worker = makeWorker(editor.port(), sw);
  worker->start();
  ASSERT_TRUE(editor.waitFor([&] { return editor.countLocked(v1::Envelope::kTrackReport) >= 3; }));
  sw->offline = true;
  auto has_status = [&](v1::SourceState state) {
    for (const auto& e : editor.receivedLocked()) {
      if (e.has_camera_status() && e.camera_status().state() == state) return true;
    }
    return false;
  };
  ASSERT_TRUE(editor.waitFor([&] { return has_status(v1::SOURCE_STATE_OFFLINE); }));
  for (const auto& e : editor.received()) {
    if (e.has_camera_status() && e.camera_status().state() == v1::SOURCE_STATE_OFFLINE) {
      EXPECT_EQ(e.camera_status().reason(), "no device: scripted camera unplugged");
    }
  }
  const int reports = editor.count(v1::Envelope::kTrackReport);
  sw->offline = false;
  ASSERT_TRUE(editor.waitFor(
      [&] { return editor.countLocked(v1::Envelope::kTrackReport) >= reports + 5; }));
  const auto got = editor.received();
  EXPECT_EQ(got.back().body_case() == v1::Envelope::kCameraStatus
                ? got.back().camera_status().state()
                : v1::SOURCE_STATE_ONLINE,
            v1::SOURCE_STATE_ONLINE);
  worker->stop();
}

TEST(WorkerLoopback, AuthenticatesWithTheRoomSecret) {
  FakeEditor editor;
  editor.secret = "correct horse";
  editor.listen();
  auto worker = makeWorker(editor.port(), nullptr, "correct horse");
  worker->start();
  ASSERT_TRUE(editor.waitFor([&] { return editor.countLocked(v1::Envelope::kTrackReport) >= 3; }));
  const auto got = editor.received();
  ASSERT_GE(got.size(), 3u);
  EXPECT_TRUE(got[0].has_auth_response() || got[0].has_clock_ping());
  worker->stop();
}

TEST(WorkerLoopback, RefusesAnEditorThatCannotProveTheSecret) {
  FakeEditor editor;
  editor.secret = "correct horse";
  editor.prove_wrongly = true;
  editor.listen();
  auto worker = makeWorker(editor.port(), nullptr, "correct horse");
  worker->start();
  ASSERT_TRUE(editor.waitFor(
      [&] { return editor.connectionsLocked() >= 2 && editor.closesLocked() >= 1; }, 10s));
  EXPECT_EQ(editor.count(v1::Envelope::kWorkerHello), 0);  // nothing past the challenge
  EXPECT_GE(worker->uplink()->stats().protocol_errors, 1u);
  worker->stop();
}
