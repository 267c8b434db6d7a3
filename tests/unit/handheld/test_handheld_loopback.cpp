// The handheld as the editor sees it: a tiny loopback server (127.0.0.1, ephemeral port)
// receives the hello and the motion vectors of a synthetic trajectory, answers with a
// HandheldStatus, and later drops the connection to check that the handheld comes back.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <boost/asio.hpp>

#include "roomcast/common/framing.hpp"
#include "roomcast/handheld/button_input.hpp"
#include "roomcast/handheld/editor_link.hpp"
#include "roomcast/handheld/frame_source.hpp"
#include "roomcast/handheld/handheld_runner.hpp"
#include "roomcast/handheld/imu_feed.hpp"
#include "roomcast/handheld/synthetic_source.hpp"
#include "roomcast/imu/imu.hpp"
#include "roomcast/motion/opencv.hpp"

namespace asio = boost::asio;
using asio::ip::tcp;
namespace v1 = roomcast::v1;
namespace hh = roomcast::handheld;

namespace {

// Accepts sessions one after the other; each session reads frames until the peer closes or
// `max_vectors` vectors arrived (then it closes, as an editor going away would).
class LoopbackEditor {
 public:
  // half_close: end a session as a clean close does (FIN, then drain what the peer still
  // sends), so the peer's writes keep succeeding while it reads the end of the stream.
  explicit LoopbackEditor(long max_vectors_per_session, bool half_close = false)
      : acceptor_(io_, tcp::endpoint(asio::ip::make_address("127.0.0.1"), 0)),
        max_vectors_(max_vectors_per_session),
        half_close_(half_close) {
    thread_ = std::thread([this] { serve(); });
  }
  ~LoopbackEditor() {
    // Closing an acceptor does not wake a thread blocked in accept(): connect once instead.
    done_ = true;
    boost::system::error_code ec;
    tcp::socket wake(io_);
    wake.connect(acceptor_.local_endpoint(), ec);
    thread_.join();
  }
  std::uint16_t port() const { return acceptor_.local_endpoint().port(); }

  struct Session {
    v1::HandheldHello hello;
    std::vector<v1::MotionVector> vectors;
    std::vector<v1::ImuSample> imu;
    std::vector<v1::FaceObservation> faces;
    bool hello_first = false;
  };
  std::vector<Session> sessions() {
    std::lock_guard lock(mutex_);
    return sessions_;
  }

 private:
  void serve() {
    while (!done_) {
      tcp::socket sock(io_);
      boost::system::error_code ec;
      acceptor_.accept(sock, ec);
      if (ec || done_) return;
      {
        std::lock_guard lock(mutex_);
        sessions_.emplace_back();
      }
      roomcast::FrameDecoder dec;
      std::array<char, 4096> buf{};
      long vectors = 0;
      bool first = true;
      while (vectors < max_vectors_) {
        const std::size_t n = sock.read_some(asio::buffer(buf), ec);
        if (ec) break;
        dec.feed(std::string_view(buf.data(), n));
        v1::Envelope env;
        while (dec.next(env) == roomcast::FrameDecoder::Status::Message) {
          std::lock_guard lock(mutex_);
          Session& s = sessions_.back();
          if (env.has_handheld_hello()) {
            s.hello = env.handheld_hello();
            s.hello_first = first;
            v1::Envelope st;
            st.mutable_handheld_status()->set_state(v1::HandheldStatus::STATE_CONTROLLING);
            st.mutable_handheld_status()->set_injector("none");
            asio::write(sock, asio::buffer(roomcast::encodeFrame(st)), ec);
          } else if (env.has_motion_vector()) {
            s.vectors.push_back(env.motion_vector());
            ++vectors;
          } else if (env.has_imu_sample()) {
            s.imu.push_back(env.imu_sample());
          } else if (env.has_face_observation()) {
            s.faces.push_back(env.face_observation());
          }
          first = false;
        }
      }
      if (half_close_) {
        sock.shutdown(tcp::socket::shutdown_send, ec);
        while (!ec) sock.read_some(asio::buffer(buf), ec);
      }
      sock.close(ec);
    }
  }

  asio::io_context io_;
  tcp::acceptor acceptor_;
  long max_vectors_;
  bool half_close_;
  std::atomic<bool> done_{false};
  std::mutex mutex_;
  std::vector<Session> sessions_;
  std::thread thread_;
};

// Accepts connections and never answers: `hang_up` closes each one at once (an editor
// restarting during the handshake), otherwise it keeps them open and silent (an editor that
// accepted and stalled). Counts the connections.
class MuteEditor {
 public:
  explicit MuteEditor(bool hang_up)
      : acceptor_(io_, tcp::endpoint(asio::ip::make_address("127.0.0.1"), 0)), hang_up_(hang_up) {
    thread_ = std::thread([this] {
      while (!done_) {
        tcp::socket sock(io_);
        boost::system::error_code ec;
        acceptor_.accept(sock, ec);
        if (ec || done_) return;
        ++accepted_;
        if (!hang_up_) held_.push_back(std::move(sock));
      }
    });
  }
  ~MuteEditor() {
    done_ = true;
    boost::system::error_code ec;
    tcp::socket wake(io_);
    wake.connect(acceptor_.local_endpoint(), ec);
    thread_.join();
  }
  std::uint16_t port() const { return acceptor_.local_endpoint().port(); }
  int accepted() const { return accepted_.load(); }

 private:
  asio::io_context io_;
  tcp::acceptor acceptor_;
  bool hang_up_;
  std::atomic<bool> done_{false};
  std::atomic<int> accepted_{0};
  std::vector<tcp::socket> held_;  // accept thread only
  std::thread thread_;
};

// An EditorLink to `port` (on p.host, 127.0.0.1 by default) with a version-1 mouse-mode hello
// from `device_id`, the given backoff and the rest of `p`, started at construction on an
// io_context of its own that one thread runs until stop() or the destructor. The test thread
// drives it through link().
class RunningLink {
 public:
  RunningLink(std::uint16_t port, const std::string& device_id, double min_backoff_s,
              double max_backoff_s, hh::EditorLinkParams p = {})
      : work_(asio::make_work_guard(io_)) {
    p.port = port;
    p.hello.set_protocol_version(1);
    p.hello.set_device_id(device_id);
    p.hello.set_mode("mouse");
    p.backoff.initial_s = min_backoff_s;
    p.backoff.max_s = max_backoff_s;
    link_ = std::make_shared<hh::EditorLink>(io_, p);
    link_->start();
    io_thread_ = std::thread([this] { io_.run(); });
  }
  ~RunningLink() { stop(); }

  hh::EditorLink& link() { return *link_; }
  // Stops the link, lets the io_context run out and joins its thread; safe to call twice.
  void stop() {
    if (!io_thread_.joinable()) return;
    link_->stop();
    work_.reset();
    io_thread_.join();
  }

 private:
  asio::io_context io_;
  asio::executor_work_guard<asio::io_context::executor_type> work_;
  std::shared_ptr<hh::EditorLink> link_;
  std::thread io_thread_;
};

// What runAgainst() saw of the link (which dies with its io_context inside).
struct LinkOutcome {
  std::string failed;
  std::uint64_t connections = 0;
};

// Runs a link against `editor` until the editor saw `attempts` connections or 3 s passed;
// the link must not have stopped by itself.
LinkOutcome runAgainst(MuteEditor& editor, hh::EditorLinkParams p, int attempts) {
  RunningLink running(editor.port(), "mute-editor", 0.01, 0.02, p);
  hh::EditorLink& link = running.link();
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(3);
  while (std::chrono::steady_clock::now() < until && editor.accepted() < attempts &&
         link.state() != hh::EditorLink::State::Stopped)
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  const bool stopped_by_itself = link.state() == hh::EditorLink::State::Stopped;
  running.stop();
  EXPECT_FALSE(stopped_by_itself) << link.failed();
  return {link.failed(), link.connections()};
}

}  // namespace

TEST(HandheldLoopback, StreamsTheSyntheticTrajectory) {
  LoopbackEditor editor(1000000);
  hh::HandheldOptions o;
  o.editor_port = editor.port();
  // A steady pan: the line trajectory at 5 px/frame turns only every 2*radius/speed frames.
  o.source_uri = "synthetic:?trajectory=line&speed_px=5&radius_px=400&fps=200&frames=60&seed=3";
  o.device_id = "test-handheld";
  o.script = hh::ButtonScript::fromEntries({{0.1, hh::kButtonLeft}, {0.2, 0}});
  std::atomic<bool> stop{false};
  hh::HandheldRunner runner(o);
  ASSERT_EQ(runner.run(stop), 0);
  const auto sessions = editor.sessions();
  ASSERT_GE(sessions.size(), 1u);
  const auto& s = sessions.front();
  EXPECT_TRUE(s.hello_first);
  EXPECT_EQ(s.hello.device_id(), "test-handheld");
  EXPECT_EQ(s.hello.mode(), "mouse");
  EXPECT_EQ(s.hello.width_px(), 320u);
  EXPECT_EQ(s.hello.height_px(), 240u);
  EXPECT_FLOAT_EQ(s.hello.fps(), 200.0f);
  // The first vectors may be sent before the connection is up (then dropped, not queued).
  ASSERT_GE(s.vectors.size(), 40u);
  int moving = 0, left_held = 0;
  for (const auto& v : s.vectors) {
    if (v.confidence() <= 0.0f) continue;  // first frame: no motion yet
    ++moving;
    EXPECT_NEAR(v.dx_px(), 5.0, 0.5) << "seq " << v.seq();  // content moves +x
    EXPECT_NEAR(v.dy_px(), 0.0, 0.5) << "seq " << v.seq();
    if (v.buttons() & hh::kButtonLeft) {
      ++left_held;
      EXPECT_GE(v.seq() / 200.0, 0.1 - 1e-9);
      EXPECT_LT(v.seq() / 200.0, 0.2);
    }
  }
  EXPECT_GE(moving, 39);
  EXPECT_GE(left_held, 15);  // seq 20..39 at 200 fps
  // Sequence numbers increase.
  for (std::size_t i = 1; i < s.vectors.size(); ++i)
    EXPECT_GT(s.vectors[i].seq(), s.vectors[i - 1].seq());
}

TEST(HandheldLoopback, CircleInRotationModeAndReconnect) {
  // The editor drops each session after 30 vectors; the handheld must reconnect and say hello
  // again on the new connection.
  LoopbackEditor editor(30);
  hh::HandheldOptions o;
  o.editor_port = editor.port();
  o.mode = "rotation";
  o.source_uri = "synthetic:?trajectory=circle&speed_px=4&radius_px=40&fps=100&frames=150&seed=1";
  o.motion.feature.min_variance = 30.0;
  std::atomic<bool> stop{false};
  hh::HandheldRunner runner(o);
  ASSERT_EQ(runner.run(stop), 0);
  const auto sessions = editor.sessions();
  ASSERT_GE(sessions.size(), 2u);
  for (const auto& s : sessions) {
    EXPECT_TRUE(s.hello_first);
    EXPECT_EQ(s.hello.mode(), "rotation");
  }
  // Circle: constant speed 4 px/frame, no rotation.
  int checked = 0;
  for (const auto& s : sessions) {
    for (const auto& v : s.vectors) {
      if (v.confidence() <= 0.0f) continue;
      ++checked;
      EXPECT_NEAR(std::hypot(v.dx_px(), v.dy_px()), 4.0, 0.5) << "seq " << v.seq();
      EXPECT_NEAR(v.dtheta_rad(), 0.0, 0.01) << "seq " << v.seq();
      EXPECT_EQ(v.rotation_level(), 0);
    }
  }
  EXPECT_GE(checked, 50);
  EXPECT_GE(runner.stats().connections, 2u);
}

TEST(EditorLink, RetriesATlsHandshakeThatTheEditorHangsUp) {
  // No certificate was seen, so nothing says the next attempt fails too (an editor that
  // restarts, or is being switched to TLS): the link retries instead of giving up.
  MuteEditor editor(/*hang_up=*/true);
  hh::EditorLinkParams p;
  p.tls.enabled = true;
  p.tls.fingerprint = std::string(64, 'a');
  const auto link = runAgainst(editor, p, 4);
  EXPECT_GE(editor.accepted(), 4);
  EXPECT_EQ(link.failed, "");
}

TEST(EditorLink, DropsAnEditorThatAcceptsAndSaysNothing) {
  // TLS (the ClientHello unanswered) and authentication (the challenge never comes): each
  // attempt ends after handshake_timeout_s and the link tries again.
  for (const bool tls : {true, false}) {
    MuteEditor editor(/*hang_up=*/false);
    hh::EditorLinkParams p;
    p.handshake_timeout_s = 0.15;
    if (tls) {
      p.tls.enabled = true;
      p.tls.fingerprint = std::string(64, 'a');
    } else {
      p.token = std::string(32, 'k');
    }
    // Wait for the 4th connection: the editor accepts it as soon as the kernel completes it,
    // which can be before the link's connect handler ran, but the link only makes it after
    // its 3rd attempt ran its course (connected, waited, timed out).
    const auto link = runAgainst(editor, p, 4);
    EXPECT_GE(editor.accepted(), 4) << (tls ? "TLS" : "authentication");
    // Without TLS each attempt reached onConnected (then waited for the challenge).
    if (tls) {
      EXPECT_EQ(link.connections, 0u);
    } else {
      EXPECT_GE(link.connections, 3u);
    }
  }
}

TEST(HandheldLoopback, KeepsRetryingWhileTheEditorIsAbsent) {
  // Port of a closed acceptor: nothing listens there.
  std::uint16_t port = 0;
  {
    asio::io_context io;
    tcp::acceptor a(io, tcp::endpoint(asio::ip::make_address("127.0.0.1"), 0));
    port = a.local_endpoint().port();
  }
  hh::HandheldOptions o;
  o.editor_port = port;
  o.source_uri = "synthetic:?fps=100&frames=30";
  o.drain_s = 0.0;
  std::atomic<bool> stop{false};
  hh::HandheldRunner runner(o);
  EXPECT_EQ(runner.run(stop), 0);
  EXPECT_EQ(runner.stats().frames, 30);
  EXPECT_EQ(runner.stats().sent, 0u);
  EXPECT_EQ(runner.stats().dropped, 30u);
}

TEST(EditorLink, SurvivesAnEditorThatKeepsClosingMidStream) {
  // The editor closes after every 3 vectors while the link writes as fast as it can, so a
  // write often completes in the same poll as the close: its completion must not touch the
  // queue of the connection that replaced it (it once popped an empty deque: a double free
  // that killed the handheld now and then when its editor went away).
  LoopbackEditor editor(3, /*half_close=*/true);
  RunningLink running(editor.port(), "closing-editor", 0.001, 0.002);
  hh::EditorLink& link = running.link();
  v1::Envelope env;
  auto* v = env.mutable_motion_vector();  // a real vector's size: past the short-string buffer
  v->set_capture_time_us(1'765'000'000'000'000);
  v->set_dx_px(1.5f);
  v->set_dy_px(-0.5f);
  v->set_dtheta_rad(0.01f);
  v->set_confidence(0.9f);
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(2);
  std::uint64_t seq = 0;
  while (std::chrono::steady_clock::now() < until && link.connections() < 200) {
    v->set_seq(seq++);
    link.send(env);
    std::this_thread::sleep_for(std::chrono::microseconds(200));
  }
  running.stop();
  EXPECT_GE(link.connections(), 20u);
  EXPECT_EQ(link.state(), hh::EditorLink::State::Stopped);
  const auto sessions = editor.sessions();
  for (const auto& s : sessions) {
    if (s.hello.device_id().empty()) continue;  // closed before the hello was read
    EXPECT_TRUE(s.hello_first);
  }
}

TEST(SyntheticSource, TruthMatchesTheEngine) {
  std::string error;
  auto src = hh::makeFrameSource(
      "synthetic:?trajectory=rotate&rotation_deg=10&speed_px=2&realtime=0&frames=40", error);
  ASSERT_TRUE(src) << error;
  ASSERT_TRUE(src->open(error)) << error;
  roomcast::motion::MotionParams p;
  p.mode = roomcast::motion::MotionMode::Rotation;
  roomcast::motion::MotionEngine engine(p);
  hh::SourceFrame f;
  int n = 0;
  while (src->read(f)) {
    const auto r = engine.step(roomcast::motion::greyView(f.gray));
    if (!r.valid || !f.has_truth) continue;
    ++n;
    EXPECT_NEAR(r.dtheta, f.true_dtheta, 0.3 * 3.14159 / 180) << "frame " << f.index;
    EXPECT_NEAR(r.dx, f.true_dx, 0.6) << "frame " << f.index;
    EXPECT_NEAR(r.dy, f.true_dy, 0.6) << "frame " << f.index;
  }
  EXPECT_GE(n, 35);
}

TEST(FrameSource, RejectsBadUris) {
  std::string error;
  EXPECT_FALSE(hh::makeFrameSource("nothing", error));
  EXPECT_FALSE(hh::makeFrameSource("ftp:x", error));
  EXPECT_FALSE(hh::makeFrameSource("synthetic:?trajectory=zigzag", error));
  EXPECT_FALSE(hh::makeFrameSource("synthetic:?speed_px=fast", error));
  EXPECT_FALSE(hh::makeFrameSource("synthetic:?colour=red", error));
  EXPECT_NE(error.find("colour"), std::string::npos);
  auto v = hh::makeFrameSource("v4l2:/dev/video-not-there", error);
  ASSERT_TRUE(v);
  EXPECT_FALSE(v->open(error));
  EXPECT_NE(error.find("no such device"), std::string::npos);
}

TEST(ButtonScript, ParsesNamesAndTimes) {
  std::uint32_t m = 0;
  EXPECT_TRUE(hh::parseButtons("left+right", m));
  EXPECT_EQ(m, 3u);
  EXPECT_TRUE(hh::parseButtons("none", m));
  EXPECT_EQ(m, 0u);
  EXPECT_FALSE(hh::parseButtons("jump", m));
  const auto s = hh::ButtonScript::fromEntries({{1.0, 1}, {0.5, 4}, {2.0, 0}});
  EXPECT_EQ(s.at(0.1), 0u);
  EXPECT_EQ(s.at(0.7), 4u);
  EXPECT_EQ(s.at(1.5), 1u);
  EXPECT_EQ(s.at(9.0), 0u);
}

namespace {

constexpr double kPi = 3.14159265358979323846;

// An accelerometer replay of the synthetic "rotate" trajectory: the content turns by
// amp * sin(2 pi i / period) (image convention, y down), which is a device roll of minus
// that. IMU axes = camera axes unless `axes` says otherwise (then the rows are permuted).
std::string writeRollCsv(const std::string& name, double amp_deg, double period, double fps,
                         int frames, bool swap_xy = false) {
  const auto path = std::filesystem::temp_directory_path() / name;
  std::ofstream out(path);
  out << "t,ax,ay,az\n";
  for (int i = 0; i < frames; ++i) {
    const double content_deg = amp_deg * std::sin(2 * kPi * i / period);
    const roomcast::imu::Vec3 a = roomcast::imu::accelForRoll(-content_deg);
    // Two readings per frame, as a 2x-rate accelerometer would give.
    for (int k = 0; k < 2; ++k) {
      const double t = 100.0 + (i + 0.5 * k) / fps;  // a replay's clock need not start at 0
      if (swap_xy)
        out << t << "," << a[1] << "," << a[0] << "," << a[2] << "\n";
      else
        out << t << "," << a[0] << "," << a[1] << "," << a[2] << "\n";
    }
  }
  return path.string();
}

}  // namespace

TEST(ImuFeed, FollowsTheReplayInStreamTime) {
  const std::string csv = writeRollCsv("roomcast_imu_feed.csv", 30.0, 40.0, 20.0, 80, true);
  // The file has x and y swapped: the axis map undoes it.
  hh::ImuFeed feed("csv:" + csv, "y,x,z", {0.02, false});
  ASSERT_TRUE(feed.open()) << feed.error();
  for (int i = 0; i < 80; ++i) {
    const auto roll = feed.advanceTo(i / 20.0);
    ASSERT_TRUE(roll.has_value());
    EXPECT_LE(feed.consumed().size(), 2u);
    if (i >= 10) {
      const double content = 30.0 * std::sin(2 * kPi * i / 40.0);
      EXPECT_NEAR(*roll, -content, 4.0) << "frame " << i;  // a 20 ms low-pass lags a little
      EXPECT_NEAR(*feed.imageAngleRad(), content * kPi / 180.0, 4.0 * kPi / 180.0);
    }
  }
  EXPECT_EQ(feed.readings(), 159);  // the last frame's second reading lies after it
  feed.advanceTo(1e9);
  EXPECT_TRUE(feed.ended());
  EXPECT_EQ(feed.readings(), 160);
  std::filesystem::remove(csv);
}

TEST(ImuFeed, RejectsBadSourcesAndAxes) {
  EXPECT_THROW(hh::ImuFeed("gyro:/dev/null", "x,y,z"), std::invalid_argument);
  EXPECT_THROW(hh::ImuFeed("csv:/tmp/x.csv", "x,x,z"), std::invalid_argument);
  hh::ImuFeed missing("csv:/nonexistent/imu.csv", "x,y,z");
  EXPECT_FALSE(missing.open());
  EXPECT_NE(missing.error().find("/nonexistent/imu.csv"), std::string::npos);
}

TEST(HandheldLoopback, ImuDrivesTheRotation) {
  // The content turns +-20 deg; the IMU replay says the same. The vectors' dtheta follows
  // the truth, the level follows the absolute angle, and every reading reaches the editor.
  LoopbackEditor editor(1000000);
  const double fps = 100.0, period = 300.0;
  const int frames = 300;
  const std::string csv = writeRollCsv("roomcast_imu_rotate.csv", 20.0, period, fps, frames);
  hh::HandheldOptions o;
  o.editor_port = editor.port();
  o.mode = "rotation";
  o.imu_uri = "csv:" + csv;
  o.imu_filter_s = 0.05;
  o.source_uri =
      "synthetic:?trajectory=rotate&rotation_deg=20&rotation_period_frames=300"
      "&speed_px=0&fps=100&frames=300&seed=2";
  std::atomic<bool> stop{false};
  hh::HandheldRunner runner(o);
  ASSERT_EQ(runner.run(stop), 0);
  EXPECT_EQ(runner.stats().imu_readings, 2 * frames - 1);
  const auto sessions = editor.sessions();
  ASSERT_GE(sessions.size(), 1u);
  std::size_t imu = 0;
  int checked = 0, nonzero_levels = 0;
  for (const auto& s : sessions) {
    imu += s.imu.size();
    for (const auto& v : s.vectors) {
      if (v.seq() < 20 || v.confidence() <= 0.0f) continue;  // the low-pass settles
      const long i = static_cast<long>(v.seq());
      const double truth = 20.0 * kPi / 180.0 *
                           (std::sin(2 * kPi * i / period) - std::sin(2 * kPi * (i - 1) / period));
      EXPECT_NEAR(v.dtheta_rad(), truth, 0.0015) << "seq " << i;  // 0.09 deg
      if (v.rotation_level() != 0) ++nonzero_levels;
      ++checked;
    }
  }
  EXPECT_GE(checked, 200);
  EXPECT_GT(nonzero_levels, 50);     // +-20 deg crosses the 7.5 deg boundary of level 0
  EXPECT_GE(imu, 2u * frames - 40);  // the first ones may go before the connection is up
  // Stamped on the handheld's clock at the replay's own spacing (2 per frame at 100 fps). A
  // loaded machine may fill the send queue, which drops the oldest waiting messages (counted):
  // a gap is then a whole number of spacings, and no more are missing than were dropped.
  std::uint64_t missing = 0;
  for (const auto& s : sessions)
    for (std::size_t k = 1; k < s.imu.size(); ++k) {
      const auto d = s.imu[k].time_us() - s.imu[k - 1].time_us();
      const auto steps = std::max<std::int64_t>(1, std::llround(static_cast<double>(d) / 5000.0));
      EXPECT_NEAR(d, steps * 5000, 2) << "sample " << k;
      missing += static_cast<std::uint64_t>(steps - 1);
    }
  EXPECT_LE(missing, runner.stats().dropped);
  std::filesystem::remove(csv);
}

TEST(HandheldLoopback, FaceModeReportsTheFace) {
  const std::string clip = "/usr/share/doc/opencv-doc/examples/data/Megamind.avi";
  if (!std::filesystem::exists(clip)) GTEST_SKIP() << clip << " absent (Debian's opencv-doc)";
  LoopbackEditor editor(1000000);
  hh::HandheldOptions o;
  o.editor_port = editor.port();
  o.mode = "face";
  o.face_every = 2;
  o.source_uri = "file:" + clip;
  o.max_frames = 40;
  std::atomic<bool> stop{false};
  hh::HandheldRunner runner(o);
  ASSERT_EQ(runner.run(stop), 0);
  EXPECT_GE(runner.stats().faces, 15);  // Megamind's face is in every frame
  const auto sessions = editor.sessions();
  ASSERT_GE(sessions.size(), 1u);
  EXPECT_EQ(sessions.front().hello.mode(), "face");
  std::size_t faces = 0;
  for (const auto& s : sessions) {
    EXPECT_TRUE(s.vectors.empty());  // a roaming camera, not a mouse
    for (const auto& f : s.faces) {
      EXPECT_GT(f.width_px(), 24.0f);
      EXPECT_GT(f.x_px(), 0.0f);
      EXPECT_GT(f.y_px(), 0.0f);
    }
    faces += s.faces.size();
  }
  EXPECT_GE(faces, 10u);
}
