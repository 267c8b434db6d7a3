#pragma once
// EditorSession: the worker's side of one session with the editor (proto/roomcast.proto,
// "Session", "Versions", "Authentication"), without a socket, a timer or a thread: it starts
// the handshake (AuthResponse with the room secret, else the hello), checks and answers what
// the editor sends (the editor's proof bound to the TLS channel, its protocol version,
// WorkerConfig, ReinitHint, StreamControl, ModelSample, ClockPing / ClockPong, Error) and hands
// what is usable to its Callbacks. A message that fails a check (worker_protocol.hpp) ends the
// session through Callbacks::fail: the owner sends the Error and closes the connection.
// The Uplink owns one per connection; tests and the fuzz target drive it directly.
//
// Lifecycle: construct per connection, begin() once, onMessage() for every envelope, ping()
// whenever a clock round is due. Not thread-safe: the owner's io thread calls it.

#include <cstdint>
#include <functional>
#include <map>
#include <string>

#include "roomcast/proto/roomcast.pb.h"

namespace roomcast::worker {

class EditorSession {
 public:
  enum class Phase { Auth, AwaitConfig, Streaming, Failed };
  struct Params {
    std::string editor;  // "host:port", for the log lines
    std::string camera_id;
    std::string secret;           // room secret; empty = send the hello at once
    std::string channel_binding;  // the connection's tlsChannelBinding(); "" on plain TCP
  };
  struct Callbacks {
    std::function<void(const v1::Envelope&)> send;
    // A protocol error: the owner sends Error{code, message} and closes the connection.
    std::function<void(v1::Error::Code code, const std::string& message)> fail;
    std::function<v1::WorkerHello()> hello;  // the hello to send (camera id and version set here)
    std::function<std::int64_t()> wall_us;   // this host's wall clock (ClockPing / ClockPong)
    // A ClockPing round of ours completed (t0..t3 as in the proto header).
    std::function<void(std::int64_t t0, std::int64_t t1, std::int64_t t2, std::int64_t t3)>
        clock_round;
    std::function<void()> streaming;  // the first WorkerConfig: the session streams
    std::function<void(const v1::WorkerConfig&)> on_config;
    std::function<void(const v1::ReinitHint&)> on_hint;
    std::function<void(const v1::StreamControl&)> on_stream_control;
    std::function<void(const v1::ModelSample&)> on_model_sample;
  };

  EditorSession(Params params, Callbacks callbacks);

  // Sends the first message: AuthResponse (with a secret) or the hello.
  void begin();
  void onMessage(const v1::Envelope& envelope);
  // Sends a ClockPing stamped now; its pong (matched by id and t0) completes a round.
  void ping();

  Phase phase() const { return phase_; }
  bool streaming() const { return phase_ == Phase::Streaming; }

 private:
  void fail(v1::Error::Code code, const std::string& message);
  void sendHello();

  Params params_;
  Callbacks cb_;
  Phase phase_ = Phase::AwaitConfig;
  std::string counter_nonce_;
  std::uint64_t ping_id_ = 0;
  std::map<std::uint64_t, std::int64_t> pings_;  // id -> t0
};

}  // namespace roomcast::worker
