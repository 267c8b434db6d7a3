#pragma once
// Publisher: sends the H.264 programme to one streaming server (output.publish: rtmp://,
// rtsp://, srt://; MediaMTX, nginx-rtmp, SRS do the fan-out to viewers) and keeps it there.
// A PacketSink of the ProgrammeEncoder: onPacket() only queues (bounded; when the network is
// behind the queue is dropped and sending resumes at the next key frame), a thread of its own
// connects, writes and, when the server refuses, is unreachable or goes away, closes and
// connects again after a growing delay (1 s doubling to 30 s, reset once publishing). Each
// connection starts at a key frame (it asks the encoder for one). Errors are states: the first
// failure of an outage is logged at warning, the retries at debug, the recovery at info. The
// URL is redacted (redactUrl) wherever it is shown.
//
// Lifecycle: construct (stores options), start() starts the thread, stop() joins it (every
// blocking network call gives up within io_timeout_s, at once on stop; safe twice; the
// destructor calls it). onStream/onPacket from the encoder's thread; stats() from any thread.

#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include "roomcast/common/backoff.hpp"
#include "roomcast/output/muxer.hpp"
#include "roomcast/output/programme_encoder.hpp"

namespace roomcast::output {

class Publisher : public PacketSink {
 public:
  enum class State { Idle, Connecting, Publishing, Waiting, Stopped };

  struct Options {
    std::string url;
    double io_timeout_s = 5.0;
    Backoff::Params backoff{1.0, 30.0, 2.0, 0.2};
    std::size_t queue_packets = 90;           // ~3 s at 30 fps
    std::function<void()> request_key_frame;  // the encoder's requestKeyFrame
  };

  struct Stats {
    std::string url;  // redacted
    State state = State::Idle;
    std::uint64_t connects = 0;  // connections that started publishing
    std::uint64_t failures = 0;  // failed connects and connections lost
    std::uint64_t packets = 0;   // packets sent
    std::uint64_t bytes = 0;     // bytes sent (the muxer's output, headers included)
    std::uint64_t dropped = 0;   // packets not sent while connected (queue overflow)
    std::string last_error;
    double retry_in_s = 0;                            // while waiting
    double publishing_s = 0;                          // of the current connection
    double latency_ms_p50 = -1, latency_ms_p99 = -1;  // capture -> packet written
  };

  explicit Publisher(Options options);
  ~Publisher() override;
  Publisher(const Publisher&) = delete;
  Publisher& operator=(const Publisher&) = delete;

  void start();
  void stop();

  void onStream(const StreamInfo& info) override;
  void onPacket(const std::shared_ptr<const EncodedPacket>& packet) override;

  Stats stats() const;
  static const char* stateName(State s);

 private:
  void run();
  bool publishOnce(const StreamInfo& info, std::uint64_t generation);
  void setState(State s, const std::string& error = {});
  bool cancelled() const;

  Options options_;
  std::string shown_url_;
  std::thread thread_;

  mutable std::mutex mutex_;
  std::condition_variable wake_;
  bool stopping_ = false;
  std::optional<StreamInfo> stream_;
  std::uint64_t stream_generation_ = 0;
  std::deque<std::shared_ptr<const EncodedPacket>> queue_;
  bool accepting_ = false;  // connected: onPacket queues
  bool need_key_ = true;    // the next packet sent must be a key frame
  Stats stats_;
  std::int64_t retry_at_us_ = 0, publishing_since_us_ = 0;
  std::deque<double> latency_ms_;
  Backoff backoff_;
};

}  // namespace roomcast::output
