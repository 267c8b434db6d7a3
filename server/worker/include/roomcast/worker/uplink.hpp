#pragma once
// The worker's connection to the editor: an Asio client with its own io_context thread.
// It connects (authenticating with the room secret when one is given), sends WorkerHello,
// waits for WorkerConfig, then lets the pipeline stream reports and frames through a
// FramedConnection (bounded write queue; thumbnails and full frames are droppable for a
// slow editor). It answers ClockPing at once and runs its own ClockPing rounds (a quick
// burst at connect, then every clock_interval_s) to keep the editor-clock offset
// (ClockSync). Anything malformed from the editor is logged, answered with Error and the
// connection dropped. With Params::tls the connection is TLS (common/tls.hpp: a pinned
// fingerprint, else the host's CA store); a failed handshake, e.g. a pin that differs, is
// logged in one line like any unreachable editor. A lost or unreachable editor is retried
// with exponential backoff and jitter, logged once per outage. The pipeline keeps capturing and
// tracking meanwhile.
//
// Lifecycle: construct, setHello(), start() once, stop() (also from the destructor).
// Threads: handlers run on the Uplink's io thread and must be quick (they hand work to the
// pipeline); send*(), ready(), editorOffsetUs() and stats() may be called from any thread.

#include <atomic>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <utility>  // Boost 1.74 asio/awaitable.hpp uses std::exchange without it

#include <boost/asio.hpp>

#include "roomcast/common/backoff.hpp"
#include "roomcast/common/framed_connection.hpp"
#include "roomcast/worker/clock_sync.hpp"
#include "roomcast/worker/editor_session.hpp"

namespace roomcast::worker {

class Uplink {
 public:
  struct Params {
    std::string host = "127.0.0.1";
    std::uint16_t port = 7700;
    std::string camera_id;
    std::string secret;    // room secret (HMAC key); empty = no authentication
    TlsClientOptions tls;  // --tls / --tls-fingerprint: TLS under the framing
    Backoff::Params backoff;
    double connect_timeout_s = 3.0;
    double handshake_timeout_s = 5.0;  // connect -> WorkerConfig
    double clock_interval_s = 3.0;     // ClockPing rounds after the initial burst
    int clock_burst = 4;               // rounds 100 ms apart right after connecting
    double status_interval_s = 5.0;    // CameraStatus period
    double idle_timeout_s = 15.0;      // nothing received this long: the editor is gone
    std::size_t max_queue_bytes = 4u * 1024u * 1024u;
    std::size_t max_message_bytes = kDefaultMaxFrameBytes;
  };
  struct Handlers {
    std::function<void(const v1::WorkerConfig&)> on_config;
    std::function<void(const v1::ReinitHint&)> on_hint;
    std::function<void(const v1::StreamControl&)> on_stream_control;
    std::function<void(const v1::ModelSample&)> on_model_sample;
    std::function<void(bool up)> on_session;          // session streaming / ended
    std::function<v1::CameraStatus()> camera_status;  // snapshot for the periodic status
  };
  struct Stats {
    std::uint64_t connect_attempts = 0, sessions = 0, protocol_errors = 0;
    std::uint64_t reports_sent = 0, thumbnails_sent = 0, full_frames_sent = 0, not_sent = 0;
    std::uint64_t clock_rounds = 0;
    std::int64_t clock_offset_us = 0, clock_rtt_us = 0;
    FramedConnection::Stats connection;  // of the current (or last) connection
  };

  Uplink(Params params, Handlers handlers);
  ~Uplink();
  Uplink(const Uplink&) = delete;
  Uplink& operator=(const Uplink&) = delete;

  void setHello(v1::WorkerHello hello);
  void start();
  void stop();

  // A session is streaming and the clock offset is known: reports and frames may go.
  bool ready() const { return ready_.load(); }
  bool streaming() const { return streaming_.load(); }
  std::optional<std::int64_t> editorOffsetUs() const;

  // Each returns false (nothing sent) when not ready() or the connection refused it.
  bool sendReport(const v1::Envelope& envelope);
  bool sendFrame(const v1::Envelope& envelope);  // droppable for a slow editor
  // A ModelSampleResult (droppable for a slow editor, as frames).
  bool sendSampleResult(const v1::Envelope& envelope);
  // CameraStatus needs a streaming session but no clock.
  bool sendStatus(const v1::CameraStatus& status);

  Stats stats() const;
  double ioThreadCpuSeconds() const { return io_cpu_s_.load(); }

 private:
  void connect();
  void onTcpConnected(boost::asio::ip::tcp::socket socket);
  void onConnected(MaybeTlsStream stream);
  void connectFailed(const std::string& reason);
  void onMessage(std::uint64_t gen, const v1::Envelope& envelope);
  void onClosed(std::uint64_t gen, const std::string& reason);
  void protocolError(v1::Error::Code code, const std::string& message);
  void scheduleReconnect(const std::string& reason, bool was_streaming);
  void onClockRound(std::int64_t t0, std::int64_t t1, std::int64_t t2, std::int64_t t3);
  void onStreaming(std::uint64_t gen);
  void sendPing();
  void schedulePing(std::uint64_t gen, double delay_s);
  void scheduleStatus(std::uint64_t gen);
  void updateReady();
  bool sendRaw(const v1::Envelope& envelope, bool droppable);

  Params params_;
  Handlers handlers_;
  boost::asio::io_context io_;
  boost::asio::executor_work_guard<boost::asio::io_context::executor_type> work_;
  boost::asio::steady_timer connect_timer_, reconnect_timer_, handshake_timer_, ping_timer_,
      status_timer_;
  boost::asio::ip::tcp::resolver resolver_;
  std::shared_ptr<boost::asio::ssl::context> tls_context_;  // with params_.tls.enabled
  std::thread thread_;
  std::atomic<double> io_cpu_s_{0};

  // io thread only
  std::unique_ptr<EditorSession> session_;  // of the current (or last) connection
  std::uint64_t session_gen_ = 0;
  Backoff backoff_;
  bool outage_logged_ = false;
  int attempts_in_outage_ = 0;
  bool stopping_ = false;
  int pings_sent_ = 0;

  mutable std::mutex mutex_;  // guards everything below
  v1::WorkerHello hello_;
  std::shared_ptr<FramedConnection> conn_;
  ClockSync clock_;
  Stats stats_;
  std::atomic<bool> ready_{false}, streaming_{false};
};

}  // namespace roomcast::worker
