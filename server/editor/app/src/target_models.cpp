#include "roomcast/editor_app/target_models.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <stdexcept>

#include <spdlog/spdlog.h>

#include "roomcast/common/synthetic_scene.hpp"
#include "roomcast/tracking/model_file.hpp"
#include "roomcast/tracking/model_io.hpp"
#include "roomcast/tracking/target_model.hpp"

namespace roomcast::editor_app {

namespace tracking = roomcast::tracking;

bool isSyntheticRoom(const RoomConfig& room) {
  if (room.cameras.empty()) return false;
  for (const auto& c : room.cameras)
    if (!c.pose || !c.calibration.empty()) return false;
  return true;
}

std::vector<v1::TargetModel> enrolFromSyntheticScene(const RoomConfig& room, std::uint64_t seed,
                                                     int per_view, int camera_index) {
  const SyntheticScene scene(room, seed);
  const tracking::HistogramLayout layout = tracking::paramsFromSection(room.tracker).layout;
  // Views by the angle between the face's direction and the camera (0 = frontal).
  struct View {
    const char* name;
    double min_deg, max_deg;
  };
  const View views[] = {{"front", 0, 20}, {"side", 75, 105}, {"back", 160, 180}};
  std::map<std::string, std::vector<tracking::TargetModel>> enrolled;
  cv::Mat image;
  const std::int64_t frames = scene.frameCount();
  const std::int64_t step = std::max<std::int64_t>(1, frames / 200);
  for (std::int64_t f = 0; f < frames; f += step) {
    const SceneTruth truth = scene.truth(f);
    for (std::size_t ci = 0; ci < truth.cameras.size(); ++ci) {
      if (camera_index >= 0 && static_cast<int>(ci) != camera_index) continue;
      const CameraTruth& ct = truth.cameras[ci];
      if (ct.visible_fraction < 0.98 || ct.hx_px < 6 || ct.hy_px < 6) continue;
      for (const auto& v : views) {
        if (ct.face_angle_deg < v.min_deg || ct.face_angle_deg > v.max_deg) continue;
        if (std::string(v.name) == "front" && !ct.face_visible) continue;
        auto& list = enrolled[v.name];
        if (static_cast<int>(list.size()) >= per_view) continue;
        scene.render(f, static_cast<int>(ci), image);
        tracking::TargetModel m;
        if (tracking::makeTargetModel(
                v.name, image, tracking::Ellipse{ct.x_px, ct.y_px, ct.hx_px, ct.hy_px}, layout, m))
          list.push_back(std::move(m));
      }
    }
  }
  std::vector<v1::TargetModel> out;
  for (const auto& v : views) {
    auto it = enrolled.find(v.name);
    if (it == enrolled.end() || it->second.empty()) continue;
    out.push_back(tracking::toProto(tracking::averageModels(it->second)));
  }
  return out;
}

std::string learntModelPath(const std::string& models_file, const std::string& camera) {
  if (models_file.empty()) return "";
  const std::filesystem::path p(models_file);
  std::filesystem::path out = p;
  out.replace_filename(p.stem().string() + "." + camera + ".learnt" + p.extension().string());
  return out.string();
}

ModelsLoaded loadTargetModels(const RoomConfig& room, const std::string& override_file,
                              std::uint64_t enrol_seed) {
  ModelsLoaded loaded;
  const std::string file = !override_file.empty() ? override_file : room.tracker.models;
  if (!file.empty()) {
    std::vector<tracking::TargetModel> models;
    try {
      models = tracking::loadModelFile(file);
    } catch (const std::exception& e) {
      throw std::runtime_error(e.what());
    }
    for (const auto& m : models) loaded.models.push_back(tracking::toProto(m));
    loaded.origin = file;
    loaded.file = file;
    for (const auto& c : room.cameras) {
      const std::string path = learntModelPath(file, c.id);
      if (!std::filesystem::exists(path)) continue;
      try {
        auto& own = loaded.learnt[c.id];
        for (const auto& m : tracking::loadModelFile(path)) own.push_back(tracking::toProto(m));
        spdlog::info("Camera {} learnt models from {} ({} views)", c.id, path, own.size());
      } catch (const std::exception& e) {
        loaded.learnt.erase(c.id);
        spdlog::warn("{}; camera {} learns its models again", e.what(), c.id);
      }
    }
    return loaded;
  }
  if (isSyntheticRoom(room)) {
    loaded.models = enrolFromSyntheticScene(room, enrol_seed);
    for (std::size_t c = 0; c < room.cameras.size(); ++c) {
      std::vector<v1::TargetModel> own =
          enrolFromSyntheticScene(room, enrol_seed, 6, static_cast<int>(c));
      for (const auto& shared : loaded.models) {  // views this camera never shows
        const bool has = std::any_of(own.begin(), own.end(),
                                     [&](const auto& m) { return m.view() == shared.view(); });
        if (!has) own.push_back(shared);
      }
      // Keep the shared order (front, side, back): the front model is the director's.
      std::stable_sort(own.begin(), own.end(), [](const auto& a, const auto& b) {
        auto rank = [](const std::string& v) { return v == "front" ? 0 : v == "side" ? 1 : 2; };
        return rank(a.view()) < rank(b.view());
      });
      if (!own.empty()) loaded.per_camera[room.cameras[c].id] = std::move(own);
    }
    loaded.origin = "synthetic ground truth (seed " + std::to_string(enrol_seed) + ", per camera)";
    return loaded;
  }
  loaded.origin = "none";
  return loaded;
}

}  // namespace roomcast::editor_app
