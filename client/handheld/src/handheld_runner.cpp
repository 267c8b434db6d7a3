#include "roomcast/handheld/handheld_runner.hpp"

#include <cmath>
#include <fstream>
#include <thread>

#include <spdlog/spdlog.h>
#include <nlohmann/json.hpp>

#include "roomcast/common/auth.hpp"
#include "roomcast/common/clock.hpp"
#include "roomcast/common/face_detector.hpp"
#include "roomcast/common/protocol.hpp"
#include "roomcast/handheld/editor_link.hpp"
#include "roomcast/handheld/frame_source.hpp"
#include "roomcast/handheld/imu_feed.hpp"
#include "roomcast/motion/opencv.hpp"
#include "roomcast/motion/rotation_quantiser.hpp"

namespace roomcast::handheld {

namespace v1 = roomcast::v1;

DeviceToken readTokenFile(const std::string& path) {
  const std::string text = readSecretFile(path, 1);
  const std::size_t nl = text.find('\n');
  DeviceToken t;
  bool ok = false;
  if (nl != std::string::npos) {
    t.device_id = text.substr(0, nl);
    std::string hex = text.substr(nl + 1);
    while (!hex.empty() && (hex.back() == '\n' || hex.back() == '\r')) hex.pop_back();
    t.token = fromHex(hex, ok);
  }
  if (!ok || t.device_id.empty() || t.token.size() < kMinSecretBytes)
    throw std::runtime_error(path +
                             ": expected '<device id>' and '<token hex>' lines (pair again "
                             "with --pair CODE)");
  return t;
}

void writeTokenFile(const std::string& path, const DeviceToken& token) {
  writeSecretFile(path, token.device_id + "\n" + toHex(token.token) + "\n");
}

std::string defaultTokenFile() {
  const char* xdg = std::getenv("XDG_CONFIG_HOME");
  const char* home = std::getenv("HOME");
  const std::string base = xdg && *xdg     ? std::string(xdg)
                           : home && *home ? std::string(home) + "/.config"
                                           : std::string(".");
  return base + "/roomcast/handheld.token";
}

HandheldRunner::HandheldRunner(HandheldOptions options) : options_(std::move(options)) {}

int HandheldRunner::run(const std::atomic<bool>& stop) {
  std::string error;
  std::unique_ptr<FrameSource> source = makeFrameSource(options_.source_uri, error);
  if (!source) {
    spdlog::error("bad source {}: {}", options_.source_uri, error);
    return 2;
  }
  if (!source->open(error)) {
    spdlog::error("cannot open source {}: {}; exiting", options_.source_uri, error);
    return 1;
  }
  const bool face_mode = options_.mode == "face";
  std::unique_ptr<ImuFeed> imu;
  if (!options_.imu_uri.empty()) {
    try {
      roomcast::imu::GravityFilter::Params fp;
      fp.time_constant_s = options_.imu_filter_s;
      imu = std::make_unique<ImuFeed>(options_.imu_uri, options_.imu_axes, fp);
    } catch (const std::invalid_argument& e) {
      spdlog::error("bad IMU {}: {}", options_.imu_uri, e.what());
      return 2;
    }
    if (!imu->open()) {
      spdlog::error("cannot open IMU {}: {}; exiting", options_.imu_uri, imu->error());
      return 1;
    }
  }
  std::unique_ptr<UprightFaceDetector> faces;
  if (face_mode) {
    try {
      faces = std::make_unique<UprightFaceDetector>();
    } catch (const std::exception& e) {
      spdlog::error("face mode: {}; exiting", e.what());
      return 1;
    }
  }
  std::ofstream dump;
  if (!options_.dump_vectors.empty()) {
    dump.open(options_.dump_vectors, std::ios::trunc);
    if (!dump) {
      spdlog::error("cannot write {}; exiting", options_.dump_vectors);
      return 1;
    }
  }
  roomcast::motion::MotionParams mp = options_.motion;
  mp.mode = options_.mode == "rotation" ? roomcast::motion::MotionMode::Rotation
                                        : roomcast::motion::MotionMode::Translation;
  roomcast::motion::MotionEngine engine(mp);
  roomcast::motion::RotationQuantiser imu_levels(mp.levels);
  std::optional<double> last_imu_angle;

  // The first frame tells the size (a camera may not know it before it streams).
  SourceFrame frame;
  if (!source->read(frame)) {
    spdlog::error("source {} delivered no frame ({}); exiting", source->uri(), source->lastError());
    return 1;
  }
  EditorLinkParams lp;
  lp.host = options_.editor_host;
  lp.port = options_.editor_port;
  lp.hello.set_protocol_version(kProtocolVersion);
  lp.hello.set_device_id(options_.device_id);
  lp.hello.set_name(options_.name);
  lp.hello.set_mode(options_.mode);
  lp.hello.set_width_px(static_cast<std::uint32_t>(frame.gray.cols));
  lp.hello.set_height_px(static_cast<std::uint32_t>(frame.gray.rows));
  lp.hello.set_fps(static_cast<float>(source->fps()));
  lp.token = options_.token;
  lp.pair_code = options_.pair_code;
  lp.tls = options_.tls;
  boost::asio::io_context io;
  auto work = boost::asio::make_work_guard(io);
  auto link = std::make_shared<EditorLink>(io, lp);
  if (!options_.token_file.empty()) {
    link->on_paired = [path = options_.token_file, id = options_.device_id](const std::string& t) {
      try {
        writeTokenFile(path, DeviceToken{id, t});
        spdlog::info("token for device {} saved in {} (mode 0600); later runs authenticate with it",
                     id, path);
      } catch (const std::exception& e) {
        spdlog::error("cannot save the token: {}; pair again next time", e.what());
      }
    };
  }
  link->start();
  std::thread io_thread([&io] { io.run(); });
  spdlog::info("source {} open: {}x{} at {:.1f} fps, mode {}{}; streaming to {}:{}", source->uri(),
               frame.gray.cols, frame.gray.rows, source->fps(), options_.mode,
               imu ? ", IMU " + imu->uri() : std::string(), options_.editor_host,
               options_.editor_port);

  const std::int64_t first_us = frame.capture_us;
  const double fps = source->fps() > 0 ? source->fps() : 30.0;
  std::uint32_t last_buttons = 0;
  bool have = true;
  bool imu_known = false;
  int rc = 0;
  while (have && !stop.load()) {
    if (!link->failed().empty()) {  // refused by the editor: retrying would not help
      rc = 3;
      break;
    }
    // Script and IMU-replay time is stream time (frame index / fps), so both replay
    // identically on a source that runs faster than real time.
    const double t_s = frame.index / fps;
    std::optional<double> roll;
    if (imu) {
      roll = imu->advanceTo(t_s);
      for (const auto& r : imu->consumed()) {
        v1::Envelope env;
        auto* s = env.mutable_imu_sample();
        // Handheld clock, like the motion vectors: the first frame's time plus stream time.
        s->set_time_us(first_us +
                       static_cast<std::int64_t>(std::llround(imu->streamTime(r, t_s) * 1e6)));
        s->set_ax(static_cast<float>(r.accel[0]));
        s->set_ay(static_cast<float>(r.accel[1]));
        s->set_az(static_cast<float>(r.accel[2]));
        s->set_gx(static_cast<float>(r.gyro[0]));
        s->set_gy(static_cast<float>(r.gyro[1]));
        s->set_gz(static_cast<float>(r.gyro[2]));
        link->send(env);
      }
      if (roll.has_value() != imu_known) {
        imu_known = roll.has_value();
        if (imu_known)
          spdlog::info("IMU {}: device roll {:.1f} deg", imu->uri(), *roll);
        else
          spdlog::warn("IMU {}: no roll ({})", imu->uri(),
                       imu->error().empty() ? "gravity along the optical axis" : imu->error());
      }
    }
    ++stats_.frames;
    nlohmann::json j = {{"seq", frame.index}, {"t_us", frame.capture_us - first_us}};
    if (roll) j["roll_deg"] = *roll;
    bool sent = false;
    if (face_mode) {
      // A roaming camera: the largest face, detected upright (compensating the roll).
      if (frame.index % std::max(1, options_.face_every) == 0) {
        const auto found = faces->detect(frame.gray, roll.value_or(0.0));
        const FaceDetection* best = nullptr;
        for (const auto& f : found)
          if (!best || f.box.size.area() > best->box.size.area()) best = &f;
        j["faces"] = found.size();
        if (best) {
          ++stats_.faces;
          v1::Envelope env;
          auto* fo = env.mutable_face_observation();
          fo->set_capture_time_us(frame.capture_us);
          fo->set_x_px(best->box.center.x);
          fo->set_y_px(best->box.center.y);
          fo->set_width_px(best->box.size.width);
          fo->set_height_px(best->box.size.height);
          fo->set_angle_deg(best->box.angle);
          fo->set_roll_deg(static_cast<float>(best->roll_deg));
          sent = link->send(env);
          j["face"] = {best->box.center.x, best->box.center.y, best->box.size.width,
                       best->box.size.height, best->box.angle};
        }
      }
    } else {
      roomcast::motion::MotionResult r = engine.step(roomcast::motion::greyView(frame.gray));
      if (r.valid) ++stats_.valid;
      // With an IMU, rotation comes from gravity: absolute, drift-free, texture-free.
      if (imu && mp.mode == roomcast::motion::MotionMode::Rotation) {
        const std::optional<double> angle = imu->imageAngleRad();
        if (angle) {
          r.dtheta = last_imu_angle ? *angle - *last_imu_angle : 0.0;
          r.theta = *angle;
          r.rotation_level = imu_levels.update(*angle * 180.0 / 3.14159265358979323846);
          if (!r.valid) {  // the rotation is still known without image texture
            r.valid = true;
            r.dx = r.dy = 0.0;
            r.confidence = 1.0;
          }
        }
        last_imu_angle = angle;
      }
      std::uint32_t buttons = 0;
      if (!options_.script.empty())
        buttons = options_.script.at(t_s);
      else if (options_.keys)
        buttons = options_.keys();
      if (buttons != last_buttons)
        spdlog::info("buttons {} -> {} at {:.2f} s", last_buttons, buttons, t_s);
      last_buttons = buttons;

      v1::Envelope env;
      auto* mv = env.mutable_motion_vector();
      mv->set_seq(static_cast<std::uint64_t>(frame.index));
      mv->set_capture_time_us(frame.capture_us);
      mv->set_dx_px(r.valid ? static_cast<float>(r.dx) : 0.0f);
      mv->set_dy_px(r.valid ? static_cast<float>(r.dy) : 0.0f);
      mv->set_dtheta_rad(r.valid ? static_cast<float>(r.dtheta) : 0.0f);
      mv->set_rotation_level(r.rotation_level);
      mv->set_confidence(r.valid ? static_cast<float>(r.confidence) : 0.0f);
      mv->set_buttons(buttons);
      sent = link->send(env);
      j.update({{"valid", r.valid},
                {"dx", mv->dx_px()},
                {"dy", mv->dy_px()},
                {"dtheta", mv->dtheta_rad()},
                {"level", r.rotation_level},
                {"confidence", mv->confidence()},
                {"buttons", buttons}});
    }
    if (dump) {
      j["sent"] = sent;
      if (frame.has_truth) {
        j["true_dx"] = frame.true_dx;
        j["true_dy"] = frame.true_dy;
        j["true_dtheta"] = frame.true_dtheta;
      }
      dump << j.dump() << '\n';
    }
    if (options_.max_frames > 0 && stats_.frames >= options_.max_frames) break;
    have = source->read(frame);
    if (!have && !source->lastError().empty())
      spdlog::info("source {} ended: {}", source->uri(), source->lastError());
  }
  // Let the last vectors reach the editor before closing.
  const auto deadline = std::chrono::steady_clock::now() +
                        std::chrono::milliseconds(static_cast<int>(options_.drain_s * 1e3));
  while (!link->idle() && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  link->stop();
  work.reset();
  io_thread.join();
  source->close();
  stats_.sent = link->framesSent();
  stats_.dropped = link->framesDropped();
  stats_.connections = link->connections();
  if (imu) stats_.imu_readings = imu->readings();
  spdlog::info(
      "stopped after {} frames ({} with {}): {} messages sent, {} dropped, {} connections{}",
      stats_.frames, face_mode ? stats_.faces : stats_.valid, face_mode ? "a face" : "motion",
      stats_.sent, stats_.dropped, stats_.connections,
      imu ? fmt::format(", {} IMU readings", stats_.imu_readings) : std::string());
  if (rc == 3) spdlog::error("the editor refused this handheld: {}", link->failed());
  return rc;
}

}  // namespace roomcast::handheld
