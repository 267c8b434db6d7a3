// roomcast-enroll: writes a target-model file (OpenCV FileStorage YAML) from frames and
// ellipses given on the command line, or from the synthetic classroom's ground truth.
//   roomcast-enroll --video clip.avi --frame 0 --ellipse 320,180,22,28 --view front
//                   [--frame 40 --ellipse ... --view side ...] -o person.yml
//   roomcast-enroll --groundtruth DIR/groundtruth.jsonl --camera cam2 -o person.yml
//   roomcast-enroll --auto --video clip.avi -o person.yml   (front from a detected face,
//                   side and back captured as the tracked person turns away; from a high
//                   camera without a face large enough, from the one moving person the HOG
//                   people detector finds, or why not)
// Several entries with the same view are averaged into one model.
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>

#include <CLI/CLI.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include "roomcast/common/log.hpp"
#include "roomcast/common/room_config.hpp"
#include "roomcast/common/scene_enrolment.hpp"
#include "roomcast/common/synthetic_scene.hpp"
#include "roomcast/tracking/auto_enrolment.hpp"
#include "roomcast/tracking/model_file.hpp"
#include "roomcast/tracking/model_io.hpp"
#include "roomcast/tracking/person_finder.hpp"

namespace {

using roomcast::tracking::Ellipse;
using roomcast::tracking::TargetModel;

struct Entry {
  long frame;
  Ellipse ellipse;
  std::string view;
};

// Frames of a video (or a still image when `video` is an image file), read in order.
class FrameReader {
 public:
  explicit FrameReader(const std::string& path) : path_(path) {
    still_ = cv::imread(path, cv::IMREAD_COLOR);
    if (still_.empty() && !cap_.open(path)) throw std::runtime_error(path + ": cannot open video");
  }
  cv::Mat at(long frame) {
    if (!still_.empty()) return still_;
    if (frame < next_) {
      cap_.set(cv::CAP_PROP_POS_FRAMES, 0);
      next_ = 0;
    }
    cv::Mat img;
    while (next_ <= frame) {
      if (!cap_.read(img))
        throw std::runtime_error(path_ + ": has no frame " + std::to_string(frame));
      ++next_;
    }
    return img;
  }

 private:
  std::string path_;
  cv::VideoCapture cap_;
  cv::Mat still_;
  long next_ = 0;
};

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"roomcast-enroll: write a target-model file (front/side/back colour histograms)"};
  std::string video, groundtruth, camera, out, log_level = "info", room_file;
  std::vector<long> frames;
  std::vector<std::string> ellipses, views;
  int bins = 8;
  bool autom = false;
  long max_frames = 0;
  std::string color_space = "bgr";
  app.add_option("--video", video, "video file (or one image) to enrol from");
  app.add_option("--frame", frames, "frame index (repeat, one per --ellipse)")->take_all();
  app.add_option("--ellipse", ellipses, "x,y,hx,hy of the head in that frame (pixels)")->take_all();
  app.add_option("--view", views, "view of that entry: front, side, back, ...")->take_all();
  app.add_option("--groundtruth", groundtruth, "synthetic classroom groundtruth.jsonl")
      ->check(CLI::ExistingFile);
  app.add_option("--camera", camera, "camera id for --groundtruth (its video is DIR/<id>.avi)");
  app.add_option("--config", room_file,
                 "room file: take bins_per_channel and color_space from its tracker: section")
      ->check(CLI::ExistingFile);
  app.add_option("--bins", bins, "bins per channel (when no --config)")
      ->check(CLI::Range(2, 64))
      ->capture_default_str();
  app.add_option("--color-space", color_space, "bgr or hsv (when no --config)")
      ->check(CLI::IsMember({"bgr", "hsv"}))
      ->capture_default_str();
  app.add_flag("--auto", autom,
               "automatic: front model from a detected frontal face, side and back as the "
               "tracked person turns away; without a face of 24 px (a high camera), the one "
               "moving person the HOG people detector finds, or why not (needs --video)");
  app.add_option("--max-frames", max_frames, "--auto: read at most this many frames (0 = all)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("-o,--output", out, "target-model file to write")->required();
  app.add_option("--log-level", log_level, "trace, debug, info, warn, error, off");
  CLI11_PARSE(app, argc, argv);
  roomcast::initLogging("roomcast-enroll", log_level);

  auto misuse = [](const std::string& what) {
    std::cerr << "roomcast-enroll: " << what << "\n";
    return 2;
  };
  roomcast::tracking::HistogramLayout layout;
  roomcast::tracking::Tracker::Params tracker_params;
  try {
    if (!room_file.empty()) {
      const auto room = roomcast::loadRoomConfig(room_file);
      tracker_params = roomcast::tracking::paramsFromSection(room.tracker);
      layout = tracker_params.layout;
    } else {
      layout.bins_c0 = layout.bins_c1 = layout.bins_c2 = bins;
      roomcast::tracking::parseColorSpace(color_space, layout.color_space);
    }
  } catch (const roomcast::ConfigError& e) {
    return misuse(e.what());
  }

  if (autom) {
    if (video.empty()) return misuse("--auto needs --video");
    if (!groundtruth.empty() || !ellipses.empty())
      return misuse("--auto excludes --groundtruth and --frame/--ellipse");
    tracker_params.layout = layout;
    try {
      cv::VideoCapture cap;
      cv::Mat still = cv::imread(video, cv::IMREAD_COLOR);
      if (still.empty() && !cap.open(video)) return misuse(video + ": cannot open video");
      roomcast::tracking::AutoEnrolParams enrol_params;
      if (const double fps = cap.isOpened() ? cap.get(cv::CAP_PROP_FPS) : 0.0; fps > 0)
        enrol_params.fps = fps;  // the enroller's timings are in seconds of the clip
      roomcast::tracking::AutoEnroller enroller(enrol_params, tracker_params);
      // A high camera's faces are too small: the one moving person, found alongside.
      roomcast::tracking::PersonFinder finder;
      std::vector<TargetModel> person;  // one model per sighting, at its frame
      std::size_t views = 0;
      cv::Mat img;
      while (max_frames == 0 || enroller.frames() < max_frames) {
        if (!still.empty()) {
          if (enroller.frames() > 0) break;
          img = still;
        } else if (!cap.read(img)) {
          break;
        }
        const long index = enroller.frames();
        enroller.feed(img);
        if (!enroller.hasFront()) {
          const std::size_t before = finder.sightings().size();
          finder.feed(img, static_cast<double>(index) / enrol_params.fps);
          if (finder.sightings().size() > before) {
            TargetModel m;
            if (roomcast::tracking::makeTargetModel("front", img, finder.sightings().back().head,
                                                    layout, m))
              person.push_back(std::move(m));
          }
        }
        for (; views < enroller.views().size(); ++views) {
          const auto& v = enroller.views()[views];
          spdlog::info(
              "Enrolled view {} from frame {} (ellipse {:.0f},{:.0f} {:.0f}x{:.0f}, front rho "
              "{:.3f} of {:.3f})",
              v.view, v.frame, v.ellipse.x, v.ellipse.y, v.ellipse.hx, v.ellipse.hy, v.front_rho,
              enroller.frontLevel());
        }
      }
      if (!enroller.hasFront()) {
        const auto found = finder.result();
        if (!found.found || person.empty()) {
          std::cerr << "roomcast-enroll: no frontal face of at least 24 px in " << enroller.frames()
                    << " frames of " << video << ", and no person to enrol instead: " << found.why
                    << "\n";
          return 1;
        }
        // The person's orientation is unknown: the model is named front (the director's
        // view); the editor's cameras learn their own views from it (learning:).
        const std::vector<TargetModel> models{roomcast::tracking::averageModels(person)};
        roomcast::tracking::saveModelFile(out, models);
        std::string frames;
        for (const auto& s : found.sightings)
          frames += (frames.empty() ? "" : ", ") + std::to_string(s.frame);
        spdlog::info(
            "No frontal face of at least 24 px in {} frames; enrolled the one moving person the "
            "people detector found in frames {} (head {:.0f},{:.0f} {:.0f}x{:.0f} in the last): "
            "wrote 1 target model (front; {}) to {}",
            enroller.frames(), frames, found.sightings.back().head.x, found.sightings.back().head.y,
            found.sightings.back().head.hx, found.sightings.back().head.hy, layout.describe(), out);
        return 0;
      }
      roomcast::tracking::saveModelFile(out, enroller.models());
      std::string names;
      for (const auto& m : enroller.models()) names += (names.empty() ? "" : ", ") + m.view;
      spdlog::info("Wrote {} target models ({}; {}) from {} frames to {}", enroller.models().size(),
                   names, layout.describe(), enroller.frames(), out);
    } catch (const std::exception& e) {
      std::cerr << "roomcast-enroll: " << e.what() << "\n";
      return 1;
    }
    return 0;
  }

  std::vector<Entry> entries;
  if (!groundtruth.empty()) {
    if (camera.empty()) return misuse("--groundtruth needs --camera");
    if (!frames.empty() || !ellipses.empty())
      return misuse("--groundtruth excludes --frame/--ellipse");
    std::vector<roomcast::SceneTruth> truth;
    std::ifstream in(groundtruth);
    std::string line;
    int camera_index = -1;
    try {
      while (std::getline(in, line)) {
        if (line.empty()) continue;
        truth.push_back(roomcast::truthFromJson(line));
      }
    } catch (const std::exception& e) {
      return misuse(groundtruth + ": line " + std::to_string(truth.size() + 1) + ": " + e.what());
    }
    if (truth.empty()) return misuse(groundtruth + ": no frames");
    for (std::size_t i = 0; i < truth.front().cameras.size(); ++i)
      if (truth.front().cameras[i].camera_id == camera) camera_index = static_cast<int>(i);
    if (camera_index < 0) return misuse(groundtruth + ": no camera '" + camera + "'");
    if (video.empty())
      video = (std::filesystem::path(groundtruth).parent_path() / (camera + ".avi")).string();
    for (const auto& f : roomcast::chooseEnrolmentFrames(truth, camera_index)) {
      spdlog::info("Enrolling view {} of camera {} from frame {} (face angle {:.0f} deg)", f.view,
                   camera, f.frame, f.face_angle_deg);
      entries.push_back({static_cast<long>(f.frame), {f.x_px, f.y_px, f.hx_px, f.hy_px}, f.view});
    }
    if (entries.empty()) return misuse("camera " + camera + " never sees the whole head");
  } else {
    if (video.empty())
      return misuse("give --video with --frame/--ellipse/--view, or --groundtruth");
    if (ellipses.empty()) return misuse("give at least one --ellipse");
    if (frames.size() != ellipses.size() || views.size() != ellipses.size())
      return misuse("give one --frame and one --view per --ellipse");
    for (std::size_t i = 0; i < ellipses.size(); ++i) {
      Ellipse e;
      if (!roomcast::tracking::parseEllipse(ellipses[i], e))
        return misuse("--ellipse '" + ellipses[i] + "': expected x,y,hx,hy with axes >= 1");
      if (frames[i] < 0) return misuse("--frame must be >= 0");
      entries.push_back({frames[i], e, views[i]});
    }
  }

  try {
    FrameReader reader(video);
    std::map<std::string, std::vector<TargetModel>> by_view;
    std::vector<std::string> order;
    for (const auto& en : entries) {
      const cv::Mat img = reader.at(en.frame);
      TargetModel m;
      if (!roomcast::tracking::makeTargetModel(en.view, img, en.ellipse, layout, m)) {
        std::cerr << "roomcast-enroll: the ellipse of frame " << en.frame
                  << " is outside the image\n";
        return 2;
      }
      if (!by_view.count(en.view)) order.push_back(en.view);
      by_view[en.view].push_back(std::move(m));
    }
    std::vector<TargetModel> models;
    for (const auto& v : order) models.push_back(roomcast::tracking::averageModels(by_view[v]));
    roomcast::tracking::saveModelFile(out, models);
    spdlog::info("Wrote {} target models ({}) to {}", models.size(), layout.describe(), out);
  } catch (const std::exception& e) {
    std::cerr << "roomcast-enroll: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
