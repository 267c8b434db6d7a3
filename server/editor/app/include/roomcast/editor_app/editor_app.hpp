#pragma once
// EditorApp: the whole editor in one object, as the roomcast-editor program and the
// in-process evaluation run it. It wires the EditorCore (ingest, director, epipolar
// coordinator, programme) to its Asio Server on editor.listen, the HTTP output
// (roomcast_http: FrameHub, HttpServer on editor.http, Recorder when recording.enabled) and
// the mouse service (roomcast_input). Full frames of a camera are published to its FrameHub
// stream, thumbnails to its thumbnail stream, the programme to "programme"; the FrameHub's
// viewer counts turn into StreamControl for the workers.
//
// Threads: one io thread for the workers' and handhelds' sessions (the core runs there),
// the HTTP server's own thread(s), the recorder's thread; with output.publish the H.264
// encoder's thread (roomcast_output: ProgrammeEncoder) and one thread per Publisher. Lifecycle:
// construct (stores the room and options, loads the target models, the room secret and the paired
// handhelds: throws std::runtime_error naming a bad model, key or devices file, or a non-loopback
// editor.listen without a room secret), start() binds and starts the threads (returns "" or a
// one-line error, e.g. "127.0.0.1:7700: Address already in use"), wait() blocks until stop() or a
// signal, stop() closes every session and joins (safe twice; the destructor calls it).

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <utility>  // Boost 1.74 asio/awaitable.hpp uses std::exchange without it

#include <boost/asio.hpp>

#include "roomcast/common/room_config.hpp"
#include "roomcast/common/tls.hpp"
#include "roomcast/editor/editor_core.hpp"
#include "roomcast/editor/server.hpp"
#include "roomcast/editor_app/target_models.hpp"
#include "roomcast/http/frame_hub.hpp"
#include "roomcast/http/http_server.hpp"
#include "roomcast/http/prometheus_text.hpp"
#include "roomcast/input/mouse_service.hpp"
#include "roomcast/output/programme_encoder.hpp"
#include "roomcast/output/publisher.hpp"
#include "roomcast/recording/recorder.hpp"

namespace roomcast::editor_app {

class EditorApp {
 public:
  struct Options {
    std::string models_file;         // overrides tracker.models
    std::uint64_t enrol_seed = 1;    // synthetic rooms without models
    bool http = true;                // serve editor.http
    std::optional<int> listen_port;  // overrides editor.listen's port (0 = any free)
    std::optional<int> http_port;    // overrides editor.http's port (0 = any free)
    std::string injector;            // overrides mouse.injector ("" = the room's)
    std::optional<bool> recording;   // overrides recording.enabled
    bool handle_signals = false;     // SIGINT/SIGTERM stop the editor
    std::string secret_file;         // overrides editor.secret_file
    std::string room_secret;         // the secret itself (in-process tools), overrides both
    std::string devices_file;        // overrides editor.devices_file
    // Every pairing window opened prints "pairing code CODE valid S s: ..." on standard
    // output (not when standard output is the journal).
    bool print_pairing_code = false;
    // Observers for evaluation tools (called on the io thread with the core's lock held).
    std::function<void(const editor::ProgrammeFrame&, std::int64_t out_us)> on_programme;
    std::function<void(const roomcast::v1::TrackReport&)> on_report;
    // The editor's time (empty: EditorTime::now, the wall and monotonic clocks): an
    // evaluation may run the editor on the media time of its videos.
    editor::EditorClock clock;
  };

  EditorApp(RoomConfig room, Options options);
  ~EditorApp();
  EditorApp(const EditorApp&) = delete;
  EditorApp& operator=(const EditorApp&) = delete;

  std::string start();
  void wait();
  void stop();

  // Opens a pairing window (EditorCore::openPairingWindow) and prints its code when
  // Options::print_pairing_code; "" without a device store. Any thread; SIGUSR1 and the
  // dashboard's button call it too.
  std::string openPairingWindow(const std::string& who);

  int port() const;      // the workers' port
  int httpPort() const;  // 0 without HTTP
  editor::EditorCore& core() { return *core_; }
  http::FrameHub& hub() { return hub_; }
  const http::HttpServer* httpServer() const { return http_.get(); }
  const ModelsLoaded& models() const { return models_; }
  const RoomConfig& room() const { return room_; }
  // editor.tls: the certificate's SHA-256 fingerprint (64 hex digits), "" without TLS.
  const std::string& tlsFingerprint() const { return tls_fingerprint_; }

  // The editor's roomcast_* metrics (the HTTP output adds its own).
  void appendMetrics(http::PrometheusText& text) const;

 private:
  void setUpTls();   // editor.tls: makes the certificate if asked, loads it (throws)
  void startH264();  // output.publish: the encoder and its publishers
  nlohmann::json h264StateJson() const;
  void appendH264Metrics(http::PrometheusText& text) const;
  // A phone page's WebSocket (/handheld/ws on the HTTP port, an HTTP thread): a peer of the
  // core like a TCP handheld's connection, each binary message one Envelope, decoded here and
  // handed to the core on the io thread (the same validation and authentication).
  http::WebSocketHandler openWebHandheld(http::WebSocketLink link, const std::string& peer);
  // EditorOutputs::enrolled: to tracker.models, the learnt-model files removed (logged).
  void saveEnrolled(const std::vector<roomcast::v1::TargetModel>& enrolled);
  // EditorOutputs::learnt_models: the camera's learnt views to learntModelPath (logged).
  void saveLearntModels(const std::string& camera,
                        const std::vector<roomcast::v1::TargetModel>& learnt);

  RoomConfig room_;
  Options options_;
  editor::EditorClock clock_;  // options_.clock, else EditorTime::now
  // Before the servers: their sessions hold references to it.
  std::shared_ptr<boost::asio::ssl::context> tls_;
  std::string tls_fingerprint_;
  ModelsLoaded models_;
  http::FrameHub hub_;
  std::unique_ptr<input::MouseService> mouse_;
  std::unique_ptr<editor::PairedDevices> devices_;
  std::unique_ptr<editor::EditorCore> core_;
  boost::asio::io_context io_;
  std::unique_ptr<editor::Server> server_;
  std::unique_ptr<http::HttpServer> http_;
  std::unique_ptr<recording::Recorder> recorder_;
  // The H.264 programme (output.publish): one encode, one publisher per URL.
  std::unique_ptr<output::ProgrammeEncoder> encoder_;
  std::vector<std::unique_ptr<output::Publisher>> publishers_;
  http::Histogram latency_{http::Histogram::latencyBoundsS()};
  std::atomic<std::uint64_t> programme_frames_{0};
  // The phone pages' peer ids, above any the TCP Server gives (it counts from 1).
  std::atomic<std::uint64_t> next_web_peer_{std::uint64_t{1} << 40};
  std::atomic<std::uint64_t> web_malformed_{0};  // WebSocket messages that were no Envelope
  std::thread io_thread_;
  std::mutex stdout_mutex_;
  std::mutex stop_mutex_;
  std::condition_variable stop_cv_;
  bool stop_requested_ = false;
  bool started_ = false, stopped_ = false;
};

}  // namespace roomcast::editor_app
