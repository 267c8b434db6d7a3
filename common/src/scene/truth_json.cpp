// The ground truth's JSON line form (truthToJson, truthFromJson of synthetic_scene.hpp): one
// object per frame, the field names of the README. Pure computation, no state: callable from
// any thread.
#include "roomcast/common/synthetic_scene.hpp"

#include <cmath>

#include <nlohmann/json.hpp>

namespace roomcast {

namespace {

nlohmann::json vec(const cv::Vec3d& v) {
  return {v[0], v[1], v[2]};
}

cv::Vec3d vecFrom(const nlohmann::json& j) {
  return {j.at(0).get<double>(), j.at(1).get<double>(), j.at(2).get<double>()};
}

double num(const nlohmann::json& j) {
  return j.is_null() ? std::nan("") : j.get<double>();
}

}  // namespace

std::string truthToJson(const SceneTruth& t) {
  nlohmann::json j;
  j["frame"] = t.frame;
  j["time_s"] = t.time_s;
  j["head_centre_m"] = vec(t.head_centre_m);
  j["facing"] = vec(t.facing);
  j["head_yaw_deg"] = t.head_yaw_deg;
  j["head_pitch_deg"] = t.head_pitch_deg;
  j["face_points_m"] = nlohmann::json::array();
  for (const auto& p : t.face_points_m) j["face_points_m"].push_back(vec(p));
  j["most_frontal_camera"] = t.most_frontal_camera;
  j["cameras"] = nlohmann::json::array();
  for (const auto& c : t.cameras) {
    nlohmann::json jc;
    jc["id"] = c.camera_id;
    jc["x_px"] = c.x_px;
    jc["y_px"] = c.y_px;
    jc["hx_px"] = c.hx_px;
    jc["hy_px"] = c.hy_px;
    jc["visible_fraction"] = c.visible_fraction;
    jc["face_visible"] = c.face_visible;
    jc["face_angle_deg"] = c.face_angle_deg;
    jc["face_points_px"] = nlohmann::json::array();
    for (const auto& p : c.face_points_px) {
      if (std::isfinite(p.x) && std::isfinite(p.y))
        jc["face_points_px"].push_back({p.x, p.y});
      else
        jc["face_points_px"].push_back({nullptr, nullptr});
    }
    j["cameras"].push_back(jc);
  }
  return j.dump();
}

SceneTruth truthFromJson(const std::string& line) {
  const nlohmann::json j = nlohmann::json::parse(line);
  SceneTruth t;
  t.frame = j.at("frame").get<std::int64_t>();
  t.time_s = j.at("time_s").get<double>();
  t.head_centre_m = vecFrom(j.at("head_centre_m"));
  t.facing = vecFrom(j.at("facing"));
  t.head_yaw_deg = j.at("head_yaw_deg").get<double>();
  t.head_pitch_deg = j.at("head_pitch_deg").get<double>();
  for (const auto& p : j.at("face_points_m")) t.face_points_m.push_back(vecFrom(p));
  t.most_frontal_camera = j.at("most_frontal_camera").get<std::string>();
  for (const auto& jc : j.at("cameras")) {
    CameraTruth c;
    c.camera_id = jc.at("id").get<std::string>();
    c.x_px = jc.at("x_px").get<double>();
    c.y_px = jc.at("y_px").get<double>();
    c.hx_px = jc.at("hx_px").get<double>();
    c.hy_px = jc.at("hy_px").get<double>();
    c.visible_fraction = jc.at("visible_fraction").get<double>();
    c.face_visible = jc.at("face_visible").get<bool>();
    c.face_angle_deg = jc.at("face_angle_deg").get<double>();
    for (const auto& p : jc.at("face_points_px"))
      c.face_points_px.emplace_back(num(p.at(0)), num(p.at(1)));
    t.cameras.push_back(std::move(c));
  }
  return t;
}

}  // namespace roomcast
