#pragma once
// HandheldRunner: the handheld's main loop. Frames from a FrameSource go through the
// MotionEngine; every frame yields one MotionVector (with the held buttons) sent to the
// editor through an EditorLink, at the camera's frame rate; a frame without a valid vector
// still sends a zero vector with confidence 0, so the editor's watchdog sees the handheld
// alive. Optionally writes every vector as a JSON line (with the synthetic ground truth).
// With an IMU (imu_uri), its readings go to the editor as ImuSample messages and, in
// rotation mode, the device roll from gravity drives dtheta and the rotation level instead
// of the image (no drift, and it works on a blank wall). Face mode (mode "face") runs the
// roll-compensated Viola-Jones detector every face_every frames and sends the largest face
// as a FaceObservation instead of motion vectors: the handheld is then a roaming camera
// that tells the editor where the face is, not a mouse.
//
// With a token it authenticates first; with a pairing code it pairs, saves the token and
// authenticates. A refusal by the editor ends run() with exit code 3.
//
// Lifecycle: construct with options, run() blocks on the calling thread until the source ends,
// max_frames is reached or `stop` becomes true, and returns the exit code. It owns the
// io_context thread of the link. Not copyable; one run() at a time.
#include <atomic>
#include <cstdint>
#include <functional>
#include <string>

#include "roomcast/common/tls.hpp"
#include "roomcast/handheld/button_input.hpp"
#include "roomcast/motion/motion_engine.hpp"

namespace roomcast::handheld {

struct HandheldOptions {
  std::string editor_host = "127.0.0.1";
  std::uint16_t editor_port = 7700;
  std::string source_uri;
  std::string mode = "mouse";      // mouse (translation), rotation or face
  std::string imu_uri;             // csv:PATH or iio:DIR; empty = no IMU
  std::string imu_axes = "x,y,z";  // IMU-to-camera axis map
  double imu_filter_s = 0.1;       // gravity low-pass time constant (lag vs hand shake)
  int face_every = 3;              // face mode: detect on every n-th frame
  std::string device_id = "handheld";
  std::string name = "roomcast-handheld";
  std::string dump_vectors;             // JSONL path, empty = none
  long max_frames = 0;                  // 0 = until the source ends
  double drain_s = 1.0;                 // at the end, wait this long for queued vectors
  ButtonScript script;                  // when not empty, buttons follow it (stream time)
  std::function<std::uint32_t()> keys;  // else buttons from here (may be empty)
  roomcast::motion::MotionParams motion;
  std::string token;       // per-device token from pairing (raw bytes); empty = none
  std::string pair_code;   // pair with this code first, then save the token in token_file
  std::string token_file;  // where the token is saved after pairing
  TlsClientOptions tls;    // --tls / --tls-fingerprint
};

// The token file: "<device id>\n<token hex>\n", mode 0600. Throws std::runtime_error
// naming the file (missing, readable by others, malformed).
struct DeviceToken {
  std::string device_id;
  std::string token;
};
DeviceToken readTokenFile(const std::string& path);
void writeTokenFile(const std::string& path, const DeviceToken& token);
// $XDG_CONFIG_HOME/roomcast/handheld.token, else ~/.config/roomcast/handheld.token.
std::string defaultTokenFile();

struct HandheldStats {
  long frames = 0;
  long valid = 0;
  std::uint64_t sent = 0;
  std::uint64_t dropped = 0;
  std::uint64_t connections = 0;
  long imu_readings = 0;
  long faces = 0;  // face mode: frames with a face found
};

class HandheldRunner {
 public:
  explicit HandheldRunner(HandheldOptions options);
  int run(const std::atomic<bool>& stop);
  const HandheldStats& stats() const { return stats_; }

 private:
  HandheldOptions options_;
  HandheldStats stats_;
};

}  // namespace roomcast::handheld
