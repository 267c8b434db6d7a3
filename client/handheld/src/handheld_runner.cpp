#include "roomcast/handheld/handheld_runner.hpp"

#include <fstream>
#include <thread>

#include <spdlog/spdlog.h>
#include <nlohmann/json.hpp>

#include "roomcast/common/clock.hpp"
#include "roomcast/handheld/editor_link.hpp"
#include "roomcast/handheld/frame_source.hpp"

namespace roomcast::handheld {

namespace v1 = roomcast::v1;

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

  // The first frame tells the size (a camera may not know it before it streams).
  SourceFrame frame;
  if (!source->read(frame)) {
    spdlog::error("source {} delivered no frame ({}); exiting", source->uri(), source->lastError());
    return 1;
  }
  EditorLinkParams lp;
  lp.host = options_.editor_host;
  lp.port = options_.editor_port;
  lp.hello.set_protocol_version(1);
  lp.hello.set_device_id(options_.device_id);
  lp.hello.set_name(options_.name);
  lp.hello.set_mode(options_.mode);
  lp.hello.set_width_px(static_cast<std::uint32_t>(frame.gray.cols));
  lp.hello.set_height_px(static_cast<std::uint32_t>(frame.gray.rows));
  lp.hello.set_fps(static_cast<float>(source->fps()));
  boost::asio::io_context io;
  auto work = boost::asio::make_work_guard(io);
  auto link = std::make_shared<EditorLink>(io, lp);
  link->start();
  std::thread io_thread([&io] { io.run(); });
  spdlog::info("source {} open: {}x{} at {:.1f} fps, mode {}; streaming to {}:{}", source->uri(),
               frame.gray.cols, frame.gray.rows, source->fps(), options_.mode, options_.editor_host,
               options_.editor_port);

  const std::int64_t first_us = frame.capture_us;
  const double fps = source->fps() > 0 ? source->fps() : 30.0;
  std::uint32_t last_buttons = 0;
  bool have = true;
  while (have && !stop.load()) {
    const roomcast::motion::MotionResult r = engine.step(frame.gray);
    ++stats_.frames;
    if (r.valid) ++stats_.valid;
    // Script time is stream time (frame index / fps), so a script replays identically on a
    // source that runs faster than real time.
    const double t_s = frame.index / fps;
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
    const bool sent = link->send(env);
    if (dump) {
      nlohmann::json j = {{"seq", frame.index},        {"t_us", frame.capture_us - first_us},
                          {"valid", r.valid},          {"dx", mv->dx_px()},
                          {"dy", mv->dy_px()},         {"dtheta", mv->dtheta_rad()},
                          {"level", r.rotation_level}, {"confidence", mv->confidence()},
                          {"buttons", buttons},        {"sent", sent}};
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
  spdlog::info(
      "stopped after {} frames ({} with motion): {} frames sent, {} dropped, {} connections",
      stats_.frames, stats_.valid, stats_.sent, stats_.dropped, stats_.connections);
  return 0;
}

}  // namespace roomcast::handheld
