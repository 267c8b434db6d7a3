#include "roomcast/handheld/frame_source.hpp"

#include <charconv>
#include <map>

#include "roomcast/handheld/capture_source.hpp"
#include "roomcast/handheld/synthetic_source.hpp"

namespace roomcast::handheld {

namespace {

// "a=1&b=x" -> {a: 1, b: x}.
std::map<std::string, std::string> parseQuery(const std::string& q) {
  std::map<std::string, std::string> out;
  std::size_t pos = 0;
  while (pos < q.size()) {
    const std::size_t amp = std::min(q.find('&', pos), q.size());
    const std::string kv = q.substr(pos, amp - pos);
    const std::size_t eq = kv.find('=');
    if (!kv.empty()) out[kv.substr(0, eq)] = eq == std::string::npos ? "1" : kv.substr(eq + 1);
    pos = amp + 1;
  }
  return out;
}

// Reads option `key` as a number into `value`; false (and an error) when malformed.
template <typename T>
bool take(std::map<std::string, std::string>& q, const char* key, T& value, std::string& error) {
  const auto it = q.find(key);
  if (it == q.end()) return true;
  const std::string s = it->second;
  q.erase(it);
  T v{};
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc() || end != s.data() + s.size()) {
    error = std::string("option ") + key + "=" + s + " is not a number";
    return false;
  }
  value = v;
  return true;
}

bool takeBool(std::map<std::string, std::string>& q, const char* key, bool& value,
              std::string& error) {
  int v = value ? 1 : 0;
  if (!take(q, key, v, error)) return false;
  value = v != 0;
  return true;
}

bool noneLeft(const std::map<std::string, std::string>& q, std::string& error) {
  if (q.empty()) return true;
  error = "unknown option " + q.begin()->first;
  return false;
}

}  // namespace

std::unique_ptr<FrameSource> makeFrameSource(const std::string& uri, std::string& error) {
  const std::size_t colon = uri.find(':');
  if (colon == std::string::npos) {
    error = "source URI needs a scheme (file:, v4l2:, synthetic:): " + uri;
    return nullptr;
  }
  const std::string scheme = uri.substr(0, colon);
  std::string rest = uri.substr(colon + 1);
  const std::size_t qm = rest.find('?');
  auto query = parseQuery(qm == std::string::npos ? "" : rest.substr(qm + 1));
  const std::string path = rest.substr(0, qm);

  if (scheme == "synthetic") {
    SyntheticParams p;
    if (auto it = query.find("trajectory"); it != query.end()) {
      p.trajectory = it->second;
      query.erase(it);
      if (p.trajectory != "circle" && p.trajectory != "line" && p.trajectory != "rotate" &&
          p.trajectory != "still") {
        error = "trajectory must be circle, line, rotate or still, not " + p.trajectory;
        return nullptr;
      }
    }
    if (auto it = query.find("texture"); it != query.end()) {
      p.texture = it->second == "procedural" ? "" : it->second;
      query.erase(it);
    }
    if (!take(query, "speed_px", p.speed_px, error) ||
        !take(query, "radius_px", p.radius_px, error) ||
        !take(query, "rotation_deg", p.rotation_deg, error) ||
        !take(query, "rotation_period_frames", p.rotation_period_frames, error) ||
        !take(query, "width", p.width_px, error) || !take(query, "height", p.height_px, error) ||
        !take(query, "fps", p.fps, error) || !take(query, "frames", p.frames, error) ||
        !take(query, "noise", p.noise_sigma, error) || !take(query, "seed", p.seed, error) ||
        !takeBool(query, "realtime", p.realtime, error) || !noneLeft(query, error))
      return nullptr;
    if (p.trajectory == "rotate" && p.rotation_deg == 0.0) p.rotation_deg = 20.0;
    return std::make_unique<SyntheticSource>(uri, p);
  }
  if (scheme == "file" || scheme == "v4l2") {
    CaptureParams p;
    p.v4l2 = scheme == "v4l2";
    p.path = path;
    if (p.path.empty()) {
      error = scheme + ": needs a path";
      return nullptr;
    }
    if (!take(query, "width", p.width_px, error) || !take(query, "height", p.height_px, error) ||
        !take(query, "fps", p.fps, error) || !takeBool(query, "loop", p.loop, error) ||
        !takeBool(query, "realtime", p.realtime, error) || !noneLeft(query, error))
      return nullptr;
    return std::make_unique<CaptureSource>(uri, p);
  }
  error = "unknown source scheme " + scheme + ": (file:, v4l2:, synthetic:)";
  return nullptr;
}

}  // namespace roomcast::handheld
