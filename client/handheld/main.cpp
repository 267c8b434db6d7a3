// roomcast-handheld: turns a camera into a mouse. Measures the camera's motion with the
// block-matching engine and streams MotionVector (with button state) to the editor; with
// --imu the device roll comes from gravity; --mode face reports the upright face instead.
#include <unistd.h>
#include <atomic>
#include <cctype>
#include <chrono>
#include <csignal>
#include <iostream>
#include <thread>

#include <CLI/CLI.hpp>

#include "roomcast/common/log.hpp"
#include "roomcast/common/tls.hpp"
#include "roomcast/handheld/button_input.hpp"
#include "roomcast/handheld/handheld_runner.hpp"

namespace {
std::atomic<bool> g_stop{false};
void onSignal(int) {
  g_stop = true;
}
}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"roomcast-handheld: the handheld's camera as the lecture PC's mouse"};
  roomcast::handheld::HandheldOptions opt;
  std::string editor, log_level = "info", buttons_script;
  bool no_keys = false;
  app.add_option("--editor", editor, "editor address HOST:PORT")->required();
  app.add_option("--source", opt.source_uri,
                 "frames: file:PATH, v4l2:/dev/videoN, synthetic:?trajectory=circle&speed_px=4")
      ->required();
  app.add_option("--mode", opt.mode,
                 "mouse (translation), rotation, or face (report the upright face, no pointer)")
      ->check(CLI::IsMember({"mouse", "rotation", "face"}))
      ->capture_default_str();
  app.add_option("--imu", opt.imu_uri,
                 "accelerometer: iio:/sys/bus/iio/devices/iio:deviceN or csv:PATH "
                 "(t,ax,ay,az[,gx,gy,gz]); drives rotation and face-mode compensation");
  app.add_option("--imu-axes", opt.imu_axes, "IMU-to-camera axes, e.g. -y,x,z")
      ->capture_default_str();
  app.add_option("--imu-filter-s", opt.imu_filter_s,
                 "gravity low-pass time constant, s (shorter: less lag, more shake)")
      ->check(CLI::Range(0.0, 10.0))
      ->capture_default_str();
  app.add_option("--face-every", opt.face_every, "face mode: detect on every n-th frame")
      ->check(CLI::Range(1, 1000))
      ->capture_default_str();
  auto* device_opt = app.add_option("--device-id", opt.device_id,
                                    "identity sent in the hello (default: the token file's, "
                                    "else handheld-HOSTNAME)");
  std::string pair_code, token_file = roomcast::handheld::defaultTokenFile();
  app.add_option("--pair", pair_code,
                 "pair with the editor using the 6-digit code it shows (console, dashboard), "
                 "save the token in --token-file, then run");
  app.add_option("--token-file", token_file, "this device's token (written by --pair, mode 0600)")
      ->capture_default_str();
  std::string tls_fingerprint;
  app.add_flag("--tls", opt.tls.enabled,
               "TLS to the editor (editor.tls); without --tls-fingerprint the editor's certificate "
               "must be trusted by this host's CA store and name the --editor host");
  app.add_option("--tls-fingerprint", tls_fingerprint,
                 "pin the editor's certificate: its SHA-256 fingerprint (64 hex digits, ':' "
                 "allowed) as the editor logs it and its dashboard shows; implies --tls")
      ->envname("ROOMCAST_TLS_FINGERPRINT");
  app.add_option("--name", opt.name, "name shown on the editor's dashboard")->capture_default_str();
  app.add_option("--buttons-script", buttons_script,
                 "file of '<time_s> <buttons>' lines (instead of keys)")
      ->check(CLI::ExistingFile);
  app.add_flag("--no-keys", no_keys, "do not read l/r/m/q keys from stdin");
  app.add_option("--dump-vectors", opt.dump_vectors, "write every vector as a JSON line here");
  app.add_option("--max-frames", opt.max_frames, "stop after this many frames (0 = never)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--block-px", opt.motion.block_px, "tracked block side")
      ->check(CLI::Range(5, 63))
      ->capture_default_str();
  app.add_option("--search-px", opt.motion.search_px, "search range, +- pixels")
      ->check(CLI::Range(1, 64))
      ->capture_default_str();
  app.add_flag("--adaptive-window", opt.motion.adaptive_window,
               "search around the predicted vector only (faster, not exact)");
  app.add_option("--log-level", log_level, "trace, debug, info, warn, error, off")
      ->capture_default_str();
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::cerr << "roomcast-handheld: " << e.what() << "\n";
    return 2;
  }
  const std::size_t colon = editor.rfind(':');
  int port = 0;
  try {
    port = colon == std::string::npos ? 0 : std::stoi(editor.substr(colon + 1));
  } catch (const std::exception&) {
    port = 0;
  }
  if (colon == std::string::npos || colon == 0 || port < 1 || port > 65535) {
    std::cerr << "roomcast-handheld: --editor must be HOST:PORT, got '" << editor << "'\n";
    return 2;
  }
  if (!tls_fingerprint.empty()) {
    opt.tls.fingerprint = roomcast::normalizeFingerprint(tls_fingerprint);
    if (opt.tls.fingerprint.empty()) {
      std::cerr << "roomcast-handheld: --tls-fingerprint '" << tls_fingerprint
                << "' is not a SHA-256 fingerprint (64 hex digits)\n";
      return 2;
    }
    opt.tls.enabled = true;
  }
  opt.editor_host = editor.substr(0, colon);
  opt.editor_port = static_cast<std::uint16_t>(port);
  roomcast::initLogging("roomcast-handheld", log_level);
  if (!pair_code.empty()) {
    if (pair_code.size() != 6 || pair_code.find_first_not_of("0123456789") != std::string::npos) {
      std::cerr << "roomcast-handheld: --pair wants the 6-digit code the editor shows, got '"
                << pair_code << "'\n";
      return 2;
    }
    opt.pair_code = pair_code;
    opt.token_file = token_file;
    if (device_opt->count() == 0) {
      char host[256] = {};
      ::gethostname(host, sizeof host - 1);
      opt.device_id = std::string("handheld-") + (host[0] ? host : "device");
      for (char& c : opt.device_id)
        if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_' || c == '.'))
          c = '-';
    }
  } else if (::access(token_file.c_str(), F_OK) == 0) {
    try {
      const auto t = roomcast::handheld::readTokenFile(token_file);
      if (device_opt->count() > 0 && t.device_id != opt.device_id) {
        std::cerr << "roomcast-handheld: " << token_file << " is the token of device '"
                  << t.device_id << "', not '" << opt.device_id << "' (pair again with --pair)\n";
        return 2;
      }
      opt.device_id = t.device_id;
      opt.token = t.token;
    } catch (const std::exception& e) {
      std::cerr << "roomcast-handheld: " << e.what() << "\n";
      return 2;
    }
  } else {
    spdlog::warn(
        "not paired ({} does not exist): the editor will refuse this handheld; pair it "
        "with --pair CODE (the code is on the editor's console and dashboard)",
        token_file);
  }
  if (!buttons_script.empty()) {
    try {
      opt.script = roomcast::handheld::ButtonScript::load(buttons_script);
    } catch (const std::exception& e) {
      std::cerr << "roomcast-handheld: " << e.what() << "\n";
      return 2;
    }
  }
  roomcast::handheld::KeyButtons keys;
  if (opt.script.empty() && !no_keys) {
    keys.start();
    if (isatty(STDIN_FILENO)) spdlog::info("keys: l/r/m toggle left/right/middle button, q quits");
    opt.keys = [&keys] { return keys.buttons(); };
  }
  std::signal(SIGINT, onSignal);
  std::signal(SIGTERM, onSignal);
  std::signal(SIGPIPE, SIG_IGN);
  // 'q' on the keyboard stops like a signal.
  std::atomic<bool> stop{false};
  std::thread watcher([&] {
    while (!stop) {
      if (g_stop || keys.quitRequested()) stop = true;
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
  });
  roomcast::handheld::HandheldRunner runner(opt);
  const int rc = runner.run(stop);
  stop = true;
  watcher.join();
  keys.stop();
  return rc;
}
