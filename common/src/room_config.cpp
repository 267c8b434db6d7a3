#include "roomcast/common/room_config.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include <opencv2/imgcodecs.hpp>

#include "roomcast/common/tracker_params.hpp"

namespace roomcast {

namespace {

std::string resolve(const std::string& base, const std::string& p) {
  if (p.empty()) return p;
  std::filesystem::path path(p);
  if (path.is_absolute()) return p;
  return (std::filesystem::path(base) / path).lexically_normal().string();
}

cv::Vec3d vec3(const YamlSection& s, const std::string& key, cv::Vec3d def) {
  auto v = s.getDoubles(key, {def[0], def[1], def[2]}, 3);
  return {v[0], v[1], v[2]};
}

void readEditor(const YamlSection& s, EditorSection& e, const std::string& base) {
  auto [lh, lp] = s.getEndpoint("listen", e.listen_host + ":" + std::to_string(e.listen_port));
  e.listen_host = lh;
  e.listen_port = lp;
  auto [hh, hp] = s.getEndpoint("http", e.http_host + ":" + std::to_string(e.http_port));
  e.http_host = hh;
  e.http_port = hp;
  e.max_message_bytes = static_cast<std::size_t>(
      s.getInt("max_message_bytes", static_cast<long>(e.max_message_bytes), 1024, 256L << 20));
  e.max_image_pixels = static_cast<std::uint64_t>(
      s.getInt("max_image_pixels", static_cast<long>(e.max_image_pixels), 1024, 16384L * 16384L));
  e.handshake_timeout_s = s.getDouble("handshake_timeout_s", e.handshake_timeout_s, 0.1, 600);
  e.idle_timeout_s = s.getDouble("idle_timeout_s", e.idle_timeout_s, 0.1, 3600);
  e.max_unauthenticated_connections = static_cast<int>(
      s.getInt("max_unauthenticated_connections", e.max_unauthenticated_connections, 1, 100000));
  e.max_unauthenticated_per_address = static_cast<int>(s.getInt(
      "max_unauthenticated_per_address",
      std::min(e.max_unauthenticated_per_address, e.max_unauthenticated_connections), 1, 100000));
  if (e.max_unauthenticated_per_address > e.max_unauthenticated_connections)
    s.fail("max_unauthenticated_per_address",
           std::to_string(e.max_unauthenticated_per_address) +
               " is above editor.max_unauthenticated_connections (" +
               std::to_string(e.max_unauthenticated_connections) + ")");
  e.max_messages_per_s = s.getDouble("max_messages_per_s", e.max_messages_per_s, 0, 1e7);
  // Unset, the byte budget grows with max_message_bytes: one allowed message always fits.
  e.max_bytes_per_s = s.getDouble(
      "max_bytes_per_s",
      std::max(e.max_bytes_per_s, 2.0 * static_cast<double>(e.max_message_bytes)), 0, 1e11);
  if (s.has("max_bytes_per_s") && e.max_bytes_per_s > 0 &&
      e.max_bytes_per_s < static_cast<double>(e.max_message_bytes))
    s.fail("max_bytes_per_s",
           (std::ostringstream() << e.max_bytes_per_s << " is below editor.max_message_bytes ("
                                 << e.max_message_bytes
                                 << "): one allowed message would break the limit (0 turns "
                                    "it off)")
               .str());
  e.secret_file = resolve(base, s.getString("secret_file", ""));
  if (!e.secret_file.empty())
    e.secret_file_where =
        s.file() + ":" + std::to_string(s.lineOf("secret_file")) + ": " + s.keyPath("secret_file");
  e.http_token_file = resolve(base, s.getString("http_token_file", ""));
  if (!e.http_token_file.empty())
    e.http_token_file_where = s.file() + ":" + std::to_string(s.lineOf("http_token_file")) + ": " +
                              s.keyPath("http_token_file");
  e.metrics_public = s.getBool("metrics_public", e.metrics_public);
  e.http_hosts = s.getStrings("http_hosts");
  for (const auto& name : e.http_hosts) {
    std::string bare = name.size() > 2 && name.front() == '[' && name.back() == ']'
                           ? name.substr(1, name.size() - 2)
                           : name;
    const bool v6 = name != bare;
    if (bare.empty() ||
        bare.find_first_not_of(
            v6 ? "0123456789abcdefABCDEF:."
               : "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789.-_") !=
            std::string::npos)
      s.fail("http_hosts", "'" + name +
                               "' is not a host name or address (give the name only, no scheme, "
                               "port or path; an IPv6 address in brackets)");
  }
  e.public_url = s.getString("public_url", "");
  while (!e.public_url.empty() && e.public_url.back() == '/') e.public_url.pop_back();
  if (!e.public_url.empty()) {
    const std::string& u = e.public_url;
    const std::size_t scheme = u.rfind("https://", 0) == 0 ? 8 : u.rfind("http://", 0) == 0 ? 7 : 0;
    if (scheme == 0 || u.size() == scheme || u.find_first_of("/?# ", scheme) != std::string::npos)
      s.fail("public_url", "'" + u +
                               "' is not an address phones can open: give the scheme, host "
                               "and port only, e.g. https://lecture-pc.local:8080");
  }
  e.devices_file = resolve(base, s.getString("devices_file", ""));
  e.pairing_code_s = s.getDouble("pairing_code_s", e.pairing_code_s, 10, 86400);
  // At most 20 wrong codes per window: 20 guesses of 10^6 codes leave 1 in 50000.
  e.pairing_max_failures =
      static_cast<int>(s.getInt("pairing_max_failures", e.pairing_max_failures, 1, 20));
  e.pairing_lockout_s = s.getDouble("pairing_lockout_s", e.pairing_lockout_s, 0, 86400);
  if (e.pairing_lockout_s <= 0)
    s.fail("pairing_lockout_s",
           "must be above 0 (a source's lockout after a wrong pairing code, doubled with each "
           "further one)");
  if (s.has("tls")) {
    const YamlSection t = s.child("tls");
    e.tls_where = s.file() + ":" + std::to_string(s.lineOf("tls")) + ": " + s.keyPath("tls");
    e.tls_cert_file = resolve(base, t.requireString("cert_file"));
    e.tls_key_file = resolve(base, t.requireString("key_file"));
    if (e.tls_cert_file == e.tls_key_file)
      t.fail("key_file", "must differ from cert_file (the key is kept apart, mode 0600)");
    e.tls_http = t.getBool("http", e.tls_http);
    e.tls_create = t.getBool("create", e.tls_create);
    t.finish();
  }
  s.finish();
}

CameraSection readCamera(const YamlSection& s, const std::string& base) {
  CameraSection c;
  c.id = s.requireString("id");
  for (char ch : c.id) {
    if (!(std::isalnum(static_cast<unsigned char>(ch)) || ch == '-' || ch == '_'))
      s.fail("id", "'" + c.id + "' may contain only letters, digits, '-' and '_'");
  }
  c.calibration = resolve(base, s.getString("calibration", ""));
  c.source = s.getString("source", "");
  c.wide = s.getBool("wide", false);
  if (s.has("pose")) {
    YamlSection p = s.child("pose");
    SyntheticPose pose;
    pose.position_m = vec3(p, "position_m", pose.position_m);
    pose.look_at_m = vec3(p, "look_at_m", pose.look_at_m);
    pose.hfov_deg = p.getDouble("hfov_deg", pose.hfov_deg, 10, 170);
    if (cv::norm(pose.position_m - pose.look_at_m) < 1e-6)
      p.fail("look_at_m", "must differ from position_m");
    p.finish();
    c.pose = pose;
  }
  auto g = s.getDoubles("color_gain", {1, 1, 1}, 3);
  for (double v : g)
    if (v <= 0 || v > 4) s.fail("color_gain", "gains must be in (0, 4]");
  c.color_gain = {g[0], g[1], g[2]};
  s.finish();
  return c;
}

void readDirector(const YamlSection& s, DirectorSection& d) {
  d.min_shot_s = s.getDouble("min_shot_s", d.min_shot_s, 0, 3600);
  d.switch_margin = s.getDouble("switch_margin", d.switch_margin, 0, 1);
  d.switch_hold_s = s.getDouble("switch_hold_s", d.switch_hold_s, 0, 60);
  d.wide_camera = s.getString("wide_camera", d.wide_camera);
  d.lost_grace_s = s.getDouble("lost_grace_s", d.lost_grace_s, 0, 60);
  d.face_angle_weight = s.getDouble("face_angle_weight", d.face_angle_weight, 0, 10);
  d.degraded_hold_s = s.getDouble("degraded_hold_s", d.degraded_hold_s, 0, 3600);
  s.finish();
}

void readTracker(const YamlSection& s, TrackerSection& t, const std::string& base) {
  readTrackerParams(s, t);
  t.models = resolve(base, s.getString("models", ""));
  s.finish();
}

void readLearning(const YamlSection& s, LearningSection& l) {
  l.enabled = s.getBool("enabled", l.enabled);
  l.min_frames = static_cast<int>(s.getInt("min_frames", l.min_frames, 1, 100000));
  l.min_span_s = s.getDouble("min_span_s", l.min_span_s, 0, 3600);
  l.sample_hz = s.getDouble("sample_hz", l.sample_hz, 0.01, 100);
  l.min_evidence = s.getDouble("min_evidence", l.min_evidence, 0, 1);
  l.occluder_head_widths = s.getDouble("occluder_head_widths", l.occluder_head_widths, 0, 100);
  l.walking_speed_m_s = s.getDouble("walking_speed_m_s", l.walking_speed_m_s, 0, 10);
  s.finish();
}

void readEpipolar(const YamlSection& s, EpipolarSection& e) {
  e.enabled = s.getBool("enabled", e.enabled);
  e.hint_rate_hz = s.getDouble("hint_rate_hz", e.hint_rate_hz, 0.1, 1000);
  e.line_sigma_px = s.getDouble("line_sigma_px", e.line_sigma_px, 0.1, 1000);
  e.hint_fraction = s.getDouble("hint_fraction", e.hint_fraction, 0.01, 1);
  e.pair_window_ms = s.getDouble("pair_window_ms", e.pair_window_ms, 0, 10000);
  e.disagreement_sigmas = s.getDouble("disagreement_sigmas", e.disagreement_sigmas, 0, 1000);
  e.disagreement_fraction = s.getDouble("disagreement_fraction", e.disagreement_fraction, 0.01, 1);
  auto range = [&](const char* key, cv::Vec2d def, double lo, double hi) {
    const auto v = s.getDoubles(key, {def[0], def[1]}, 2);
    for (double x : v)
      if (!(x >= lo && x <= hi))
        s.fail(key, (std::ostringstream() << x).str() + " is outside [" +
                        (std::ostringstream() << lo).str() + ", " +
                        (std::ostringstream() << hi).str() + "]");
    if (!(v[0] < v[1])) s.fail(key, "the first value (min) must be below the second (max)");
    return cv::Vec2d(v[0], v[1]);
  };
  e.head_height_m = range("head_height_m", e.head_height_m, 0.0, 3.0);
  e.head_radius_m = range("head_radius_m", e.head_radius_m, 0.01, 0.5);
  e.calibration_error_px = s.getDouble("calibration_error_px", e.calibration_error_px, 0, 500);
  if (s.has("floor_area_m")) {
    const auto f = s.getDoubles("floor_area_m", {}, 4);
    for (double x : f)
      if (!std::isfinite(x) || std::abs(x) > 1000)
        s.fail("floor_area_m", "values must be finite metres within +-1000");
    if (!(f[0] < f[2] && f[1] < f[3]))
      s.fail("floor_area_m", "expected [x_min, y_min, x_max, y_max] with min < max");
    e.floor_area_m = {f[0], f[1], f[2], f[3]};
  }
  s.finish();
}

void readHeadPose(const YamlSection& s, HeadPoseSection& h) {
  h.enabled = s.getBool("enabled", h.enabled);
  h.crop_fps = s.getDouble("crop_fps", h.crop_fps, 0, 240);
  h.crop_scale = s.getDouble("crop_scale", h.crop_scale, 1, 8);
  h.max_age_s = s.getDouble("max_age_s", h.max_age_s, 0.01, 60);
  h.max_speed_m_s = s.getDouble("max_speed_m_s", h.max_speed_m_s, 0.1, 100);
  h.reacquire_after_s = s.getDouble("reacquire_after_s", h.reacquire_after_s, 0, 60);
  h.colour_centre_in_head_m = vec3(s, "colour_centre_in_head_m", h.colour_centre_in_head_m);
  for (int k = 0; k < 3; ++k)
    if (std::abs(h.colour_centre_in_head_m[k]) > 0.1)
      s.fail("colour_centre_in_head_m",
             (std::ostringstream() << h.colour_centre_in_head_m[k]).str() +
                 " m is not within 0.1 m of the head centre (right, forward, up)");
  s.finish();
}

void readH264(const YamlSection& s, H264Section& h) {
  h.bitrate_kbps = static_cast<int>(s.getInt("bitrate_kbps", h.bitrate_kbps, 50, 100000));
  h.keyint_s = s.getDouble("keyint_s", h.keyint_s, 0.2, 10);
  h.preset = s.getChoice("preset", h.preset,
                         {"ultrafast", "superfast", "veryfast", "faster", "fast", "medium"});
  h.profile = s.getChoice("profile", h.profile, {"baseline", "main"});
  h.width_px = static_cast<int>(s.getInt("width_px", h.width_px, 0, 7680));
  h.height_px = static_cast<int>(s.getInt("height_px", h.height_px, 0, 4320));
  if ((h.width_px == 0) != (h.height_px == 0))
    s.fail(h.width_px == 0 ? "width_px" : "height_px",
           "give both width_px and height_px, or neither (the programme's own size)");
  for (const char* key : {"width_px", "height_px"}) {
    const int v = std::string(key) == "width_px" ? h.width_px : h.height_px;
    if (v != 0 && (v < 16 || v % 2 != 0))
      s.fail(key, "must be even and at least 16 (H.264 in 4:2:0), got " + std::to_string(v));
  }
  s.finish();
}

void readOutput(const YamlSection& s, OutputSection& o) {
  o.programme_fps = s.getDouble("programme_fps", o.programme_fps, 1, 240);
  o.jpeg_quality = static_cast<int>(s.getInt("jpeg_quality", o.jpeg_quality, 1, 100));
  o.thumbnail_width_px =
      static_cast<int>(s.getInt("thumbnail_width_px", o.thumbnail_width_px, 16, 4096));
  o.thumbnail_fps = s.getDouble("thumbnail_fps", o.thumbnail_fps, 0.1, 60);
  o.reframe = s.getBool("reframe", o.reframe);
  o.reframe_zoom = s.getDouble("reframe_zoom", o.reframe_zoom, 1, 8);
  o.reframe_smoothing_s = s.getDouble("reframe_smoothing_s", o.reframe_smoothing_s, 0, 10);
  o.max_viewers = static_cast<int>(s.getInt("max_viewers", o.max_viewers, 1, 10000));
  readH264(s.child("h264"), o.h264);
  o.publish = s.getStrings("publish");
  o.publish_retry_max_s = s.getDouble("publish_retry_max_s", o.publish_retry_max_s, 1, 3600);
  for (const auto& url : o.publish) {
    const auto colon = url.find("://");
    const std::string scheme = colon == std::string::npos ? "" : url.substr(0, colon);
    if (scheme != "rtmp" && scheme != "rtmps" && scheme != "rtsp" && scheme != "srt")
      s.fail("publish", "'" + scheme + (colon == std::string::npos ? "" : "://") +
                            "...' is not an rtmp://, rtmps://, rtsp:// or srt:// URL");
    const std::string rest = url.substr(colon + 3);
    if (rest.empty() || rest[0] == '/' || rest[0] == ':' || rest[0] == '?')
      s.fail("publish", "a " + scheme + ":// URL without a host");
  }
  s.finish();
}

void readRecording(const YamlSection& s, RecordingSection& r, const std::string& base) {
  r.enabled = s.getBool("enabled", r.enabled);
  r.dir = resolve(base, s.getString("dir", r.dir));
  r.segment_s = s.getDouble("segment_s", r.segment_s, 1, 86400);
  s.finish();
}

void readMouse(const YamlSection& s, MouseSection& m) {
  m.gain = s.getDouble("gain", m.gain, 0.01, 1000);
  m.accel_exponent = s.getDouble("accel_exponent", m.accel_exponent, 0.5, 3);
  m.max_speed_px_s = s.getDouble("max_speed_px_s", m.max_speed_px_s, 1, 1e6);
  m.max_accel_px_s2 = s.getDouble("max_accel_px_s2", m.max_accel_px_s2, 1, 1e8);
  m.watchdog_ms = s.getDouble("watchdog_ms", m.watchdog_ms, 10, 60000);
  m.injector = s.getChoice("injector", m.injector, {"auto", "uinput", "xtest", "none"});
  m.invert_x = s.getBool("invert_x", m.invert_x);
  m.invert_y = s.getBool("invert_y", m.invert_y);
  m.accel_ref_speed_px_s = s.getDouble("accel_ref_speed_px_s", m.accel_ref_speed_px_s, 1, 1e5);
  m.reject_vector_px = s.getDouble("reject_vector_px", m.reject_vector_px, 1, 1e5);
  m.reject_wheel_steps = s.getDouble("reject_wheel_steps", m.reject_wheel_steps, 1, 1e4);
  m.min_confidence = s.getDouble("min_confidence", m.min_confidence, 0, 1);
  m.max_clicks_per_s = s.getDouble("max_clicks_per_s", m.max_clicks_per_s, 0.1, 1000);
  m.max_wheel_steps_per_s =
      s.getDouble("max_wheel_steps_per_s", m.max_wheel_steps_per_s, 0.1, 10000);
  s.finish();
}

void readScene(const YamlSection& s, SceneSection& sc, const std::string& base) {
  sc.width_px = static_cast<int>(s.getInt("width_px", sc.width_px, 32, 7680));
  sc.height_px = static_cast<int>(s.getInt("height_px", sc.height_px, 32, 4320));
  sc.fps = s.getDouble("fps", sc.fps, 1, 240);
  sc.duration_s = s.getDouble("duration_s", sc.duration_s, 0.1, 36000);
  sc.noise_sigma = s.getDouble("noise_sigma", sc.noise_sigma, 0, 64);
  sc.distractor = s.getBool("distractor", sc.distractor);
  sc.occluder = s.getBool("occluder", sc.occluder);
  sc.room_size_m = vec3(s, "room_size_m", sc.room_size_m);
  auto pillar = s.getDoubles("pillar_xy_m", {sc.pillar_xy_m[0], sc.pillar_xy_m[1]}, 2);
  sc.pillar_xy_m = {pillar[0], pillar[1]};
  sc.pillar_radius_m = s.getDouble("pillar_radius_m", sc.pillar_radius_m, 0.02, 2.0);
  // Textures: a photograph the renderer maps onto the walls / floor; checked here, so that a
  // wrong path is a config error with its line, not a failure when the scene is built.
  auto texture = [&](const std::string& key) {
    std::string path = resolve(base, s.getString(key, ""));
    if (path.empty()) return path;
    std::error_code ec;
    if (!std::filesystem::is_regular_file(path, ec))
      s.fail(key, "cannot read image '" + path + "': no such file");
    if (cv::imread(path, cv::IMREAD_COLOR).empty())
      s.fail(key, "cannot read image '" + path + "': not an image OpenCV can decode");
    return path;
  };
  sc.wall_texture = texture("wall_texture");
  sc.floor_texture = texture("floor_texture");
  sc.texture_tile_m = s.getDouble("texture_tile_m", sc.texture_tile_m, 0.1, 100);
  sc.chairs = static_cast<int>(s.getInt("chairs", sc.chairs, 0, 64));
  sc.monitors = static_cast<int>(s.getInt("monitors", sc.monitors, 0, 64));
  sc.bags = static_cast<int>(s.getInt("bags", sc.bags, 0, 64));
  sc.distractor_look = s.getChoice("distractor_look", sc.distractor_look, {"default", "lecturer"});
  sc.distractor_path = s.getChoice("distractor_path", sc.distractor_path, {"sway", "crossing"});
  sc.lecturer_path = s.getChoice("lecturer_path", sc.lecturer_path, {"board", "corners"});
  sc.exposure_range_stops = s.getDouble("exposure_range_stops", sc.exposure_range_stops, 0, 3);
  sc.white_balance_range = s.getDouble("white_balance_range", sc.white_balance_range, 0, 0.5);
  sc.jpeg_quality = static_cast<int>(s.getInt("jpeg_quality", sc.jpeg_quality, 0, 100));
  sc.motion_blur_s = s.getDouble("motion_blur_s", sc.motion_blur_s, 0, 0.5);
  if (sc.motion_blur_s > 1.0 / sc.fps)
    s.fail("motion_blur_s", (std::ostringstream() << sc.motion_blur_s).str() +
                                " s is longer than a frame (1 / scene.fps)");
  sc.extrinsic_error_m = s.getDouble("extrinsic_error_m", sc.extrinsic_error_m, 0, 1);
  sc.extrinsic_error_deg = s.getDouble("extrinsic_error_deg", sc.extrinsic_error_deg, 0, 10);
  sc.clock_offset_frames = s.getDouble("clock_offset_frames", sc.clock_offset_frames, 0, 10);
  s.finish();
}

}  // namespace

const CameraSection* RoomConfig::camera(const std::string& id) const {
  for (const auto& c : cameras)
    if (c.id == id) return &c;
  return nullptr;
}

RoomConfig parseRoomConfig(const std::string& yaml_text, const std::string& origin,
                           const std::string& base_dir) {
  YamlSection root = YamlSection::loadString(yaml_text, origin);
  RoomConfig cfg;
  cfg.file = origin;
  cfg.name = root.getString("name", cfg.name);
  readEditor(root.child("editor"), cfg.editor, base_dir);
  std::set<std::string> ids;
  if (!root.has("cameras")) root.fail("cameras", "required key is missing (a list of cameras)");
  for (const YamlSection& cs : root.list("cameras")) {
    CameraSection c = readCamera(cs, base_dir);
    if (!ids.insert(c.id).second) cs.fail("id", "duplicate camera id '" + c.id + "'");
    cfg.cameras.push_back(std::move(c));
  }
  if (cfg.cameras.empty()) root.fail("cameras", "at least one camera is required");
  readDirector(root.child("director"), cfg.director);
  readTracker(root.child("tracker"), cfg.tracker, base_dir);
  readEpipolar(root.child("epipolar"), cfg.epipolar);
  readLearning(root.child("learning"), cfg.learning);
  readHeadPose(root.child("headpose"), cfg.headpose);
  readOutput(root.child("output"), cfg.output);
  readRecording(root.child("recording"), cfg.recording, base_dir);
  readMouse(root.child("mouse"), cfg.mouse);
  readScene(root.child("scene"), cfg.scene, base_dir);
  root.finish();
  if (cfg.director.wide_camera.empty()) {
    cfg.director.wide_camera = cfg.cameras.front().id;
    for (const auto& c : cfg.cameras)
      if (c.wide) {
        cfg.director.wide_camera = c.id;
        break;
      }
  } else if (!cfg.camera(cfg.director.wide_camera)) {
    YamlSection d = root.child("director");
    d.fail("wide_camera", "no camera with id '" + cfg.director.wide_camera + "'");
  }
  return cfg;
}

cv::Vec4d floorArea(const RoomConfig& room) {
  const cv::Vec4d& f = room.epipolar.floor_area_m;
  if (f[0] < f[2] && f[1] < f[3]) return f;
  const bool synthetic = std::all_of(room.cameras.begin(), room.cameras.end(),
                                     [](const CameraSection& c) { return c.calibration.empty(); });
  if (synthetic) return {0, 0, room.scene.room_size_m[0], room.scene.room_size_m[1]};
  return {-1e9, -1e9, 1e9, 1e9};
}

CameraModel cameraModel(const RoomConfig& room, const CameraSection& camera) {
  if (!camera.calibration.empty()) return loadCamera(camera.calibration, camera.id);
  if (!camera.pose)
    throw std::runtime_error(room.file + ": camera '" + camera.id +
                             "' has neither a calibration file nor a synthetic pose");
  return lookAtCamera(camera.id, camera.pose->position_m, camera.pose->look_at_m,
                      camera.pose->hfov_deg, {room.scene.width_px, room.scene.height_px});
}

RoomConfig loadRoomConfig(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw ConfigError(path, 0, "", "cannot open room file");
  std::stringstream ss;
  ss << in.rdbuf();
  const auto base = std::filesystem::path(path).parent_path().string();
  return parseRoomConfig(ss.str(), path, base.empty() ? "." : base);
}

}  // namespace roomcast
