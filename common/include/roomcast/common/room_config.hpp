#pragma once
// The room file: one YAML file that describes the cameras, the editor, the director, the
// tracker, the epipolar coordinator, the outputs, the mouse service and the synthetic
// classroom. Every value a user may want to change lives here with a default and a unit in
// its name. Relative paths are resolved against the room file's folder. loadRoomConfig()
// throws ConfigError (file, line, key); programs print it and exit 2.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "roomcast/common/camera.hpp"
#include "roomcast/common/jpeg_header.hpp"
#include "roomcast/common/tracker_param_table.hpp"
#include "roomcast/common/yaml_reader.hpp"

namespace roomcast {

struct EditorSection {
  std::string listen_host = "0.0.0.0";  // workers and handhelds connect here
  int listen_port = 7700;
  std::string http_host = "127.0.0.1";  // dashboard, API, streams
  int http_port = 8080;
  std::size_t max_message_bytes = 8u * 1024u * 1024u;
  // A worker's image (full frame, thumbnail, head crop) whose JPEG header declares more pixels
  // than this, or more than its camera's announced size, is rejected and never decoded.
  std::uint64_t max_image_pixels = kDefaultMaxImagePixels;
  double handshake_timeout_s = 5.0;  // accept to served hello (TLS and authentication)
  double idle_timeout_s = 10.0;      // a silent connection is closed after this
  // Connections waiting to authenticate (accept to hello), in total and from one address;
  // one over either cap is closed at once and counted.
  int max_unauthenticated_connections = 64;
  int max_unauthenticated_per_address = 8;
  // Per-connection flood limits (one second of burst); a peer over either is closed and
  // counted. 0 = off.
  double max_messages_per_s = 1000.0;
  double max_bytes_per_s = 64.0 * 1024 * 1024;
  // Room secret (HMAC key) every worker proves; empty = workers are not authenticated, which
  // the editor allows on a loopback editor.listen only.
  std::string secret_file;
  std::string secret_file_where;  // "room.yaml:12: editor.secret_file", for messages
  std::string http_token_file;    // token required from every HTTP client (a non-loopback
                                  // editor.http needs one)
  std::string http_token_file_where;
  // Host names (and addresses) browsers may use for editor.http besides the listen address
  // and, on loopback, localhost / 127.0.0.1 / ::1: any other Host is refused (DNS rebinding).
  std::vector<std::string> http_hosts;
  bool metrics_public = false;  // /metrics without the token (for a scraper)
  // The address phones reach the editor's HTTP port at ("https://lecture-pc.local:8080"):
  // the dashboard's pairing QR code opens <public_url>/handheld#code=CODE. Empty: no QR.
  std::string public_url;
  // Paired handhelds (id, token); empty = $STATE_DIRECTORY/paired-handhelds under systemd,
  // else paired-handhelds in the working folder.
  std::string devices_file;
  double pairing_code_s = 300.0;   // a pairing window (and its code) stays open this long
  int pairing_max_failures = 5;    // wrong codes per window (1..20), then it closes
  double pairing_lockout_s = 5.0;  // a source's lockout after a wrong code, doubled each time
  // editor.tls: TLS for the workers' and handhelds' port (and editor.http unless http: false).
  // Off while cert_file is empty.
  std::string tls_cert_file;  // PEM certificate (chain)
  std::string tls_key_file;   // PEM key, mode 0600 or 0640
  std::string tls_where;      // "room.yaml:30: editor.tls", for messages
  bool tls_http = true;       // HTTPS on editor.http too
  bool tls_create = true;     // write a self-signed pair when both files are absent
};

struct SyntheticPose {
  cv::Vec3d position_m{0, 0, 0};
  cv::Vec3d look_at_m{0, 0, 1};
  double hfov_deg = 60.0;
};

struct CameraSection {
  std::string id;
  std::string calibration;            // resolved path of the OpenCV YAML calibration
  std::string source;                 // source hint for the worker, e.g. "v4l2:/dev/video0"
  bool wide = false;                  // the establishing shot when nobody tracks
  std::optional<SyntheticPose> pose;  // for the synthetic classroom
  cv::Vec3d color_gain{1, 1, 1};      // synthetic per-camera B, G, R gain
};

struct DirectorSection {
  double min_shot_s = 2.0;         // no shot shorter than this
  double switch_margin = 0.03;     // a challenger's rho must exceed the on-air one by this
  double switch_hold_s = 0.4;      // ... continuously for this long
  std::string wide_camera;         // default: the first camera marked wide, else first
  double lost_grace_s = 0.5;       // on-air camera may lose the target this long
  double face_angle_weight = 0.0;  // score rho + w cos(face angle) with a head pose; 0 = off
  double degraded_hold_s = 10.0;   // degraded this recently: gives way to healthy cameras
};

// The room file's `learning:` section: per-camera models the editor learns from the frames
// where its consensus places the head (server/editor README, "Learnt models").
struct LearningSection {
  bool enabled = true;
  int min_frames = 30;                // samples of a view before its model is used
  double min_span_s = 3.0;            // ... taken over at least this long
  double sample_hz = 5.0;             // samples asked per camera and second, at most
  double min_evidence = 0.2;          // person evidence (motion) the sample's ellipse needs
  double occluder_head_widths = 3.0;  // another head this close (centres): no sample
  double walking_speed_m_s = 0.3;     // faster: the person faces where the track goes
};

// The room file's `tracker:` section: one member per row of the tracker parameter table
// (tracker_param_table.hpp: type, name and default; tracker_params.hpp reads and checks them).
struct TrackerSection {
#define ROOMCAST_TRACKER_SECTION_MEMBER(name, type, def, ...) type name = def;
  ROOMCAST_TRACKER_PARAMS(ROOMCAST_TRACKER_SECTION_MEMBER)
#undef ROOMCAST_TRACKER_SECTION_MEMBER
  std::string models;  // resolved path of the target-model file
};

struct EpipolarSection {
  bool enabled = true;
  double hint_rate_hz = 10.0;  // per lost camera
  double line_sigma_px = 6.0;
  double hint_fraction = 0.3;    // fraction of samples placed on the hint
  double pair_window_ms = 34.0;  // reports within this are "the same moment"
  // A tracking camera this many line_sigma_px (and two head radii) away from where the other,
  // agreeing cameras put the head is hinted too (0 = only searching/lost cameras) ...
  double disagreement_sigmas = 5.0;
  double disagreement_fraction = 0.7;  // ... with this fraction of its samples
  // The consensus (a 3-D head from the cameras that agree; the calibrations' world frame has
  // z up and the floor at z = 0):
  cv::Vec2d head_height_m{0.8, 2.2};     // the head centre's height range (seated to tall)
  cv::Vec2d head_radius_m{0.05, 0.2};    // the head size a tracker's box may imply at its depth
  double calibration_error_px = 10;      // reprojection error the calibration may have
  cv::Vec4d floor_area_m{0, 0, -1, -1};  // x_min, y_min, x_max, y_max; unset: around the cameras
};

// headpose: 3-D head pose in the editor (server/headpose) from head crops of the two best
// tracking cameras (README: "Head pose").
struct HeadPoseSection {
  bool enabled = false;
  double crop_fps = 15.0;          // head crops per second per camera (0 = every frame)
  double crop_scale = 2.0;         // crop side = this x the head ellipse's full axis
  double max_age_s = 0.5;          // an older pose is not current (nor used by the director)
  double max_speed_m_s = 3.0;      // a reliable pose that moved faster is rejected
  double reacquire_after_s = 0.0;  // lost this long: the facial model is acquired anew
  // Where the colour trackers' centre lies from the head centre (right, forward, up, m; each
  // within 0.1): headpose::ModelParams::colour_centre_in_head_m, whose default this is.
  cv::Vec3d colour_centre_in_head_m{0.0, 0.011, -0.013};
};

// output.h264: the one H.264 encode of the programme (server/editor/output), made only when
// something consumes it (output.publish, or recording.format mp4).
struct H264Section {
  int bitrate_kbps = 1000;           // x264's average bitrate (ABR with a 1 s VBV buffer)
  double keyint_s = 1.0;             // a key frame every this many seconds (0.2..10)
  std::string preset = "superfast";  // x264 preset, ultrafast..medium
  std::string profile = "main";      // "baseline" (constrained baseline) or "main"
  int width_px = 0;                  // 0 (with height_px 0): the first programme frame's size
  int height_px = 0;
};

struct OutputSection {
  double programme_fps = 30.0;
  int jpeg_quality = 80;
  int thumbnail_width_px = 320;
  double thumbnail_fps = 4.0;
  bool reframe = false;  // digital pan/zoom around the head
  double reframe_zoom = 2.0;
  double reframe_smoothing_s = 0.5;
  int max_viewers = 64;
  H264Section h264;
  // Streaming servers the H.264 programme is published to (rtmp://, rtmps://, rtsp://, srt://).
  std::vector<std::string> publish;
  double publish_retry_max_s = 30.0;  // reconnect delays double from 1 s up to this
};

struct RecordingSection {
  bool enabled = false;
  std::string dir = "recordings";  // resolved against the room file
  double segment_s = 60.0;
};

struct MouseSection {
  double gain = 4.0;            // pointer px per handheld camera px
  double accel_exponent = 1.3;  // speed curve: v_out = gain * v^exp
  double max_speed_px_s = 4000.0;
  double max_accel_px_s2 = 40000.0;
  double watchdog_ms = 500.0;     // no vector this long: stop and release buttons
  std::string injector = "auto";  // auto, uinput, xtest, none
  bool invert_x = true;           // camera moves right -> image moves left
  bool invert_y = true;
  double accel_ref_speed_px_s = 100.0;  // handheld speed at which the curve's gain is `gain`
  double reject_vector_px = 500.0;      // a vector longer than this (camera px) is rejected
  double reject_wheel_steps = 50.0;     // a wheel value larger than this is rejected
  double min_confidence = 0.0;          // vectors below this move nothing (buttons still apply)
  double max_clicks_per_s = 10.0;       // button presses beyond this rate are refused
  double max_wheel_steps_per_s = 30.0;  // wheel steps beyond this rate are dropped
};

struct SceneSection {
  int width_px = 640;
  int height_px = 480;
  double fps = 30.0;
  double duration_s = 20.0;
  double noise_sigma = 3.0;  // sensor noise, 8-bit levels
  bool distractor = true;
  bool occluder = true;
  cv::Vec3d room_size_m{8, 6, 3};    // x, y, z extent, origin at a floor corner
  cv::Vec2d pillar_xy_m{1.85, 2.3};  // floor position of the occluding pillar (room frame)
  double pillar_radius_m = 0.17;     // the pillar runs from floor to ceiling
  // The hard room's features (README "The hard classroom"); each default is the easy room's.
  std::string wall_texture;     // resolved path of a photograph mapped onto the walls; empty:
                                // procedural plaster
  std::string floor_texture;    // ... onto the floor; empty: procedural planks
  double texture_tile_m = 1.5;  // a texture image covers this many metres (it repeats)
  int chairs = 0;               // dark chairs behind the desks (seeded places and colours)
  int monitors = 0;             // dark monitors on the desks
  int bags = 0;                 // dark bags on the floor by the desks
  std::string distractor_look = "default";  // default, lecturer (dressed like the lecturer)
  std::string distractor_path = "sway";     // sway (by the board), crossing (walks across
                                            // the room in front of the lecturer)
  std::string lecturer_path = "board";      // board, corners (walks out of some views and back)
  double exposure_range_stops = 0;          // per-camera exposure within +-this many stops (seeded)
  double white_balance_range = 0;           // per-camera B, G, R gains within 1 +- this (seeded)
  int jpeg_quality = 0;            // JPEG encode/decode of every frame at this quality; 0 = off
  double motion_blur_s = 0;        // exposure time: moving people are blurred over it; 0 = off
  double extrinsic_error_m = 0;    // the rendered camera is this far from its calibration ...
  double extrinsic_error_deg = 0;  // ... and turned by this (seeded direction); 0 = exact
  double clock_offset_frames = 0;  // per-camera capture-time offset within +-this (seeded)
};

struct RoomConfig {
  std::string file;  // the room file this came from
  std::string name = "room";
  EditorSection editor;
  std::vector<CameraSection> cameras;
  DirectorSection director;
  TrackerSection tracker;
  EpipolarSection epipolar;
  LearningSection learning;
  HeadPoseSection headpose;
  OutputSection output;
  RecordingSection recording;
  MouseSection mouse;
  SceneSection scene;

  const CameraSection* camera(const std::string& id) const;
};

RoomConfig loadRoomConfig(const std::string& path);
// The floor area the head may be over (x_min, y_min, x_max, y_max, m): epipolar.floor_area_m,
// else in a synthetic room (no camera calibrated from a file) the scene's room, else
// unbounded (+-1e9).
cv::Vec4d floorArea(const RoomConfig& room);
// The calibrated model of a camera: its calibration file when one is given, else the
// synthetic pose (with the scene's image size). Throws std::runtime_error naming the file.
CameraModel cameraModel(const RoomConfig& room, const CameraSection& camera);
RoomConfig parseRoomConfig(const std::string& yaml_text, const std::string& origin,
                           const std::string& base_dir = ".");

}  // namespace roomcast
