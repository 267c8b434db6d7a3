#include <gtest/gtest.h>

#include <filesystem>

#include "roomcast/common/room_config.hpp"

using roomcast::ConfigError;
using roomcast::parseRoomConfig;

namespace {
const char* kMinimal = R"(name: lab
cameras:
  - id: cam1
    calibration: calib/cam1.yml
  - id: cam2
    wide: true
director:
  min_shot_s: 3
)";

// Returns the error message of parsing `text`, or "" when it parses.
std::string errorOf(const std::string& text) {
  try {
    parseRoomConfig(text, "room.yaml", "/etc/roomcast");
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST(RoomConfig, DefaultsAndResolvedPaths) {
  auto cfg = parseRoomConfig(kMinimal, "room.yaml", "/etc/roomcast");
  ASSERT_EQ(cfg.cameras.size(), 2u);
  EXPECT_EQ(cfg.cameras[0].calibration, "/etc/roomcast/calib/cam1.yml");
  EXPECT_DOUBLE_EQ(cfg.director.min_shot_s, 3.0);
  EXPECT_EQ(cfg.director.wide_camera, "cam2");
  EXPECT_EQ(cfg.tracker.num_particles, 200);
  EXPECT_EQ(cfg.editor.listen_port, 7700);
}

TEST(RoomConfig, UnknownKeyNamesFileLineAndKey) {
  std::string text = kMinimal;
  text += "  min_shot: 2\n";  // line 9
  EXPECT_EQ(errorOf(text), "room.yaml:9: director.min_shot: unknown key");
}

TEST(RoomConfig, WrongTypeNamesKey) {
  EXPECT_EQ(errorOf("cameras:\n  - id: a\ndirector:\n  min_shot_s: two\n"),
            "room.yaml:4: director.min_shot_s: expected a number, got 'two'");
}

TEST(RoomConfig, MissingRequiredKey) {
  EXPECT_EQ(errorOf("cameras:\n  - calibration: x.yml\n"),
            "room.yaml:2: cameras[0].id: required key is missing");
  EXPECT_NE(errorOf("name: x\n").find("cameras: required key is missing"), std::string::npos);
}

TEST(RoomConfig, HttpHostsAreHostNames) {
  const auto cfg = parseRoomConfig(
      "cameras:\n  - id: a\neditor:\n  http_hosts: [lecture-pc.local, 10.0.0.2, \"[fe80::1]\"]\n",
      "room.yaml", "/etc/roomcast");
  EXPECT_EQ(cfg.editor.http_hosts,
            (std::vector<std::string>{"lecture-pc.local", "10.0.0.2", "[fe80::1]"}));
  EXPECT_TRUE(parseRoomConfig(kMinimal, "room.yaml", "/etc").editor.http_hosts.empty());
  for (const char* bad : {"http://lecture-pc.local", "lecture-pc.local:8080", "pc/x", "\"\""})
    EXPECT_EQ(errorOf(std::string("cameras:\n  - id: a\neditor:\n  http_hosts: [") + bad + "]\n")
                  .rfind("room.yaml:4: editor.http_hosts: '", 0),
              0u)
        << bad;
  EXPECT_EQ(errorOf("cameras:\n  - id: a\neditor:\n  http_hosts: lecture-pc\n"),
            "room.yaml:4: editor.http_hosts: expected a list of strings");
}

TEST(RoomConfig, PublicUrlIsASchemeHostAndPort) {
  const auto cfg = parseRoomConfig(
      "cameras:\n  - id: a\neditor:\n  public_url: https://lecture-pc.local:8080/\n", "room.yaml",
      "/etc/roomcast");
  EXPECT_EQ(cfg.editor.public_url, "https://lecture-pc.local:8080");  // the trailing / dropped
  EXPECT_TRUE(parseRoomConfig(kMinimal, "room.yaml", "/etc").editor.public_url.empty());
  for (const char* bad : {"lecture-pc.local:8080", "https://", "https://pc:8080/handheld",
                          "ftp://pc", "https://pc/?code=1"})
    EXPECT_EQ(errorOf(std::string("cameras:\n  - id: a\neditor:\n  public_url: ") + bad + "\n")
                  .rfind("room.yaml:4: editor.public_url: '", 0),
              0u)
        << bad;
}

TEST(RoomConfig, ConsensusKeysAreChecked) {
  EXPECT_EQ(errorOf("cameras:\n  - id: a\nepipolar:\n  head_height_m: [2.0, 1.0]\n"),
            "room.yaml:4: epipolar.head_height_m: the first value (min) must be below the second "
            "(max)");
  EXPECT_NE(errorOf("cameras:\n  - id: a\nepipolar:\n  head_radius_m: [0.05, 2]\n")
                .find("room.yaml:4: epipolar.head_radius_m: 2 is outside [0.01, 0.5]"),
            std::string::npos);
  EXPECT_NE(errorOf("cameras:\n  - id: a\nepipolar:\n  floor_area_m: [0, 0, -1, 5]\n")
                .find("room.yaml:4: epipolar.floor_area_m: expected [x_min, y_min, x_max, y_max]"),
            std::string::npos);
  EXPECT_NE(errorOf("cameras:\n  - id: a\nepipolar:\n  floor_area_m: [0, 0, 5]\n")
                .find("epipolar.floor_area_m"),
            std::string::npos);
  const auto cfg = roomcast::parseRoomConfig(
      "cameras:\n  - id: a\nepipolar:\n  head_height_m: [1.0, 2.0]\n  floor_area_m: [-1, -2, 3, "
      "4]\n  calibration_error_px: 25\n",
      "room.yaml");
  EXPECT_EQ(cfg.epipolar.head_height_m, cv::Vec2d(1.0, 2.0));
  EXPECT_EQ(cfg.epipolar.floor_area_m, cv::Vec4d(-1, -2, 3, 4));
  EXPECT_EQ(cfg.epipolar.calibration_error_px, 25);
}

TEST(RoomConfig, BadValues) {
  EXPECT_NE(errorOf("cameras:\n  - id: a\ntracker:\n  num_particles: 0\n")
                .find("room.yaml:4: tracker.num_particles: value 0 out of range"),
            std::string::npos);
  EXPECT_NE(errorOf("cameras:\n  - id: a\n  - id: a\n").find("duplicate camera id"),
            std::string::npos);
  EXPECT_NE(errorOf("cameras:\n  - id: a\neditor:\n  listen: nowhere\n")
                .find("editor.listen: expected HOST:PORT"),
            std::string::npos);
  EXPECT_NE(errorOf("cameras:\n  - id: a\ntracker:\n  color_space: lab\n").find("not one of"),
            std::string::npos);
  EXPECT_NE(
      errorOf("cameras:\n  - id: a\ndirector:\n  wide_camera: zz\n").find("no camera with id 'zz'"),
      std::string::npos);
  EXPECT_NE(errorOf("cameras:\n  - id: a\nheadpose:\n  reacquire_after_s: -1\n")
                .find("room.yaml:4: headpose.reacquire_after_s: value -1 out of range"),
            std::string::npos);
}

TEST(RoomConfig, UnauthenticatedConnectionCapsAreChecked) {
  const auto d = roomcast::parseRoomConfig("cameras:\n  - id: a\n", "room.yaml");
  EXPECT_EQ(d.editor.max_unauthenticated_connections, 64);
  EXPECT_EQ(d.editor.max_unauthenticated_per_address, 8);
  EXPECT_EQ(errorOf("cameras:\n  - id: a\neditor:\n  max_unauthenticated_connections: 4\n"
                    "  max_unauthenticated_per_address: 5\n"),
            "room.yaml:5: editor.max_unauthenticated_per_address: 5 is above "
            "editor.max_unauthenticated_connections (4)");
  EXPECT_NE(errorOf("cameras:\n  - id: a\neditor:\n  max_unauthenticated_connections: 0\n")
                .find("room.yaml:4: editor.max_unauthenticated_connections: value 0 out of range"),
            std::string::npos);
  // A total below the default per-address cap lowers that one with it.
  const auto small = roomcast::parseRoomConfig(
      "cameras:\n  - id: a\neditor:\n  max_unauthenticated_connections: 4\n", "room.yaml");
  EXPECT_EQ(small.editor.max_unauthenticated_per_address, 4);
}

TEST(RoomConfig, PairingLimitsRejectAbsurdValues) {
  const std::string pre = "cameras:\n  - id: a\neditor:\n";
  EXPECT_EQ(errorOf(pre + "  pairing_lockout_s: 0\n"),
            "room.yaml:4: editor.pairing_lockout_s: must be above 0 (a source's lockout after a "
            "wrong pairing code, doubled with each further one)");
  EXPECT_NE(errorOf(pre + "  pairing_lockout_s: -5\n")
                .find("room.yaml:4: editor.pairing_lockout_s: value -5 out of range"),
            std::string::npos);
  EXPECT_NE(errorOf(pre + "  pairing_lockout_s: 86401\n")
                .find("room.yaml:4: editor.pairing_lockout_s: value 86401 out of range"),
            std::string::npos);
  EXPECT_NE(errorOf(pre + "  pairing_code_s: 1\n  pairing_max_failures: 0\n")
                .find("room.yaml:4: editor.pairing_code_s: value 1 out of range"),
            std::string::npos);
  EXPECT_NE(errorOf(pre + "  pairing_max_failures: 0\n")
                .find("room.yaml:4: editor.pairing_max_failures: value 0 out of range"),
            std::string::npos);
  EXPECT_NE(errorOf(pre + "  pairing_max_failures: 21\n")
                .find("room.yaml:4: editor.pairing_max_failures: value 21 out of range"),
            std::string::npos);
  const auto cfg = parseRoomConfig(
      pre + "  pairing_max_failures: 20\n  pairing_lockout_s: 0.5\n  pairing_code_s: 60\n",
      "room.yaml");
  EXPECT_EQ(cfg.editor.pairing_max_failures, 20);
  EXPECT_DOUBLE_EQ(cfg.editor.pairing_lockout_s, 0.5);
  EXPECT_DOUBLE_EQ(cfg.editor.pairing_code_s, 60);
}

TEST(RoomConfig, HeadPoseSection) {
  auto cfg =
      parseRoomConfig("cameras:\n  - id: a\nheadpose:\n  enabled: true\n  reacquire_after_s: 0.5\n",
                      "room.yaml", "/etc/roomcast");
  EXPECT_TRUE(cfg.headpose.enabled);
  EXPECT_DOUBLE_EQ(cfg.headpose.reacquire_after_s, 0.5);
  EXPECT_DOUBLE_EQ(parseRoomConfig(kMinimal, "room.yaml", "/etc").headpose.reacquire_after_s, 0.0);
  EXPECT_DOUBLE_EQ(
      parseRoomConfig(kMinimal, "room.yaml", "/etc").headpose.colour_centre_in_head_m[2], -0.013);
  cfg = parseRoomConfig(
      "cameras:\n  - id: a\nheadpose:\n  colour_centre_in_head_m: [0.0, 0.02, -0.01]\n",
      "room.yaml", "/etc/roomcast");
  EXPECT_DOUBLE_EQ(cfg.headpose.colour_centre_in_head_m[1], 0.02);
  EXPECT_NE(errorOf("cameras:\n  - id: a\nheadpose:\n  colour_centre_in_head_m: [0, 0.5, 0]\n")
                .find("room.yaml:4: headpose.colour_centre_in_head_m: 0.5 m is not within 0.1 m"),
            std::string::npos);
  EXPECT_NE(errorOf("cameras:\n  - id: a\nheadpose:\n  colour_centre_in_head_m: [0, 0.01]\n")
                .find("room.yaml:4: headpose.colour_centre_in_head_m: expected 3 numbers"),
            std::string::npos);
}

TEST(RoomConfig, SyntaxErrorHasLine) {
  EXPECT_NE(errorOf("cameras:\n  - id: [a\n").find("room.yaml:"), std::string::npos);
}

TEST(RoomConfig, ExampleClassroomLoads) {
  auto cfg = roomcast::loadRoomConfig(ROOMCAST_SOURCE_DIR "/config/classroom.yaml");
  EXPECT_GE(cfg.cameras.size(), 3u);
  for (const auto& c : cfg.cameras) EXPECT_TRUE(c.pose.has_value()) << c.id;
  EXPECT_DOUBLE_EQ(cfg.epipolar.disagreement_sigmas, 5.0);
  EXPECT_DOUBLE_EQ(cfg.epipolar.disagreement_fraction, 0.7);
}

TEST(RoomConfig, HardSceneKeysBadValuesNameFileLineAndKey) {
  const std::string base = "cameras:\n  - id: a\nscene:\n";
  EXPECT_EQ(errorOf(base + "  wall_texture: /nonexistent/wall.jpg\n"),
            "room.yaml:4: scene.wall_texture: cannot read image '/nonexistent/wall.jpg': no such "
            "file");
  // A file that is not an image.
  const std::string not_image = ROOMCAST_SOURCE_DIR "/CMakeLists.txt";
  EXPECT_EQ(errorOf(base + "  floor_texture: " + not_image + "\n"),
            "room.yaml:4: scene.floor_texture: cannot read image '" + not_image +
                "': not an image OpenCV can decode");
  EXPECT_NE(errorOf(base + "  jpeg_quality: 101\n").find("room.yaml:4: scene.jpeg_quality: value"),
            std::string::npos);
  EXPECT_NE(errorOf(base + "  chairs: -1\n").find("room.yaml:4: scene.chairs: value -1 out of"),
            std::string::npos);
  EXPECT_NE(errorOf(base + "  distractor_path: zigzag\n")
                .find("room.yaml:4: scene.distractor_path: 'zigzag' is not one of"),
            std::string::npos);
  EXPECT_NE(errorOf(base + "  lecturer_path: around\n").find("room.yaml:4: scene.lecturer_path"),
            std::string::npos);
  EXPECT_NE(errorOf(base + "  fps: 30\n  motion_blur_s: 0.05\n")
                .find("room.yaml:5: scene.motion_blur_s: 0.05 s is longer than a frame"),
            std::string::npos);
  EXPECT_NE(errorOf(base + "  extrinsic_error_deg: 45\n")
                .find("room.yaml:4: scene.extrinsic_error_deg: value 45 out of range"),
            std::string::npos);
  EXPECT_NE(errorOf(base + "  clock_offset_frames: -1\n")
                .find("room.yaml:4: scene.clock_offset_frames: value -1 out of range"),
            std::string::npos);
}

TEST(RoomConfig, ExampleHardClassroomLoads) {
  if (!std::filesystem::exists("/usr/share/doc/opencv-doc/examples/data/building.jpg"))
    GTEST_SKIP() << "opencv-doc's images are not installed";
  auto cfg = roomcast::loadRoomConfig(ROOMCAST_SOURCE_DIR "/config/classroom-hard.yaml");
  EXPECT_EQ(cfg.cameras.size(), 4u);
  EXPECT_DOUBLE_EQ(cfg.scene.fps, 10.0);
  EXPECT_FALSE(cfg.scene.wall_texture.empty());
  EXPECT_GT(cfg.scene.chairs, 0);
  EXPECT_EQ(cfg.scene.distractor_look, "lecturer");
  EXPECT_GT(cfg.scene.jpeg_quality, 0);
  EXPECT_GT(cfg.scene.extrinsic_error_m, 0.0);
  EXPECT_GT(cfg.scene.clock_offset_frames, 0.0);
}

TEST(RoomConfig, MaxImagePixelsIsChecked) {
  EXPECT_EQ(parseRoomConfig("cameras:\n  - id: a\n", "room.yaml", "/etc/roomcast")
                .editor.max_image_pixels,
            roomcast::kDefaultMaxImagePixels);
  EXPECT_NE(errorOf("cameras:\n  - id: a\neditor:\n  max_image_pixels: 0\n")
                .find("room.yaml:4: editor.max_image_pixels: value 0 out of range"),
            std::string::npos);
}

TEST(RoomConfig, PointerRateKeysAreChecked) {
  const auto d = parseRoomConfig("cameras:\n  - id: a\n", "room.yaml", "/etc/roomcast");
  EXPECT_EQ(d.mouse.max_clicks_per_s, 10);
  EXPECT_EQ(d.mouse.max_wheel_steps_per_s, 30);
  const auto r = parseRoomConfig(
      "cameras:\n  - id: a\nmouse:\n  max_clicks_per_s: 5\n"
      "  max_wheel_steps_per_s: 20\n",
      "room.yaml", "/etc/roomcast");
  EXPECT_EQ(r.mouse.max_clicks_per_s, 5);
  EXPECT_EQ(r.mouse.max_wheel_steps_per_s, 20);
  EXPECT_NE(errorOf("cameras:\n  - id: a\nmouse:\n  max_clicks_per_s: 0\n")
                .find("room.yaml:4: mouse.max_clicks_per_s: value 0 out of range"),
            std::string::npos);
  EXPECT_NE(errorOf("cameras:\n  - id: a\nmouse:\n  max_wheel_steps_per_s: -3\n")
                .find("room.yaml:4: mouse.max_wheel_steps_per_s: value -3 out of range"),
            std::string::npos);
}

TEST(RoomConfig, OutputH264AndPublishAreChecked) {
  const auto d = parseRoomConfig("cameras:\n  - id: a\n", "room.yaml", "/etc/roomcast");
  EXPECT_EQ(d.output.h264.bitrate_kbps, 1000);
  EXPECT_EQ(d.output.h264.preset, "superfast");
  EXPECT_TRUE(d.output.publish.empty());
  const auto r = parseRoomConfig(
      "cameras:\n  - id: a\noutput:\n  h264:\n    bitrate_kbps: 2500\n    keyint_s: 2\n"
      "    preset: ultrafast\n    profile: baseline\n    width_px: 1280\n    height_px: 720\n"
      "  publish: [rtmp://127.0.0.1/live/key, 'srt://h:8890?streamid=x']\n",
      "room.yaml", "/etc/roomcast");
  EXPECT_EQ(r.output.h264.bitrate_kbps, 2500);
  EXPECT_EQ(r.output.h264.keyint_s, 2);
  EXPECT_EQ(r.output.h264.profile, "baseline");
  EXPECT_EQ(r.output.h264.width_px, 1280);
  EXPECT_EQ(r.output.publish.size(), 2u);
  EXPECT_EQ(
      errorOf("cameras:\n  - id: a\noutput:\n  h264:\n    width_px: 641\n    height_px: 480\n"),
      "room.yaml:5: output.h264.width_px: must be even and at least 16 (H.264 in 4:2:0), got "
      "641");
  EXPECT_EQ(errorOf("cameras:\n  - id: a\noutput:\n  h264:\n    height_px: 480\n"),
            "room.yaml:5: output.h264.width_px: give both width_px and height_px, or neither (the "
            "programme's own size)");
  EXPECT_NE(errorOf("cameras:\n  - id: a\noutput:\n  h264:\n    preset: placebo\n")
                .find("room.yaml:5: output.h264.preset:"),
            std::string::npos);
  EXPECT_NE(errorOf("cameras:\n  - id: a\noutput:\n  h264:\n    bitrat_kbps: 1\n")
                .find("room.yaml:5: output.h264.bitrat_kbps: unknown key"),
            std::string::npos);
  EXPECT_EQ(errorOf("cameras:\n  - id: a\noutput:\n  publish: [http://h/x]\n"),
            "room.yaml:4: output.publish: 'http://...' is not an rtmp://, rtmps://, rtsp:// or "
            "srt:// URL");
  EXPECT_EQ(errorOf("cameras:\n  - id: a\noutput:\n  publish: ['rtmp:///live']\n"),
            "room.yaml:4: output.publish: a rtmp:// URL without a host");
}
