// roomcast-eval enrol: automatic enrolment (issue 7) measured on the synthetic classroom.
// For every camera the AutoEnroller sees that camera's frames; reported per camera: whether
// and when the front model was found, the overlap (IoU) of its head ellipse with the
// ground-truth head, the true face angle at the front/side/back frames it chose, and the
// tracking success (IoU > 0.5 on frames with the head at least half visible) of the colour
// tracker with the automatic models against the same tracker with models enrolled from the
// ground truth (roomcast-enroll --groundtruth). With --video, the enroller runs on a clip
// (e.g. Debian's Megamind.avi) and reports the views it captured.
#include <cmath>
#include <iostream>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>
#include <opencv2/videoio.hpp>

#include "eval_enrolment.hpp"
#include "eval_registry.hpp"
#include "roomcast/common/log.hpp"
#include "roomcast/common/room_config.hpp"
#include "roomcast/common/synthetic_scene.hpp"
#include "roomcast/tracking/auto_enrolment.hpp"
#include "roomcast/tracking/model_io.hpp"

namespace {

using roomcast::tracking::Ellipse;
using roomcast::tracking::TargetModel;
using roomcast::tracking::Tracker;

double iouOf(const Ellipse& a, const Ellipse& b) {
  const cv::Rect2d ra(a.x - a.hx, a.y - a.hy, 2 * a.hx, 2 * a.hy);
  const cv::Rect2d rb(b.x - b.hx, b.y - b.hy, 2 * b.hx, 2 * b.hy);
  const double inter = (ra & rb).area();
  const double uni = ra.area() + rb.area() - inter;
  return uni > 0 ? inter / uni : 0.0;
}

// Fraction of frames (head >= half visible) where the tracker's E[S] overlaps the truth.
double trackingSuccess(const roomcast::SyntheticScene& scene, int cam, int frames,
                       const Tracker::Params& params, const std::vector<TargetModel>& models) {
  auto tracker = Tracker::create(params, models);
  int counted = 0, ok = 0;
  cv::Mat img;
  for (int i = 0; i < frames; ++i) {
    scene.render(i, cam, img);
    const auto r = tracker->update(img);
    const auto& ct = scene.truth(i).cameras[static_cast<std::size_t>(cam)];
    if (!std::isfinite(ct.x_px) || ct.visible_fraction < 0.5) continue;
    ++counted;
    if (r.status == roomcast::tracking::TrackStatus::Tracking &&
        iouOf(r.estimate.ellipse(), {ct.x_px, ct.y_px, ct.hx_px, ct.hy_px}) > 0.5)
      ++ok;
  }
  return counted ? static_cast<double>(ok) / counted : 0.0;
}

int runScene(const std::string& config, std::uint64_t seed, int max_frames, bool json,
             const std::string& only) {
  const roomcast::RoomConfig room = roomcast::loadRoomConfig(config);
  const roomcast::SyntheticScene scene(room, seed);
  const Tracker::Params params = roomcast::tracking::paramsFromSection(room.tracker);
  const int frames = static_cast<int>(
      max_frames > 0 ? std::min<std::int64_t>(max_frames, scene.frameCount()) : scene.frameCount());
  std::vector<roomcast::SceneTruth> truth;
  for (int i = 0; i < frames; ++i) truth.push_back(scene.truth(i));
  nlohmann::json out = {{"scene", config}, {"seed", seed}, {"frames", frames}};
  nlohmann::json cams = nlohmann::json::object();
  for (std::size_t c = 0; c < scene.cameras().size(); ++c) {
    const int ci = static_cast<int>(c);
    const std::string id = scene.cameras()[c].id;
    if (!only.empty() && id != only) continue;
    roomcast::tracking::AutoEnroller enroller({}, params);
    cv::Mat img;
    for (int i = 0; i < frames; ++i) {
      scene.render(i, ci, img);
      enroller.feed(img);
    }
    nlohmann::json cj = {{"front_found", enroller.hasFront()}};
    nlohmann::json views = nlohmann::json::array();
    for (const auto& v : enroller.views()) {
      const auto& ct = truth[static_cast<std::size_t>(v.frame)].cameras[c];
      views.push_back({{"view", v.view},
                       {"frame", v.frame},
                       {"true_face_angle_deg", ct.face_angle_deg},
                       {"iou_with_truth", iouOf(v.ellipse, {ct.x_px, ct.y_px, ct.hx_px, ct.hy_px})},
                       {"front_rho", v.front_rho},
                       {"ellipse", {v.ellipse.x, v.ellipse.y, v.ellipse.hx, v.ellipse.hy}},
                       {"true_ellipse", {ct.x_px, ct.y_px, ct.hx_px, ct.hy_px}}});
    }
    cj["views"] = views;
    cj["front_level"] = enroller.frontLevel();
    // The reference: the same tracker with models enrolled from the ground truth.
    const std::vector<TargetModel> gt_models =
        roomcast::eval::modelsOf(roomcast::eval::enrolFromTruth(scene, truth, ci, params.layout));
    if (enroller.hasFront())
      cj["success_auto_models"] = trackingSuccess(scene, ci, frames, params, enroller.models());
    if (!gt_models.empty())
      cj["success_groundtruth_models"] = trackingSuccess(scene, ci, frames, params, gt_models);
    cams[id] = cj;
  }
  out["cameras"] = cams;
  if (json) {
    std::cout << out.dump(2) << "\n";
    return 0;
  }
  for (auto& [id, cj] : cams.items()) {
    std::printf("%s: front %s", id.c_str(), cj["front_found"].get<bool>() ? "found" : "NOT found");
    for (auto& v : cj["views"])
      std::printf("; %s frame %ld (true face angle %.0f deg, IoU %.2f)",
                  v["view"].get<std::string>().c_str(), v["frame"].get<long>(),
                  v["true_face_angle_deg"].get<double>(), v["iou_with_truth"].get<double>());
    if (cj.contains("success_auto_models"))
      std::printf("; success auto %.3f", cj["success_auto_models"].get<double>());
    if (cj.contains("success_groundtruth_models"))
      std::printf(" vs ground-truth models %.3f", cj["success_groundtruth_models"].get<double>());
    std::printf("\n");
  }
  return 0;
}

int runVideo(const std::string& path, int max_frames, bool json) {
  cv::VideoCapture cap(path);
  if (!cap.isOpened()) {
    std::cerr << "roomcast-eval enrol: cannot open " << path << "\n";
    return 2;
  }
  roomcast::tracking::AutoEnroller enroller({}, Tracker::Params{});
  cv::Mat img;
  while ((max_frames <= 0 || enroller.frames() < max_frames) && cap.read(img)) enroller.feed(img);
  nlohmann::json out = {{"video", path},
                        {"frames", enroller.frames()},
                        {"front_found", enroller.hasFront()},
                        {"front_level", enroller.frontLevel()}};
  nlohmann::json views = nlohmann::json::array();
  for (const auto& v : enroller.views())
    views.push_back({{"view", v.view},
                     {"frame", v.frame},
                     {"ellipse", {v.ellipse.x, v.ellipse.y, v.ellipse.hx, v.ellipse.hy}},
                     {"front_rho", v.front_rho}});
  out["views"] = views;
  if (enroller.trackerStatus())
    out["tracker_status_at_end"] = roomcast::tracking::toString(*enroller.trackerStatus());
  std::cout << (json ? out.dump(2) : out.dump()) << "\n";
  return enroller.hasFront() ? 0 : 1;
}

roomcast::eval::Registrar registrar(
    "enrol",
    "automatic enrolment from a detected face: synthetic classroom (--scene) or a clip (--video)",
    [](CLI::App& app) -> roomcast::eval::Runner {
      auto scene = std::make_shared<std::string>();
      auto video = std::make_shared<std::string>();
      auto seed = std::make_shared<std::uint64_t>(1);
      auto frames = std::make_shared<int>(0);
      auto json = std::make_shared<bool>(false);
      auto camera = std::make_shared<std::string>();
      app.add_option("--camera", *camera, "--scene: only this camera");
      auto* o_scene = app.add_option("--scene", *scene, "room file of the synthetic classroom")
                          ->check(CLI::ExistingFile);
      auto* o_video =
          app.add_option("--video", *video, "a clip (e.g. Megamind.avi)")->check(CLI::ExistingFile);
      o_scene->excludes(o_video);
      app.add_option("--seed", *seed, "scene seed")->capture_default_str();
      app.add_option("--frames", *frames, "at most this many frames (0 = all)")
          ->capture_default_str();
      app.add_flag("--json", *json, "print one JSON object");
      return [=]() -> int {
        if (scene->empty() && video->empty()) {
          std::cerr << "roomcast-eval enrol: give --scene ROOM.yaml or --video CLIP\n";
          return 2;
        }
        return scene->empty() ? runVideo(*video, *frames, *json)
                              : runScene(*scene, *seed, *frames, *json, *camera);
      };
    });

}  // namespace
