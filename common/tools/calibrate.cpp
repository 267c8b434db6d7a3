// roomcast-calibrate: makes the calibration files the rest of roomcast loads.
//
//   roomcast-calibrate --left 'left*.jpg' --right 'right*.jpg' --board 9x6 --square-m 0.025
//                      -o stereo.yml [--out-dir DIR]
//       stereo calibration from chessboard image pairs (OpenCV: corners refined with
//       cornerSubPix, calibrateCamera per camera, then stereoCalibrate). Prints the RMS
//       reprojection error and the epipolar distances of the undistorted corners.
//   roomcast-calibrate check --stereo stereo.yml --left ... --right ... --board 9x6
//                      (or --stereo intrinsics.yml extrinsics.yml, or --cameras L.yml R.yml)
//       measures the epipolar distances of an existing calibration on image pairs.
//   roomcast-calibrate import --toml Calib_scene.toml --out-dir DIR [--world-offset-m DX,DY,DZ]
//       one camera file per camera from a Pose2Sim / Anipose TOML calibration or a
//       caliscope camera_array.toml.
//   roomcast-calibrate project --camera cam.yml --point X,Y,Z ...
//       prints where world points land in a camera's image (to check a calibration).
//   roomcast-calibrate triangulate --camera a.yml --pixel U,V --camera b.yml --pixel U,V ...
//       the world point seen at those pixels (N-view DLT) and its reprojection error.
//
// Figures go to stdout, progress to the log (stderr). Exit 0 on success, 2 on misuse or an
// unreadable input, 1 when the calibration itself fails (too few boards found).
#include <glob.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <toml++/toml.h>
#include <CLI/CLI.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "roomcast/common/camera.hpp"
#include "roomcast/common/log.hpp"

namespace {

constexpr const char* kProgram = "roomcast-calibrate";

// Bad input from the user (arguments, files): exit code 2.
struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// ---------------------------------------------------------------------------------------
// Image pairs and chessboard corners

std::vector<std::string> expandGlob(const std::string& pattern, const char* option) {
  glob_t g{};
  const int rc = ::glob(pattern.c_str(), 0, nullptr, &g);
  std::vector<std::string> paths;
  if (rc == 0)
    for (std::size_t i = 0; i < g.gl_pathc; ++i) paths.emplace_back(g.gl_pathv[i]);
  globfree(&g);
  if (paths.empty()) throw UsageError(std::string(option) + " '" + pattern + "' matches no file");
  std::sort(paths.begin(), paths.end());
  return paths;
}

// Image files named by --left or --right: quoted globs or the shell's expansion of one.
std::vector<std::string> expandImages(const std::vector<std::string>& args, const char* option) {
  std::vector<std::string> paths;
  for (const auto& a : args) {
    if (a.find_first_of("*?[") == std::string::npos) {
      if (!std::filesystem::is_regular_file(a))
        throw UsageError(std::string(option) + " " + a + ": no such file");
      paths.push_back(a);
    } else {
      const auto more = expandGlob(a, option);
      paths.insert(paths.end(), more.begin(), more.end());
    }
  }
  std::sort(paths.begin(), paths.end());
  paths.erase(std::unique(paths.begin(), paths.end()), paths.end());
  return paths;
}

// What tells the images of one camera apart: each path without the prefix and suffix that
// all of them share ("01" for .../left01.jpg among left*.jpg). Left and right images pair up
// by it, so left07.jpg goes with right07.jpg even when some numbers are missing.
std::vector<std::string> distinctParts(const std::vector<std::string>& paths) {
  std::size_t prefix = paths.front().size(), shortest = paths.front().size();
  for (const auto& p : paths) {
    shortest = std::min(shortest, p.size());
    std::size_t i = 0;
    while (i < prefix && i < p.size() && p[i] == paths.front()[i]) ++i;
    prefix = i;
  }
  std::size_t suffix = shortest - prefix;  // never overlapping the prefix
  for (const auto& p : paths) {
    const std::string& f = paths.front();
    std::size_t i = 0;
    while (i < suffix && p[p.size() - 1 - i] == f[f.size() - 1 - i]) ++i;
    suffix = i;
  }
  std::vector<std::string> parts;
  for (const auto& p : paths) parts.push_back(p.substr(prefix, p.size() - prefix - suffix));
  return parts;
}

struct ImagePair {
  std::string left, right;
};

std::vector<ImagePair> pairImages(const std::vector<std::string>& left_args,
                                  const std::vector<std::string>& right_args) {
  const auto lefts = expandImages(left_args, "--left");
  const auto rights = expandImages(right_args, "--right");
  const auto left_parts = distinctParts(lefts), right_parts = distinctParts(rights);
  std::map<std::string, std::string> right_by_part;
  for (std::size_t i = 0; i < rights.size(); ++i) right_by_part[right_parts[i]] = rights[i];
  std::vector<ImagePair> pairs;
  for (std::size_t i = 0; i < lefts.size(); ++i) {
    auto it = right_by_part.find(left_parts[i]);
    if (it == right_by_part.end()) {
      spdlog::warn("Left image {} has no right image named alike, skipping it", lefts[i]);
      continue;
    }
    pairs.push_back({lefts[i], it->second});
  }
  if (pairs.empty() && lefts.size() == rights.size()) {
    spdlog::info("No names pair up; pairing the {} images by sorted order", lefts.size());
    for (std::size_t i = 0; i < lefts.size(); ++i) pairs.push_back({lefts[i], rights[i]});
  }
  if (pairs.empty()) throw UsageError("no left image has a matching right image");
  return pairs;
}

cv::Size parseBoard(const std::string& spec) {
  int w = 0, h = 0;
  char x = 0, extra = 0;
  if (std::sscanf(spec.c_str(), "%d%c%d%c", &w, &x, &h, &extra) != 3 || (x != 'x' && x != 'X') ||
      w < 2 || h < 2)
    throw UsageError("--board '" + spec +
                     "' is not COLSxROWS of inner corners with both >= 2 (e.g. 9x6)");
  return {w, h};
}

// Corners of one image, refined to sub-pixel; empty when the board is not found. Small
// boards are searched again at twice the size, as OpenCV's stereo_calib sample does.
std::vector<cv::Point2f> findCorners(const cv::Mat& gray, cv::Size board) {
  std::vector<cv::Point2f> corners;
  for (int scale = 1; scale <= 2; ++scale) {
    cv::Mat img = gray;
    if (scale > 1) cv::resize(gray, img, cv::Size(), scale, scale, cv::INTER_LINEAR_EXACT);
    if (cv::findChessboardCorners(img, board, corners,
                                  cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE)) {
      for (auto& c : corners) c *= 1.0f / static_cast<float>(scale);
      cv::cornerSubPix(gray, corners, cv::Size(11, 11), cv::Size(-1, -1),
                       cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 30, 0.01));
      return corners;
    }
  }
  return {};
}

struct Detections {
  cv::Size image_size;
  std::vector<ImagePair> pairs;  // the pairs with a board in both images
  std::vector<std::vector<cv::Point2f>> left, right;
};

Detections detectBoards(const std::vector<ImagePair>& pairs, cv::Size board) {
  struct Loaded {
    ImagePair pair;
    cv::Mat left, right;
  };
  std::vector<Loaded> loaded;
  std::map<std::pair<int, int>, int> size_votes;
  for (const auto& p : pairs) {
    Loaded l{p, cv::imread(p.left, cv::IMREAD_GRAYSCALE),
             cv::imread(p.right, cv::IMREAD_GRAYSCALE)};
    if (l.left.empty()) throw UsageError(p.left + ": cannot read image");
    if (l.right.empty()) throw UsageError(p.right + ": cannot read image");
    if (l.left.size() != l.right.size()) {
      spdlog::warn("Pair {} / {} has two image sizes, skipping it", p.left, p.right);
      continue;
    }
    ++size_votes[{l.left.cols, l.left.rows}];
    loaded.push_back(std::move(l));
  }
  Detections d;
  if (loaded.empty()) return d;
  // The most common size is the camera's; a stray image of another size (Debian's
  // opencv-doc has left.jpg beside left01..14.jpg) is skipped rather than breaking the run.
  const auto best = std::max_element(size_votes.begin(), size_votes.end(),
                                     [](auto& a, auto& b) { return a.second < b.second; });
  d.image_size = {best->first.first, best->first.second};
  for (const auto& l : loaded) {
    if (l.left.size() != d.image_size) {
      spdlog::warn("Pair {} / {} is {}x{}, not {}x{} like the others, skipping it", l.pair.left,
                   l.pair.right, l.left.cols, l.left.rows, d.image_size.width, d.image_size.height);
      continue;
    }
    auto cl = findCorners(l.left, board);
    auto cr = cl.empty() ? std::vector<cv::Point2f>{} : findCorners(l.right, board);
    if (cl.empty() || cr.empty()) {
      spdlog::warn("No {}x{} board in {}, skipping the pair", board.width, board.height,
                   cl.empty() ? l.pair.left : l.pair.right);
      continue;
    }
    spdlog::debug("Board found in {} and {}", l.pair.left, l.pair.right);
    d.pairs.push_back(l.pair);
    d.left.push_back(std::move(cl));
    d.right.push_back(std::move(cr));
  }
  spdlog::info("Board found in {} of {} image pairs ({}x{} px)", d.pairs.size(), pairs.size(),
               d.image_size.width, d.image_size.height);
  return d;
}

// ---------------------------------------------------------------------------------------
// Figures

struct EpipolarStats {
  double mean_px = 0, p95_px = 0, max_px = 0;
  std::size_t lines = 0;
};

// Distances of the undistorted corners to the epipolar lines of the other image's
// undistorted corners, both ways (two distances per corner pair).
EpipolarStats epipolarStats(const roomcast::CameraModel& left, const roomcast::CameraModel& right,
                            const Detections& d) {
  const cv::Matx33d F = roomcast::fundamentalMatrix(left, right);
  std::vector<double> dist;
  for (std::size_t v = 0; v < d.left.size(); ++v) {
    for (std::size_t i = 0; i < d.left[v].size(); ++i) {
      const cv::Point2d ul = left.undistortPixel(d.left[v][i]);
      const cv::Point2d ur = right.undistortPixel(d.right[v][i]);
      dist.push_back(roomcast::pointLineDistance(roomcast::epipolarLine(F, ul), ur));
      dist.push_back(roomcast::pointLineDistance(roomcast::epipolarLine(F.t(), ur), ul));
    }
  }
  EpipolarStats s;
  if (dist.empty()) return s;
  s.lines = dist.size();
  for (double x : dist) s.mean_px += x;
  s.mean_px /= static_cast<double>(dist.size());
  std::sort(dist.begin(), dist.end());
  s.p95_px =
      dist[std::min(dist.size() - 1, static_cast<std::size_t>(std::ceil(0.95 * dist.size())) - 1)];
  s.max_px = dist.back();
  return s;
}

void printEpipolar(const EpipolarStats& s) {
  std::printf(
      "epipolar distance (undistorted corners to the lines of F, %zu lines): mean %.4f px,"
      " p95 %.4f px, max %.4f px\n",
      s.lines, s.mean_px, s.p95_px, s.max_px);
  // OpenCV's stereo_calib sample prints the sum of both directions per corner pair.
  std::printf(
      "epipolar error as OpenCV's stereo_calib sample prints it (both directions summed):"
      " %.4f px\n",
      2 * s.mean_px);
}

// ---------------------------------------------------------------------------------------
// Commands

struct BoardOptions {
  std::vector<std::string> left_images, right_images;  // globs or files
  std::string board = "9x6";
};

void addBoardOptions(CLI::App& app, BoardOptions& o) {
  app.add_option("--left", o.left_images, "left images: a quoted glob ('left*.jpg') or files")
      ->required();
  app.add_option("--right", o.right_images, "right images: a quoted glob ('right*.jpg') or files")
      ->required();
  app.add_option("--board", o.board, "inner corners of the chessboard, COLSxROWS")
      ->capture_default_str();
}

Detections detectOrFail(const BoardOptions& o, cv::Size board) {
  const auto pairs = pairImages(o.left_images, o.right_images);
  Detections d = detectBoards(pairs, board);
  if (d.pairs.size() < 3)
    throw std::runtime_error(
        "the board was found in only " + std::to_string(d.pairs.size()) +
        " image pairs; at least 3 are needed" +
        (d.pairs.empty() ? " (is --board COLSxROWS of inner corners right?)" : ""));
  return d;
}

struct StereoOptions {
  BoardOptions board;
  double square_m = 0.025;
  std::string output, out_dir, left_id = "left", right_id = "right";
};

int runStereo(const StereoOptions& o) {
  const cv::Size board = parseBoard(o.board.board);
  if (!(o.square_m > 0)) throw UsageError("--square-m must be > 0");
  Detections d = detectOrFail(o.board, board);

  std::vector<cv::Point3f> grid;
  for (int r = 0; r < board.height; ++r)
    for (int c = 0; c < board.width; ++c)
      grid.emplace_back(static_cast<float>(c * o.square_m), static_cast<float>(r * o.square_m),
                        0.f);
  const std::vector<std::vector<cv::Point3f>> object(d.pairs.size(), grid);

  // Each camera alone first (5-coefficient model), then both together starting from there.
  cv::Mat K[2], D[2];
  double mono_rms[2];
  for (int k = 0; k < 2; ++k) {
    std::vector<cv::Mat> rvecs, tvecs;
    mono_rms[k] = cv::calibrateCamera(object, k == 0 ? d.left : d.right, d.image_size, K[k], D[k],
                                      rvecs, tvecs);
    spdlog::info("Calibrated the {} camera alone: RMS {:.4f} px, fx {:.1f} px",
                 k ? "right" : "left", mono_rms[k], K[k].at<double>(0, 0));
  }
  cv::Mat R, T, E, F;
  const double rms = cv::stereoCalibrate(
      object, d.left, d.right, K[0], D[0], K[1], D[1], d.image_size, R, T, E, F,
      cv::CALIB_USE_INTRINSIC_GUESS,
      cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 100, 1e-5));

  roomcast::CameraModel left, right;
  left.id = o.left_id;
  right.id = o.right_id;
  left.image_size = right.image_size = d.image_size;
  left.K = cv::Matx33d(K[0]);
  right.K = cv::Matx33d(K[1]);
  left.distortion.assign(D[0].begin<double>(), D[0].end<double>());
  right.distortion.assign(D[1].begin<double>(), D[1].end<double>());
  right.R = cv::Matx33d(R);
  right.t = cv::Vec3d(T);
  const EpipolarStats s = epipolarStats(left, right, d);

  std::printf("pairs used: %zu, image %dx%d, board %dx%d, square %.4f m\n", d.pairs.size(),
              d.image_size.width, d.image_size.height, board.width, board.height, o.square_m);
  std::printf("RMS reprojection error: %.4f px (left alone %.4f px, right alone %.4f px)\n", rms,
              mono_rms[0], mono_rms[1]);
  printEpipolar(s);
  std::printf("baseline: %.4f m\n", cv::norm(right.centre()));

  if (!o.output.empty()) {
    // The stereo_calib sample's intrinsics.yml + extrinsics.yml in one file, plus the size.
    cv::Mat R1, R2, P1, P2, Q;
    cv::stereoRectify(K[0], D[0], K[1], D[1], d.image_size, R, T, R1, R2, P1, P2, Q,
                      cv::CALIB_ZERO_DISPARITY, 1, d.image_size);
    cv::FileStorage fs(o.output, cv::FileStorage::WRITE);
    if (!fs.isOpened()) throw UsageError(o.output + ": cannot write");
    fs << "image_width" << d.image_size.width << "image_height" << d.image_size.height;
    fs << "M1" << K[0] << "D1" << D[0] << "M2" << K[1] << "D2" << D[1];
    fs << "R" << R << "T" << T << "E" << E << "F" << F;
    fs << "R1" << R1 << "R2" << R2 << "P1" << P1 << "P2" << P2 << "Q" << Q;
    fs << "board_width" << board.width << "board_height" << board.height << "square_size_m"
       << o.square_m << "pairs" << static_cast<int>(d.pairs.size());
    fs << "rms_px" << rms << "epipolar_mean_px" << s.mean_px << "epipolar_p95_px" << s.p95_px;
    fs.release();
    spdlog::info("Wrote the stereo calibration to {}", o.output);
  }
  if (!o.out_dir.empty()) {
    std::filesystem::create_directories(o.out_dir);
    for (const auto* cam : {&left, &right}) {
      const std::string path = (std::filesystem::path(o.out_dir) / (cam->id + ".yml")).string();
      roomcast::saveCamera(*cam, path);
      spdlog::info("Wrote camera {} to {}", cam->id, path);
    }
  }
  return 0;
}

struct CheckOptions {
  BoardOptions board;
  std::vector<std::string> stereo;  // one stereo file, or intrinsics.yml + extrinsics.yml
  std::vector<std::string> cameras;
};

int runCheck(const CheckOptions& o) {
  const cv::Size board = parseBoard(o.board.board);
  roomcast::CameraModel left, right;
  try {
    if (!o.stereo.empty()) {
      std::tie(left, right) = o.stereo.size() == 1 ? roomcast::loadStereo(o.stereo[0])
                                                   : roomcast::loadStereo(o.stereo[0], o.stereo[1]);
    } else {
      left = roomcast::loadCamera(o.cameras.at(0));
      right = roomcast::loadCamera(o.cameras.at(1));
    }
  } catch (const std::runtime_error& e) {
    throw UsageError(e.what());
  }
  Detections d = detectOrFail(o.board, board);
  // Files without image_width/height get a size guessed from the principal point, a few
  // percent off: only a clearly different size is worth a warning.
  if (std::abs(d.image_size.width - left.image_size.width) > d.image_size.width / 10 ||
      std::abs(d.image_size.height - left.image_size.height) > d.image_size.height / 10)
    spdlog::warn("The images are {}x{} but the calibration is for {}x{}; checking anyway",
                 d.image_size.width, d.image_size.height, left.image_size.width,
                 left.image_size.height);
  std::printf("pairs used: %zu\n", d.pairs.size());
  printEpipolar(epipolarStats(left, right, d));
  return 0;
}

// TOML calibrations of other tools, one table per camera with size, matrix, distortions,
// rotation and translation (world to camera: x_cam = R X + t, metres), fisheye:
//   - Pose2Sim / Anipose: top-level tables [cam_N] or [int_camNN_img] with a `name`, the
//     rotation a Rodrigues vector;
//   - caliscope (mprib/caliscope camera_array.toml): tables [cameras.N] with `cam_id`, the
//     rotation a 3x3 matrix, `ignore = true` for a camera left out (skipped here), and
//     `rotation_count`, the quarter turns caliscope's GUI applies for display only: its
//     calibration is in the video's own pixels, so it is reported and otherwise ignored.
struct ImportOptions {
  std::string toml, out_dir;
  // Added to every world point (X' = X + d, so t' = t - R d): caliscope's and Anipose's world
  // origin is wherever the board lay, while roomcast's consensus wants the floor at z = 0.
  std::vector<double> world_offset_m;
};

// "FILE:LINE: [table] " for messages about a node (LINE of the node itself, else of its table).
std::string whereOf(const std::string& file, const std::string& table, const toml::node* node,
                    const toml::node& fallback) {
  const auto& src = (node ? node : &fallback)->source().begin;
  return file + ":" + std::to_string(src.line) + ": [" + table + "]";
}

std::vector<double> numbers(const toml::table& t, const char* key, const std::string& file,
                            const std::string& table) {
  const toml::node* node = t.get(key);
  const std::string where = whereOf(file, table, node, t);
  const toml::array* arr = node ? node->as_array() : nullptr;
  if (!node) throw UsageError(where + ": missing key '" + key + "'");
  if (!arr) throw UsageError(where + ": key '" + key + "' is not an array");
  std::vector<double> out;
  for (const auto& v : *arr) {
    if (const toml::array* row = v.as_array()) {  // nested rows (a matrix)
      for (const auto& x : *row) {
        auto d = x.value<double>();
        if (!d) throw UsageError(where + ": key '" + key + "' holds a non-number");
        out.push_back(*d);
      }
    } else {
      auto d = v.value<double>();
      if (!d) throw UsageError(where + ": key '" + key + "' holds a non-number");
      out.push_back(*d);
    }
  }
  return out;
}

// "int_cam01_img" (Pose2Sim) -> "cam01"; "A" (Anipose) stays "A".
std::string cameraIdFromName(std::string name) {
  if (name.rfind("int_", 0) == 0) name = name.substr(4);
  if (name.size() > 4 && name.compare(name.size() - 4, 4, "_img") == 0)
    name = name.substr(0, name.size() - 4);
  std::replace_if(
      name.begin(), name.end(), [](char c) { return c == '/' || c == ' '; }, '_');
  return name;
}

// One camera table. `caliscope` selects its naming (cam_<cam_id>, like its cam_N.mp4) and keys.
std::optional<roomcast::CameraModel> importCamera(const toml::table& t, const std::string& key,
                                                  bool caliscope, const std::string& file) {
  const std::string table = caliscope ? "cameras." + key : key;
  auto where = [&](const char* k) { return whereOf(file, table, t.get(k), t); };
  if (t.get("fisheye") && t.get("fisheye")->value_or(false))
    throw UsageError(where("fisheye") + ": fisheye calibrations are not supported");
  roomcast::CameraModel cam;
  if (caliscope) {
    std::string id = key;
    if (const toml::node* n = t.get("cam_id")) {
      auto v = n->value<int64_t>();
      if (!v) throw UsageError(where("cam_id") + ": key 'cam_id' is not an integer");
      id = std::to_string(*v);
    }
    cam.id = "cam_" + id;
    if (const toml::node* n = t.get("ignore"); n && n->value_or(false)) {
      spdlog::info("Camera {} ({}) has ignore = true; not imported", cam.id, where("ignore"));
      return std::nullopt;
    }
    if (!t.contains("matrix"))
      throw UsageError(where("matrix") + ": camera " + cam.id +
                       " has no 'matrix' (no intrinsic calibration yet)");
    if (!t.contains("rotation") || !t.contains("translation"))
      throw UsageError(where("rotation") + ": camera " + cam.id +
                       " has no 'rotation'/'translation' (not posed by an extrinsic calibration)");
  } else {
    cam.id = cameraIdFromName(t.get("name") ? t.get("name")->value_or(key) : key);
  }
  const auto size = numbers(t, "size", file, table);
  const auto K = numbers(t, "matrix", file, table);
  const auto dist = numbers(t, "distortions", file, table);
  const auto rot = numbers(t, "rotation", file, table);
  const auto tr = numbers(t, "translation", file, table);
  if (size.size() != 2 || size[0] < 1 || size[1] < 1)
    throw UsageError(where("size") + ": 'size' is not [width, height]");
  if (K.size() != 9) throw UsageError(where("matrix") + ": 'matrix' is not 3x3");
  if (!(K[0] > 0 && K[4] > 0))
    throw UsageError(where("matrix") + ": 'matrix' has a focal length <= 0");
  if (dist.size() != 4 && dist.size() != 5 && dist.size() != 8 && dist.size() != 12 &&
      dist.size() != 14)
    throw UsageError(where("distortions") + ": 'distortions' must have 4, 5, 8, 12 or 14 numbers");
  if (rot.size() != 3 && rot.size() != 9)
    throw UsageError(where("rotation") + ": 'rotation' is neither a Rodrigues vector nor 3x3");
  if (tr.size() != 3) throw UsageError(where("translation") + ": 'translation' is not 3 numbers");
  cam.image_size = {static_cast<int>(std::lround(size[0])), static_cast<int>(std::lround(size[1]))};
  cam.K = cv::Matx33d(K.data());
  cam.distortion = dist;
  if (rot.size() == 3) {
    cv::Rodrigues(cv::Vec3d(rot[0], rot[1], rot[2]), cam.R);
  } else {
    cam.R = cv::Matx33d(rot.data());
    // A matrix that is not a rotation (a transposed row typo, a scale) would project
    // everything wrongly without a word: R Rᵀ = I and det R = +1 to 1e-3.
    const double off = cv::norm(cam.R * cam.R.t() - cv::Matx33d::eye(), cv::NORM_INF);
    if (off > 1e-3 || std::abs(cv::determinant(cam.R) - 1.0) > 1e-3)
      throw UsageError(
          where("rotation") + ": 'rotation' is not a rotation matrix (R Rt differs from I by " +
          std::to_string(off) + ", det " + std::to_string(cv::determinant(cam.R)) + ")");
  }
  cam.t = {tr[0], tr[1], tr[2]};
  if (caliscope) {
    if (const toml::node* n = t.get("rotation_count")) {
      const auto q = n->value<int64_t>();
      if (!q) throw UsageError(where("rotation_count") + ": 'rotation_count' is not an integer");
      if (*q % 4 != 0)
        spdlog::info(
            "Camera {}: rotation_count = {} (caliscope turns its image for display "
            "only; the calibration is in the video's own pixels, imported as is)",
            cam.id, *q);
    }
  }
  return cam;
}

// roomcast's consensus takes the world's z as up with the floor at z = 0 (head_height_m);
// other tools put the origin where the board lay. A valid calibration in such a frame makes the
// geometry cue reject every real head without a word, so say so here: a camera below z = 0,
// or cameras whose image-up direction (-y of the image) is on average far from +z.
void warnAboutWorldFrame(const std::vector<roomcast::CameraModel>& cams, const std::string& file) {
  cv::Vec3d up{0, 0, 0};
  for (const auto& cam : cams) {
    up += cam.R.t() * cv::Vec3d(0, -1, 0);
    const cv::Vec3d c = cam.centre();
    if (c[2] < 0)
      spdlog::warn(
          "{}: camera {} is {:.2f} m below z = 0; roomcast takes z = 0 as the floor "
          "(epipolar.head_height_m): is the world's origin where a board lay? Move it "
          "with --world-offset-m 0,0,H",
          file, cam.id, -c[2]);
  }
  const double n = cv::norm(up);
  if (n > 0 && up[2] / n < 0.7)
    spdlog::warn(
        "{}: the cameras' image-up direction is on average {:.0f} degrees from the "
        "world's +z; roomcast takes z as up (epipolar.head_height_m)",
        file, std::acos(std::clamp(up[2] / n, -1.0, 1.0)) * 180 / M_PI);
}

int runImport(const ImportOptions& o) {
  if (!std::ifstream(o.toml).good())
    throw UsageError(o.toml + ": cannot open: " + std::strerror(errno));
  toml::table root;
  try {
    root = toml::parse_file(o.toml);
  } catch (const toml::parse_error& e) {
    const auto& where = e.source().begin;
    throw UsageError(o.toml + ":" + std::to_string(where.line) + ": " +
                     std::string(e.description()));
  }
  std::vector<roomcast::CameraModel> cams;
  // caliscope's camera_array.toml nests the cameras under [cameras.N]; the others put them
  // at the top level. A [cameras] table whose entries are tables is caliscope's.
  const toml::table* nested = root.get("cameras") ? root.get("cameras")->as_table() : nullptr;
  const bool caliscope = nested && std::any_of(nested->begin(), nested->end(),
                                               [](const auto& kv) { return kv.second.is_table(); });
  const toml::table& tables = caliscope ? *nested : root;
  for (const auto& [key, node] : tables) {
    const toml::table* t = node.as_table();
    if (!t) continue;
    if (!caliscope && !t->contains("matrix")) continue;  // [metadata] and the like
    auto cam = importCamera(*t, std::string(key.str()), caliscope, o.toml);
    if (!cam) {
      continue;
    }
    for (const auto& other : cams)
      if (other.id == cam->id) throw UsageError(o.toml + ": two cameras are named " + cam->id);
    cams.push_back(std::move(*cam));
  }
  if (cams.empty())
    throw UsageError(o.toml + (caliscope ? ": every camera under [cameras] has ignore = true"
                                         : ": no camera table (with a 'matrix' key) found"));
  if (!o.world_offset_m.empty()) {
    const auto& d = o.world_offset_m;
    if (d.size() != 3 || !std::isfinite(d[0]) || !std::isfinite(d[1]) || !std::isfinite(d[2]) ||
        std::abs(d[0]) > 1000 || std::abs(d[1]) > 1000 || std::abs(d[2]) > 1000)
      throw UsageError("--world-offset-m: expected DX,DY,DZ, finite metres within +-1000");
    for (auto& cam : cams) cam.t -= cam.R * cv::Vec3d(d[0], d[1], d[2]);
  }
  warnAboutWorldFrame(cams, o.toml);
  std::filesystem::create_directories(o.out_dir);
  for (const auto& cam : cams) {
    const std::string path = (std::filesystem::path(o.out_dir) / (cam.id + ".yml")).string();
    roomcast::saveCamera(cam, path);
    const cv::Vec3d c = cam.centre();
    spdlog::info("Imported camera {} ({}x{}, centre {:.3f} {:.3f} {:.3f} m) to {}", cam.id,
                 cam.image_size.width, cam.image_size.height, c[0], c[1], c[2], path);
    std::printf("%s\n", path.c_str());
  }
  return 0;
}

struct ProjectOptions {
  std::string camera;
  std::vector<std::vector<double>> points;
};

int runProject(const ProjectOptions& o) {
  roomcast::CameraModel cam;
  try {
    cam = roomcast::loadCamera(o.camera);
  } catch (const std::runtime_error& e) {
    throw UsageError(e.what());
  }
  for (const auto& p : o.points) {
    if (p.size() != 3) throw UsageError("--point needs X,Y,Z");
    auto px = cam.project({p[0], p[1], p[2]});
    if (px)
      std::printf("%g %g %g %.3f %.3f\n", p[0], p[1], p[2], px->x, px->y);
    else
      std::printf("%g %g %g behind\n", p[0], p[1], p[2]);
  }
  return 0;
}

struct TriangulateOptions {
  std::vector<std::string> cameras;
  std::vector<std::vector<double>> pixels;
};

int runTriangulate(const TriangulateOptions& o) {
  if (o.cameras.size() != o.pixels.size())
    throw UsageError("give one --pixel per --camera (" + std::to_string(o.cameras.size()) +
                     " cameras, " + std::to_string(o.pixels.size()) + " pixels)");
  if (o.cameras.size() < 2) throw UsageError("triangulation needs at least two views");
  std::vector<roomcast::CameraModel> cams;
  std::vector<cv::Point2d> pixels;
  for (std::size_t i = 0; i < o.cameras.size(); ++i) {
    try {
      cams.push_back(roomcast::loadCamera(o.cameras[i]));
    } catch (const std::runtime_error& e) {
      throw UsageError(e.what());
    }
    if (o.pixels[i].size() != 2) throw UsageError("--pixel needs U,V");
    pixels.emplace_back(o.pixels[i][0], o.pixels[i][1]);
  }
  auto X = roomcast::triangulate(cams, pixels);
  if (!X) throw std::runtime_error("the views do not determine a point (point at infinity)");
  std::printf("%.4f %.4f %.4f reprojection RMS %.3f px\n", (*X)[0], (*X)[1], (*X)[2],
              roomcast::reprojectionRms(cams, pixels, *X));
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "roomcast-calibrate: stereo calibration from chessboard pairs, checks, and import of "
      "calibrations made by other tools. Writes OpenCV FileStorage YAML."};
  std::string log_level = "info";
  app.add_option("--log-level", log_level, "trace, debug, info, warn, error, off")
      ->capture_default_str();

  StereoOptions stereo;
  addBoardOptions(app, stereo.board);
  // --left/--right belong to the stereo run only: required unless a subcommand runs.
  for (const char* name : {"--left", "--right"}) app.get_option(name)->required(false);
  app.add_option("--square-m", stereo.square_m, "side of one chessboard square (m)")
      ->capture_default_str();
  app.add_option("-o,--output", stereo.output,
                 "stereo file to write (M1 D1 M2 D2 R T ..., as OpenCV's stereo_calib sample)");
  app.add_option("--out-dir", stereo.out_dir, "also write one camera file per camera here");
  app.add_option("--left-id", stereo.left_id, "camera id of the left camera")
      ->capture_default_str();
  app.add_option("--right-id", stereo.right_id, "camera id of the right camera")
      ->capture_default_str();

  CheckOptions check;
  CLI::App* check_cmd = app.add_subcommand(
      "check", "epipolar distances of an existing stereo calibration on image pairs");
  addBoardOptions(*check_cmd, check.board);
  auto* stereo_opt =
      check_cmd
          ->add_option(
              "--stereo", check.stereo,
              "stereo file (M1 D1 M2 D2 R T), or the sample's intrinsics.yml extrinsics.yml")
          ->expected(1, 2);
  check_cmd->add_option("--cameras", check.cameras, "two camera files, left then right")
      ->expected(2)
      ->excludes(stereo_opt);

  ImportOptions import;
  CLI::App* import_cmd =
      app.add_subcommand("import", "one camera file per camera from another tool's calibration");
  import_cmd
      ->add_option("--toml", import.toml,
                   "Pose2Sim / Anipose calibration (Calib_*.toml) or caliscope camera_array.toml")
      ->required();
  import_cmd->add_option("--out-dir", import.out_dir, "folder for the camera files (<id>.yml)")
      ->required();
  import_cmd
      ->add_option("--world-offset-m", import.world_offset_m,
                   "DX,DY,DZ added to every world point, e.g. 0,0,1.2 to put a floor 1.2 m "
                   "below the board's origin at z = 0 (default: the file's frame)")
      ->delimiter(',')
      ->expected(3);

  ProjectOptions project;
  CLI::App* project_cmd =
      app.add_subcommand("project", "print where world points land in a camera's image");
  project_cmd->add_option("--camera", project.camera, "camera file")->required();
  project_cmd->add_option("--point", project.points, "world point X,Y,Z in metres (repeatable)")
      ->required()
      ->delimiter(',')
      ->expected(3);

  TriangulateOptions tri;
  CLI::App* tri_cmd = app.add_subcommand(
      "triangulate", "the world point seen at the given pixels (N-view DLT), and its error");
  tri_cmd->add_option("--camera", tri.cameras, "camera file (repeatable, one per --pixel)")
      ->required();
  tri_cmd->add_option("--pixel", tri.pixels, "pixel U,V in that camera's image (repeatable)")
      ->required()
      ->delimiter(',')
      ->expected(2);
  app.require_subcommand(0, 1);

  try {
    app.parse(argc, argv);
    if (check_cmd->parsed() && check.stereo.empty() && check.cameras.empty())
      throw UsageError("check needs --stereo FILE or --cameras LEFT RIGHT");
    if (app.get_subcommands().empty() &&
        (stereo.board.left_images.empty() || stereo.board.right_images.empty()))
      throw UsageError("--left and --right are required (or a subcommand)");
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::cerr << kProgram << ": " << e.what() << " (see --help)\n";
    return 2;
  } catch (const UsageError& e) {
    std::cerr << kProgram << ": " << e.what() << " (see --help)\n";
    return 2;
  }
  roomcast::initLogging(kProgram, log_level);
  try {
    if (import_cmd->parsed()) return runImport(import);
    if (project_cmd->parsed()) return runProject(project);
    if (tri_cmd->parsed()) return runTriangulate(tri);
    if (check_cmd->parsed()) return runCheck(check);
    return runStereo(stereo);
  } catch (const UsageError& e) {
    std::cerr << kProgram << ": " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << kProgram << ": " << e.what() << "\n";
    return 1;
  }
}
