#include "eval_labels.hpp"

#include <cmath>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "roomcast/common/yaml_reader.hpp"

namespace roomcast::eval {

namespace {

using nlohmann::json;

double number(const json& obj, const std::string& key, const std::string& file,
              const std::string& where) {
  if (!obj.contains(key)) throw ConfigError(file, 0, where + "." + key, "required key is missing");
  const json& v = obj.at(key);
  if (!v.is_number() || !std::isfinite(v.get<double>()))
    throw ConfigError(file, 0, where + "." + key, "expected a finite number, got " + v.dump());
  return v.get<double>();
}

}  // namespace

Labels loadLabels(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw ConfigError(path, 0, "", "cannot open label file");
  json j;
  try {
    j = json::parse(in);
  } catch (const json::parse_error& e) {
    // nlohmann's message says where (line and column, or the byte).
    throw ConfigError(path, 0, "", std::string("not JSON: ") + e.what());
  }
  Labels labels;
  labels.file = path;
  if (!j.is_object()) throw ConfigError(path, 0, "", "expected a JSON object");
  if (j.contains("clip") && j["clip"].is_string()) labels.clip = j["clip"].get<std::string>();
  if (j.contains("target") && j["target"].is_string())
    labels.target = j["target"].get<std::string>();
  if (j.contains("fps")) {
    labels.fps = number(j, "fps", path, "");
    if (labels.fps <= 0 || labels.fps > 1000)
      throw ConfigError(path, 0, "fps", "expected (0, 1000] frames per second");
  }
  if (!j.contains("cameras") || !j["cameras"].is_object() || j["cameras"].empty())
    throw ConfigError(path, 0, "cameras", "expected an object of cameras (id -> labels)");
  for (const auto& [id, cam] : j["cameras"].items()) {
    const std::string where = "cameras." + id;
    if (!cam.is_object()) throw ConfigError(path, 0, where, "expected an object");
    CameraLabels cl;
    const double w = number(cam, "width", path, where), h = number(cam, "height", path, where);
    if (w < 1 || h < 1 || w > 16384 || h > 16384 || w != std::floor(w) || h != std::floor(h))
      throw ConfigError(path, 0, where, "width and height must be whole pixels in [1, 16384]");
    cl.width = static_cast<int>(w);
    cl.height = static_cast<int>(h);
    if (!cam.contains("frames") || !cam["frames"].is_array())
      throw ConfigError(path, 0, where + ".frames", "expected a list of labelled frames");
    std::size_t i = 0;
    for (const json& f : cam["frames"]) {
      const std::string at = where + ".frames[" + std::to_string(i++) + "]";
      if (!f.is_object()) throw ConfigError(path, 0, at, "expected an object");
      const double k = number(f, "frame", path, at);
      if (k < 0 || k != std::floor(k) || k > 1e9)
        throw ConfigError(path, 0, at + ".frame", "expected a frame index >= 0");
      if (!f.contains("visible") || !f["visible"].is_boolean())
        throw ConfigError(path, 0, at + ".visible", "expected true or false");
      HeadLabel l;
      l.visible = f["visible"].get<bool>();
      if (l.visible) {
        l.x = number(f, "x", path, at);
        l.y = number(f, "y", path, at);
        l.hx = number(f, "hx", path, at);
        l.hy = number(f, "hy", path, at);
        if (!(l.hx > 0) || !(l.hy > 0))
          throw ConfigError(path, 0, at, "half axes hx, hy must be > 0");
        if (l.x < -l.hx || l.y < -l.hy || l.x > cl.width + l.hx || l.y > cl.height + l.hy)
          throw ConfigError(path, 0, at,
                            "the head centre lies outside the camera's " +
                                std::to_string(cl.width) + "x" + std::to_string(cl.height) +
                                " image");
      }
      if (!cl.frames.emplace(static_cast<long>(k), l).second)
        throw ConfigError(path, 0, at + ".frame",
                          "frame " + std::to_string(static_cast<long>(k)) + " is labelled twice");
    }
    labels.cameras.emplace(id, std::move(cl));
  }
  return labels;
}

}  // namespace roomcast::eval
