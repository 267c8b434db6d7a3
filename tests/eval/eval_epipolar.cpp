// roomcast-eval epipolar: how well independently tracking cameras agree with the geometry,
// on real calibrated footage. One real worker (roomcast::worker::Worker, a file source,
// standalone: no editor, so no epipolar hints pull the trackers) per video, all tracking
// the same target-model file; then for every frame number where two cameras track, the
// distance of camera A's tracked head centre from the epipolar line of camera B's (both
// undistorted, in A's ideal pixels). Reported per camera (median over the other cameras and
// the frames) and overall, with the tracking fraction and the median head size, so the
// pixels can be read against the head (and the calibration's own ~10-35 px).
//
// Made for the Pose2Sim demo (../shared/data/multicam/pose2sim_demo_singleperson: videos/
// camNN.mp4, calibration imported with `roomcast-calibrate import`, the person enrolled
// from one view with `roomcast-enroll`); tests/integration/editor_multicam_epipolar.sh
// runs it. Frames are paired by number: the videos are not guaranteed to be synchronous,
// so a frame offset shows as distance (--max-offset reports the medians of shifted pairings).
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <nlohmann/json.hpp>

#include "eval_registry.hpp"
#include "eval_stats.hpp"
#include "roomcast/common/camera.hpp"
#include "roomcast/common/room_config.hpp"
#include "roomcast/tracking/model_file.hpp"
#include "roomcast/tracking/model_io.hpp"
#include "roomcast/worker/capture_source.hpp"
#include "roomcast/worker/worker.hpp"

namespace {

using roomcast::eval::median;
using roomcast::eval::percentile;

namespace fs = std::filesystem;
using nlohmann::json;

struct Options {
  std::string videos;        // folder of <id>.<ext> videos (or the Pose2Sim folder: videos/)
  std::string calibrations;  // folder of <id>.yml camera files
  std::string models;        // target-model file
  std::string config = "config/classroom.yaml";  // its tracker: section
  std::vector<std::string> cameras;              // default: every video with a calibration
  int max_offset = 0;
  bool json_out = false;
};

struct Row {
  bool tracking = false;
  cv::Point2d px;
  double hy = 0;
};

// The videos of the run: <id> -> path, for every video whose id has a calibration file.
std::map<std::string, std::string> findVideos(const Options& opt) {
  fs::path dir = opt.videos;
  if (fs::is_directory(dir / "videos")) dir /= "videos";
  if (!fs::is_directory(dir)) throw std::runtime_error(opt.videos + ": not a folder");
  std::map<std::string, std::string> out;
  for (const auto& e : fs::directory_iterator(dir)) {
    if (!e.is_regular_file()) continue;
    const std::string ext = e.path().extension().string();
    if (ext != ".mp4" && ext != ".avi" && ext != ".mkv" && ext != ".mov") continue;
    const std::string id = e.path().stem().string();
    if (!opt.cameras.empty() &&
        std::find(opt.cameras.begin(), opt.cameras.end(), id) == opt.cameras.end())
      continue;
    if (!fs::is_regular_file(fs::path(opt.calibrations) / (id + ".yml"))) {
      spdlog::warn("Video {} has no calibration {}/{}.yml: left out", e.path().string(),
                   opt.calibrations, id);
      continue;
    }
    out[id] = e.path().string();
  }
  if (out.size() < 2)
    throw std::runtime_error(fmt::format("{}: fewer than two videos with a calibration in {}",
                                         dir.string(), opt.calibrations));
  return out;
}

// Runs one standalone worker per video (in parallel, lossless: a file source that is not
// paced waits for the tracker) and reads back its report file: seq -> row.
std::map<std::string, std::map<std::int64_t, Row>> track(
    const std::map<std::string, std::string>& videos, const Options& opt, const fs::path& tmp) {
  const roomcast::RoomConfig room = roomcast::loadRoomConfig(opt.config);
  const auto params = roomcast::tracking::paramsFromSection(room.tracker);
  const auto models = roomcast::tracking::loadModelFile(opt.models);
  std::vector<std::unique_ptr<roomcast::worker::Worker>> workers;
  std::map<std::string, std::string> report_files;
  for (const auto& [id, path] : videos) {
    roomcast::worker::WorkerOptions wo;
    wo.camera_id = id;
    wo.tracker_params = params;
    wo.local_models = models;
    wo.report_file = (tmp / (id + ".jsonl")).string();
    report_files[id] = wo.report_file;
    std::string error;
    const std::string uri = "file:" + path + "?realtime=0";
    auto source = roomcast::worker::createCaptureSource(uri, error);
    if (!source) throw std::runtime_error(uri + ": " + error);
    if (source->open() < 0) throw std::runtime_error(uri + ": " + source->offlineReason());
    workers.push_back(std::make_unique<roomcast::worker::Worker>(wo, std::move(source)));
  }
  for (auto& w : workers) w->start();
  for (auto& w : workers) w->wait();
  for (auto& w : workers) w->stop();
  std::map<std::string, std::map<std::int64_t, Row>> out;
  for (const auto& [id, file] : report_files) {
    std::ifstream in(file);
    std::string line;
    while (std::getline(in, line)) {
      const json j = json::parse(line);
      Row r;
      r.tracking = j.at("status") == "tracking";
      r.px = {j.at("x").get<double>(), j.at("y").get<double>()};
      r.hy = j.at("hy").get<double>();
      out[id][j.at("seq").get<std::int64_t>()] = r;
    }
  }
  return out;
}

int run(const Options& opt) {
  const auto videos = findVideos(opt);
  std::map<std::string, roomcast::CameraModel> cams;
  for (const auto& [id, path] : videos)
    cams[id] = roomcast::loadCamera((fs::path(opt.calibrations) / (id + ".yml")).string(), id);
  const fs::path tmp =
      fs::temp_directory_path() / fmt::format("roomcast-eval-epipolar-{}", ::getpid());
  fs::create_directories(tmp);
  std::map<std::string, std::map<std::int64_t, Row>> rows;
  try {
    rows = track(videos, opt, tmp);
  } catch (...) {
    fs::remove_all(tmp);
    throw;
  }
  fs::remove_all(tmp);

  // Distance of A's point from the line of B's point at frame k + offset, in A's ideal image.
  auto distances = [&](const std::string& a, int offset) {
    std::vector<double> d;
    const auto& ra = rows[a];
    for (const auto& [k, row_a] : ra) {
      if (!row_a.tracking) continue;
      const cv::Point2d ideal_a = cams.at(a).undistortPixel(row_a.px);
      for (const auto& [b, rb] : rows) {
        if (b == a) continue;
        const auto it = rb.find(k + offset);
        if (it == rb.end() || !it->second.tracking) continue;
        const roomcast::Line2d line = roomcast::epipolarLine(cams.at(b), cams.at(a), it->second.px);
        d.push_back(roomcast::pointLineDistance(line, ideal_a));
      }
    }
    return d;
  };

  json j;
  j["videos"] = opt.videos;
  j["calibrations"] = opt.calibrations;
  j["models"] = opt.models;
  json per = json::object();
  std::vector<double> all;
  for (const auto& [id, path] : videos) {
    const auto& r = rows[id];
    std::vector<double> hy;
    std::size_t tracking = 0;
    for (const auto& [k, row] : r)
      if (row.tracking) {
        ++tracking;
        hy.push_back(row.hy);
      }
    const std::vector<double> d = distances(id, 0);
    all.insert(all.end(), d.begin(), d.end());
    per[id] = {{"frames", r.size()},
               {"tracking_fraction",
                r.empty() ? 0.0 : static_cast<double>(tracking) / static_cast<double>(r.size())},
               {"head_hy_px_median", median(hy)},
               {"pairs", d.size()},
               {"epipolar_px_median", median(d)},
               {"epipolar_px_p90", percentile(d, 90)}};
  }
  j["cameras"] = per;
  j["pairs"] = all.size();
  j["epipolar_px_median"] = median(all);
  j["epipolar_px_p90"] = percentile(all, 90);
  if (opt.max_offset > 0) {
    // B's frame k + offset paired with A's frame k, over all ordered pairs (A, B).
    json shifted = json::array();
    for (int o = -opt.max_offset; o <= opt.max_offset; ++o) {
      std::vector<double> d;
      for (const auto& [id, path] : videos) {
        const auto v = distances(id, o);
        d.insert(d.end(), v.begin(), v.end());
      }
      shifted.push_back({{"offset_frames", o}, {"pairs", d.size()}, {"median_px", median(d)}});
    }
    j["epipolar_px_median_by_offset"] = shifted;
  }

  if (opt.json_out) {
    std::cout << j.dump() << "\n";
    return 0;
  }
  std::cout << fmt::format("epipolar agreement of {} independently tracking cameras ({})\n",
                           videos.size(), opt.videos);
  for (const auto& [id, c] : per.items())
    std::cout << fmt::format(
        "  {:8} tracking {:5.3f} of {:4} frames, head hy {:6.1f} px, {:4} pairs: median {:7.1f} "
        "px, p90 {:7.1f} px\n",
        id, c["tracking_fraction"].get<double>(), c["frames"].get<std::size_t>(),
        c["head_hy_px_median"].get<double>(), c["pairs"].get<std::size_t>(),
        c["epipolar_px_median"].get<double>(), c["epipolar_px_p90"].get<double>());
  std::cout << fmt::format("  all      {} pairs: median {:.1f} px, p90 {:.1f} px\n", all.size(),
                           j["epipolar_px_median"].get<double>(),
                           j["epipolar_px_p90"].get<double>());
  if (j.contains("epipolar_px_median_by_offset"))
    for (const auto& o : j["epipolar_px_median_by_offset"])
      std::cout << fmt::format("  offset {:>3} frames: {:4} pairs, median {:.1f} px\n",
                               o["offset_frames"].get<int>(), o["pairs"].get<std::size_t>(),
                               o["median_px"].get<double>());
  return 0;
}

const roomcast::eval::Registrar registrar(
    "epipolar",
    "real calibrated videos: one standalone worker per video, distance of each camera's tracked "
    "head from the epipolar lines of the others (median px)",
    [](CLI::App& app) -> roomcast::eval::Runner {
      auto opt = std::make_shared<Options>();
      app.add_option("--multicam,--videos", opt->videos,
                     "folder of <camera id>.mp4 videos (or one with a videos/ folder)")
          ->required();
      app.add_option("--calibrations", opt->calibrations,
                     "folder of <camera id>.yml camera files (roomcast-calibrate import)")
          ->required()
          ->check(CLI::ExistingDirectory);
      app.add_option("--models", opt->models, "target-model file (roomcast-enroll)")
          ->required()
          ->check(CLI::ExistingFile);
      app.add_option("--config", opt->config, "room file whose tracker: section is used")
          ->check(CLI::ExistingFile)
          ->capture_default_str();
      app.add_option("--camera", opt->cameras, "only these camera ids (repeat)");
      app.add_option("--max-offset", opt->max_offset,
                     "also report the median with frame offsets up to this between cameras")
          ->check(CLI::Range(0, 30));
      app.add_flag("--json", opt->json_out, "one JSON object on stdout");
      return [opt] { return run(*opt); };
    });

}  // namespace
