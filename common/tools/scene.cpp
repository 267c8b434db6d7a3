// roomcast-scene: renders the synthetic classroom of a room file into one MJPEG video per
// camera (DIR/<camera-id>.avi), the cameras' calibration files (DIR/<camera-id>.yml, the
// same OpenCV YAML real calibrations use) and the ground truth (DIR/groundtruth.jsonl, one
// JSON object per frame).

#include <chrono>
#include <filesystem>
#include <fstream>
#include <iostream>

#include <CLI/CLI.hpp>
#include <opencv2/videoio.hpp>

#include "roomcast/common/camera.hpp"
#include "roomcast/common/log.hpp"
#include "roomcast/common/room_config.hpp"
#include "roomcast/common/synthetic_scene.hpp"
#include "roomcast/common/yaml_reader.hpp"

int main(int argc, char** argv) {
  CLI::App app{
      "Render the synthetic classroom: one MJPEG video and calibration file per camera, "
      "and per-frame ground truth"};
  std::string config_path;
  std::uint64_t seed = 1;
  long frames = -1;
  std::string out_dir;
  std::string log_level = "info";
  app.add_option("--config", config_path, "room file (YAML)")->required()->check(CLI::ExistingFile);
  app.add_option("--seed", seed, "random seed (same seed, same pixels)");
  app.add_option("--frames", frames, "frames to render (default: the scene's duration_s * fps)")
      ->check(CLI::Range(1L, 10000000L));
  app.add_option("--out", out_dir, "output folder (created if missing)")->required();
  app.add_option("--log-level", log_level, "trace, debug, info, warn, error, off");
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::cerr << "roomcast-scene: " << e.what() << " (see --help)\n";
    return 2;
  }
  roomcast::initLogging("roomcast-scene", log_level);

  roomcast::RoomConfig room;
  try {
    room = roomcast::loadRoomConfig(config_path);
  } catch (const roomcast::ConfigError& e) {
    std::cerr << "roomcast-scene: " << e.what() << "\n";
    return 2;
  }

  try {
    std::filesystem::create_directories(out_dir);
    const auto started = std::chrono::steady_clock::now();
    roomcast::SyntheticScene scene(room, seed);
    const auto& cameras = scene.cameras();
    if (frames < 0) frames = static_cast<long>(scene.frameCount());
    spdlog::info("Scene of '{}' ready with {} cameras (seed {}), rendering {} frames to {}",
                 room.name, cameras.size(), seed, frames, out_dir);

    std::vector<cv::VideoWriter> writers;
    for (const auto& cam : cameras) {
      const std::string calib = (std::filesystem::path(out_dir) / (cam.id + ".yml")).string();
      roomcast::saveCamera(cam, calib);
      spdlog::info("Wrote calibration of {} to {}", cam.id, calib);
      const std::string video = (std::filesystem::path(out_dir) / (cam.id + ".avi")).string();
      cv::VideoWriter w(video, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), scene.fps(),
                        cam.image_size);
      if (!w.isOpened()) {
        spdlog::error("Cannot open MJPEG writer for {}, giving up", video);
        return 1;
      }
      writers.push_back(std::move(w));
    }
    const std::string truth_path = (std::filesystem::path(out_dir) / "groundtruth.jsonl").string();
    std::ofstream truth_file(truth_path);
    if (!truth_file) {
      spdlog::error("Cannot write {}, giving up", truth_path);
      return 1;
    }

    cv::Mat image;
    for (long f = 0; f < frames; ++f) {
      for (std::size_t c = 0; c < cameras.size(); ++c) {
        scene.render(f, static_cast<int>(c), image);
        writers[c].write(image);
      }
      truth_file << roomcast::truthToJson(scene.truth(f)) << '\n';
      if ((f + 1) % 300 == 0) spdlog::debug("Rendered {} of {} frames", f + 1, frames);
    }
    truth_file.close();
    for (auto& w : writers) w.release();
    const double secs =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
    spdlog::info(
        "Rendered {} frames x {} cameras in {:.1f} s; videos, calibrations and {} are in {}",
        frames, cameras.size(), secs, "groundtruth.jsonl", out_dir);
  } catch (const std::exception& e) {
    spdlog::error("Rendering failed: {}", e.what());
    return 1;
  }
  return 0;
}
