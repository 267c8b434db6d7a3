// The synthetic classroom's scene (SyntheticScene::Impl): the cameras, each camera's
// background (the static room traced once per pixel, with the camera's colour gain, and its
// depth), the people of one frame as primitives, the frame's render (the people ray-cast over
// the background within their silhouettes' rectangles, then the sensor noise) and the truth.
// The parts it is built of are under scene/. Immutable after construction: render() and
// truth() may run on several threads at once (each thread has its own scratch buffers).
#include "roomcast/common/synthetic_scene.hpp"

#include <algorithm>
#include <cmath>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>

#include "scene/conic_silhouette.hpp"
#include "scene/motion.hpp"
#include "scene/noise.hpp"
#include "scene/person.hpp"
#include "scene/primitive.hpp"
#include "scene/room.hpp"
#include "scene/scene_math.hpp"
#include "scene/sensor_noise.hpp"

namespace roomcast {

namespace {

using scene::kDeg;
using scene::kFar;
using scene::kPi;
using scene::Material;
using scene::PersonPose;
using scene::PreparedPrimitive;
using scene::Primitive;

constexpr double kFaceVisibleMaxDeg = 75.0;  // beyond this the face is seen from the side
constexpr double kFaceVisibleMinFraction = 0.5;

std::vector<CameraModel> cameraModels(const RoomConfig& room) {
  std::vector<CameraModel> out;
  for (const auto& c : room.cameras) out.push_back(cameraModel(room, c));
  return out;
}

// The cameras as they really stand: each moved by scene.extrinsic_error_m in a seeded
// direction and turned by scene.extrinsic_error_deg about a seeded axis, against the nominal
// pose (its calibration) that the editor and the evals use. Exactly the nominal cameras when
// both are 0.
std::vector<CameraModel> perturbedCameras(const std::vector<CameraModel>& nominal,
                                          const SceneSection& sc, std::uint64_t seed) {
  if (sc.extrinsic_error_m <= 0 && sc.extrinsic_error_deg <= 0) return nominal;
  auto direction = [&](std::int64_t salt, std::int64_t ci) {
    const double z = 2 * scene::hash01(seed, salt, ci) - 1;
    const double a = 2 * kPi * scene::hash01(seed, salt + 1, ci);
    const double r = std::sqrt(std::max(0.0, 1 - z * z));
    return cv::Vec3d(r * std::cos(a), r * std::sin(a), z);
  };
  std::vector<CameraModel> out = nominal;
  for (std::size_t i = 0; i < out.size(); ++i) {
    CameraModel& cam = out[i];
    const auto ci = static_cast<std::int64_t>(i);
    const cv::Vec3d centre = cam.centre() + direction(301, ci) * sc.extrinsic_error_m;
    cv::Matx33d turn;
    cv::Rodrigues(direction(303, ci) * (sc.extrinsic_error_deg * kDeg), turn);
    cam.R = turn * cam.R;
    cam.t = -(cam.R * centre);
  }
  return out;
}

// Each camera's colour gain: its color_gain times a seeded exposure (2^[-range, range] stops)
// and white balance (1 +- range per channel); exactly color_gain when both ranges are 0.
std::vector<cv::Vec3d> cameraGains(const RoomConfig& room, std::uint64_t seed) {
  std::vector<cv::Vec3d> out;
  const SceneSection& sc = room.scene;
  for (std::size_t i = 0; i < room.cameras.size(); ++i) {
    cv::Vec3d g = room.cameras[i].color_gain;
    const auto ci = static_cast<std::int64_t>(i);
    if (sc.exposure_range_stops > 0)
      g *= std::exp2(sc.exposure_range_stops * (2 * scene::hash01(seed, 311, ci) - 1));
    if (sc.white_balance_range > 0)
      for (int k = 0; k < 3; ++k)
        g[k] *= 1 + sc.white_balance_range * (2 * scene::hash01(seed, 313 + k, ci) - 1);
    out.push_back(g);
  }
  return out;
}

// Each camera's clock offset in frames: its frame k shows the scene at frame k + offset.
std::vector<double> clockOffsets(const RoomConfig& room, std::uint64_t seed) {
  std::vector<double> out;
  for (std::size_t i = 0; i < room.cameras.size(); ++i)
    out.push_back(room.scene.clock_offset_frames > 0
                      ? room.scene.clock_offset_frames *
                            (2 * scene::hash01(seed, 321, static_cast<std::int64_t>(i)) - 1)
                      : 0.0);
  return out;
}

std::vector<cv::Vec3d> cameraCentres(const std::vector<CameraModel>& cameras) {
  std::vector<cv::Vec3d> out;
  for (const auto& cam : cameras) out.push_back(cam.centre());
  return out;
}

std::size_t largestImageBytes(const std::vector<CameraModel>& cameras) {
  std::size_t max_bytes = 0;
  for (const auto& cam : cameras)
    max_bytes = std::max(max_bytes, static_cast<std::size_t>(cam.image_size.area()) * 3);
  return max_bytes;
}

// Colour (with the camera's colour gain) of primitive q where the ray d hits it at distance t.
// A local free function, so that the compiler inlines it into the render's pixel loop.
cv::Vec3f shade(const PreparedPrimitive& q, const cv::Vec3f& d, float t, const cv::Vec3d& gain) {
  const Primitive& p = *q.prim;
  cv::Vec3f n;
  cv::Vec3f colour = q.colour;
  if (!p.capsule) {
    const cv::Vec3f local = q.o_local + (q.m * d) * t;  // on the unit sphere
    n = q.normal * local;
    if (p.material == Material::kHead) {
      const double az = std::atan2(local[0], local[1]);
      const double el = std::asin(std::clamp(static_cast<double>(local[2]), -1.0, 1.0));
      colour = cv::Vec3f(scene::mul(scene::headAlbedo(scene::personLook(p.person), az, el), gain));
    }
  } else {
    const cv::Vec3f qa = q.oa + d * t;  // hit point relative to the segment start
    const float h = std::clamp(qa.dot(q.ba) / q.baba, 0.0f, 1.0f);
    n = qa - q.ba * h;
  }
  n *= 1.0f / std::sqrt(n.dot(n));
  const float s =
      0.36f + 0.45f * std::max(0.0f, n.dot(scene::kLightF)) + 0.3f * std::max(0.0f, -n.dot(d));
  return colour * s;
}

}  // namespace

struct SyntheticScene::Impl {
  RoomConfig room;
  std::uint64_t seed;
  std::vector<CameraModel> cameras;  // nominal: what the calibration says
  std::vector<CameraModel> views;    // as rendered (scene.extrinsic_error_*)
  std::vector<cv::Vec3d> centres;    // of the views
  std::vector<cv::Vec3d> gains;
  std::vector<double> clock_offsets;  // frames
  scene::Room statics;
  scene::Motion motion;
  scene::SensorNoise noise;
  std::vector<cv::Mat3b> backgrounds;        // with the camera's colour gain
  std::vector<cv::Mat1f> depths;             // distance to the nearest static surface (m)
  std::vector<std::vector<cv::Vec3f>> rays;  // unit world ray per pixel

  Impl(const RoomConfig& r, std::uint64_t s)
      : room(r),
        seed(s),
        cameras(cameraModels(r)),
        views(perturbedCameras(cameras, r.scene, scene::mix64(s + 3))),
        centres(cameraCentres(views)),
        gains(cameraGains(r, scene::mix64(s + 4))),
        clock_offsets(clockOffsets(r, scene::mix64(s + 5))),
        statics(r.scene, scene::mix64(s + 1)),
        motion(r.scene.room_size_m[0] / 8.0, centres, 2 * kPi * scene::hash01(s, 77),
               r.scene.lecturer_path == "corners" ? scene::LecturerPath::kCorners
                                                  : scene::LecturerPath::kBoard,
               r.scene.distractor_path == "crossing" ? scene::DistractorPath::kCrossing
                                                     : scene::DistractorPath::kSway),
        noise(s, r.scene.noise_sigma, largestImageBytes(cameras)) {
    for (std::size_t i = 0; i < cameras.size(); ++i) buildBackground(i);
  }

  void buildBackground(std::size_t ci) {
    const CameraModel& cam = views[ci];
    const int w = cam.image_size.width, h = cam.image_size.height;
    cv::Mat3b bg(h, w);
    cv::Mat1f depth(h, w);
    std::vector<cv::Vec3f> ray(static_cast<std::size_t>(w) * h);
    const cv::Vec3d o = centres[ci];
    for (int v = 0; v < h; ++v) {
      for (int u = 0; u < w; ++u) {
        const cv::Vec3d d = cam.rayDirection({static_cast<double>(u), static_cast<double>(v)});
        ray[static_cast<std::size_t>(v) * w + u] = cv::Vec3f(d);
        double t;
        const cv::Vec3d c = scene::clampColour(scene::mul(statics.trace(o, d, t), gains[ci]));
        bg(v, u) =
            cv::Vec3b(static_cast<uchar>(std::lround(c[0])), static_cast<uchar>(std::lround(c[1])),
                      static_cast<uchar>(std::lround(c[2])));
        depth(v, u) = static_cast<float>(t);
      }
    }
    backgrounds.push_back(bg);
    depths.push_back(depth);
    rays.push_back(std::move(ray));
  }

  // Path time of frame `frame` plus `offset` frames (a clock offset, a motion-blur sample).
  double pathTime(std::int64_t frame, double offset = 0) const {
    const std::int64_t n = frameCount();
    const std::int64_t f = ((frame % n) + n) % n;
    if (offset == 0) return scene::kPathPeriod * static_cast<double>(f) / static_cast<double>(n);
    const double tau =
        scene::kPathPeriod * (static_cast<double>(f) + offset) / static_cast<double>(n);
    const double wrapped = std::fmod(tau, scene::kPathPeriod);
    return wrapped < 0 ? wrapped + scene::kPathPeriod : wrapped;
  }

  std::int64_t frameCount() const {
    return std::max<std::int64_t>(1, std::llround(room.scene.duration_s * room.scene.fps));
  }

  // The people of path time tau as primitives, each person's head first; lect: the
  // lecturer's pose.
  std::vector<Primitive> people(double tau, PersonPose& lect) const {
    std::vector<Primitive> prims;
    prims.reserve(32);
    lect = motion.lecturer(tau);
    scene::addPerson(prims, lect, scene::kLecturer, 0);
    if (room.scene.distractor) {
      const int who = room.scene.distractor_look == "lecturer" ? scene::kLecturerLikeIndex
                                                               : scene::kDistractorIndex;
      scene::addPerson(prims, motion.distractor(tau), scene::personLook(who), who);
    }
    return prims;
  }

  struct Prepared {
    std::vector<PreparedPrimitive> prims;
    cv::Rect all;  // union of the primitives' rectangles
  };

  Prepared prepareFor(const std::vector<Primitive>& prims, std::size_t ci) const {
    Prepared out;
    out.prims.reserve(prims.size());
    for (const auto& p : prims) {
      PreparedPrimitive q = scene::prepare(p, centres[ci]);
      q.rect = scene::primitiveRect(views[ci], p);
      const cv::Vec3d albedo = scene::materialAlbedo(scene::personLook(p.person), p.material);
      q.colour = cv::Vec3f(scene::mul(albedo, gains[ci]));
      out.all |= q.rect;
      out.prims.push_back(q);
    }
    return out;
  }

  // Scratch buffers of the thread that renders (render() may run on several threads at once).
  struct Scratch {
    std::vector<float> depth;
    std::vector<std::uint8_t> index;
  };

  // The frame of camera ci: the people at the camera's capture time (its clock offset), over
  // the exposure (scene.motion_blur_s: the mean of three instants across it), then the sensor
  // noise and the JPEG round trip (scene.jpeg_quality).
  void render(std::int64_t frame, int ci_int, cv::Mat& out) const {
    const auto ci = static_cast<std::size_t>(ci_int);
    const double offset = clock_offsets.at(ci);
    const double blur_frames = room.scene.motion_blur_s * room.scene.fps;
    if (blur_frames <= 0) {
      renderAt(pathTime(frame, offset), ci, out);
    } else {
      cv::Mat sample, sum;
      for (int k = -1; k <= 1; ++k) {
        renderAt(pathTime(frame, offset + 0.5 * blur_frames * k), ci, sample);
        if (sum.empty())
          sample.convertTo(sum, CV_16UC3);
        else
          cv::add(sum, sample, sum, cv::noArray(), CV_16UC3);
      }
      sum.convertTo(out, CV_8UC3, 1.0 / 3.0);
    }
    noise.add(frame, ci_int, out);
    if (room.scene.jpeg_quality > 0) {
      std::vector<uchar> bytes;
      cv::imencode(".jpg", out, bytes, {cv::IMWRITE_JPEG_QUALITY, room.scene.jpeg_quality});
      out = cv::imdecode(bytes, cv::IMREAD_COLOR);
    }
  }

  // The background with the people of path time tau ray-cast over it (no sensor effects).
  void renderAt(double tau, std::size_t ci, cv::Mat& out) const {
    const cv::Mat3b& bg = backgrounds.at(ci);
    bg.copyTo(out);
    PersonPose lect;
    const std::vector<Primitive> prims = people(tau, lect);
    const Prepared prep = prepareFor(prims, ci);
    const cv::Rect all = prep.all;
    if (!all.empty()) {
      // Pass 1: ray-cast every primitive over its rectangle into a local depth buffer that
      // starts at the static background's depth. Pass 2: shade the winners.
      thread_local Scratch scratch;
      const std::size_t area = static_cast<std::size_t>(all.area());
      if (scratch.depth.size() < area) {
        scratch.depth.resize(area);
        scratch.index.resize(area);
      }
      float* zb = scratch.depth.data();
      std::uint8_t* ib = scratch.index.data();
      const cv::Mat1f& depth = depths[ci];
      for (int v = 0; v < all.height; ++v) {
        std::copy_n(depth.ptr<float>(all.y + v) + all.x, all.width,
                    zb + static_cast<std::size_t>(v) * all.width);
        std::fill_n(ib + static_cast<std::size_t>(v) * all.width, all.width, std::uint8_t{255});
      }
      const std::vector<cv::Vec3f>& ray = rays[ci];
      const int w = bg.cols;
      for (std::size_t k = 0; k < prep.prims.size() && k < 255; ++k) {
        const PreparedPrimitive& q = prep.prims[k];
        for (int v = q.rect.y; v < q.rect.y + q.rect.height; ++v) {
          const cv::Vec3f* rrow = ray.data() + static_cast<std::size_t>(v) * w;
          float* zrow = zb + static_cast<std::size_t>(v - all.y) * all.width - all.x;
          std::uint8_t* irow = ib + static_cast<std::size_t>(v - all.y) * all.width - all.x;
          for (int u = q.rect.x; u < q.rect.x + q.rect.width; ++u) {
            const float t = scene::intersect(q, rrow[u]);
            if (t < zrow[u]) {
              zrow[u] = t;
              irow[u] = static_cast<std::uint8_t>(k);
            }
          }
        }
      }
      for (int v = all.y; v < all.y + all.height; ++v) {
        const cv::Vec3f* rrow = ray.data() + static_cast<std::size_t>(v) * w;
        const float* zrow = zb + static_cast<std::size_t>(v - all.y) * all.width - all.x;
        const std::uint8_t* irow = ib + static_cast<std::size_t>(v - all.y) * all.width - all.x;
        auto* orow = out.ptr<cv::Vec3b>(v);
        for (int u = all.x; u < all.x + all.width; ++u) {
          if (irow[u] == 255) continue;
          const cv::Vec3f c = shade(prep.prims[irow[u]], rrow[u], zrow[u], gains[ci]);
          orow[u] = cv::Vec3b(cv::saturate_cast<uchar>(c[0]), cv::saturate_cast<uchar>(c[1]),
                              cv::saturate_cast<uchar>(c[2]));
        }
      }
    }
  }

  // The projected head ellipse (centre, axis-aligned half extents) from the silhouette conic.
  bool headEllipse(const PersonPose& p, std::size_t ci, CameraTruth& ct) const {
    const CameraModel& cam = views[ci];
    cv::Matx33d axes;
    for (int r = 0; r < 3; ++r) {
      axes(r, 0) = p.right[r];
      axes(r, 1) = p.facing[r];
      axes(r, 2) = p.up[r];
    }
    cv::Point2d centre, half;
    if (!scene::conicEllipse(cam,
                             scene::ellipsoidTransform(p.head_centre, axes, scene::kHeadSemiAxes),
                             centre, half))
      return false;
    centre = cam.distortPixel(centre);
    ct.x_px = centre.x;
    ct.y_px = centre.y;
    ct.hx_px = half.x;
    ct.hy_px = half.y;
    return true;
  }

  // Fraction of the head's silhouette pixels that are inside the image and not hidden.
  double visibleFraction(const CameraTruth& ct, const Prepared& prep, std::size_t ci) const {
    const CameraModel& cam = views[ci];
    const int w = cam.image_size.width, h = cam.image_size.height;
    const int u0 = static_cast<int>(std::floor(ct.x_px - ct.hx_px)) - 1,
              u1 = static_cast<int>(std::ceil(ct.x_px + ct.hx_px)) + 1;
    const int v0 = static_cast<int>(std::floor(ct.y_px - ct.hy_px)) - 1,
              v1 = static_cast<int>(std::ceil(ct.y_px + ct.hy_px)) + 1;
    const double area = static_cast<double>(u1 - u0 + 1) * (v1 - v0 + 1);
    const int step = std::max(1, static_cast<int>(std::ceil(std::sqrt(area / 6000.0))));
    PreparedPrimitive head = prep.prims.front();
    std::int64_t total = 0, visible = 0;
    for (int v = v0; v <= v1; v += step) {
      for (int u = u0; u <= u1; u += step) {
        const bool inside = u >= 0 && v >= 0 && u < w && v < h;
        const cv::Vec3f d =
            inside ? rays[ci][static_cast<std::size_t>(v) * w + u]
                   : cv::Vec3f(cam.rayDirection({static_cast<double>(u), static_cast<double>(v)}));
        const float th = scene::intersect(head, d);
        if (th == kFar) continue;
        ++total;
        if (!inside || th >= depths[ci](v, u)) continue;
        bool hidden = false;
        const cv::Point px(u, v);
        // Only other people hide the head: the lecturer's own neck in front of the chin
        // is part of what a camera sees of the head.
        for (std::size_t k = 1; k < prep.prims.size() && !hidden; ++k)
          hidden = prep.prims[k].prim->person != 0 && prep.prims[k].rect.contains(px) &&
                   scene::intersect(prep.prims[k], d) < th;
        if (!hidden) ++visible;
      }
    }
    return total > 0 ? static_cast<double>(visible) / static_cast<double>(total) : 0.0;
  }

  SceneTruth truth(std::int64_t frame) const {
    SceneTruth st;
    st.frame = frame;
    st.time_s = static_cast<double>(frame) / room.scene.fps;
    PersonPose p;
    const std::vector<Primitive> prims = people(pathTime(frame), p);
    const bool offsets =
        std::any_of(clock_offsets.begin(), clock_offsets.end(), [](double o) { return o != 0; });
    st.head_centre_m = p.head_centre;
    st.facing = p.facing;
    st.head_yaw_deg = p.yaw / kDeg;
    st.head_pitch_deg = p.pitch / kDeg;
    st.face_points_m = scene::facePoints(p);
    double best_angle = 1e9;
    for (std::size_t ci = 0; ci < cameras.size(); ++ci) {
      // What camera ci's frame shows: the people at its capture time (its clock offset),
      // seen from where it really stands.
      PersonPose pc;
      std::vector<Primitive> camera_prims;
      if (offsets) camera_prims = people(pathTime(frame, clock_offsets[ci]), pc);
      const PersonPose& pp = offsets ? pc : p;
      const std::vector<Primitive>& cp = offsets ? camera_prims : prims;
      CameraTruth ct;
      ct.camera_id = cameras[ci].id;
      const cv::Vec3d to_cam = cv::normalize(centres[ci] - pp.head_centre);
      ct.face_angle_deg = std::acos(std::clamp(to_cam.dot(pp.facing), -1.0, 1.0)) / kDeg;
      if (headEllipse(pp, ci, ct))
        ct.visible_fraction = visibleFraction(ct, prepareFor(cp, ci), ci);
      ct.face_visible =
          ct.face_angle_deg < kFaceVisibleMaxDeg && ct.visible_fraction >= kFaceVisibleMinFraction;
      for (const auto& fp : offsets ? scene::facePoints(pp) : st.face_points_m) {
        const auto px = views[ci].project(fp);
        ct.face_points_px.push_back(px ? *px : cv::Point2d(std::nan(""), std::nan("")));
      }
      if (ct.face_visible && ct.face_angle_deg < best_angle) {
        best_angle = ct.face_angle_deg;
        st.most_frontal_camera = ct.camera_id;
      }
      st.cameras.push_back(std::move(ct));
    }
    return st;
  }
};

SyntheticScene::SyntheticScene(const RoomConfig& room, std::uint64_t seed)
    : impl_(std::make_unique<Impl>(room, seed)) {}

SyntheticScene::~SyntheticScene() = default;

const std::vector<CameraModel>& SyntheticScene::cameras() const {
  return impl_->cameras;
}

int SyntheticScene::cameraIndex(const std::string& id) const {
  for (std::size_t i = 0; i < impl_->cameras.size(); ++i)
    if (impl_->cameras[i].id == id) return static_cast<int>(i);
  return -1;
}

const std::vector<CameraModel>& SyntheticScene::renderedCameras() const {
  return impl_->views;
}

double SyntheticScene::clockOffsetS(int camera_index) const {
  return impl_->clock_offsets.at(static_cast<std::size_t>(camera_index)) / impl_->room.scene.fps;
}

double SyntheticScene::fps() const {
  return impl_->room.scene.fps;
}

std::int64_t SyntheticScene::frameCount() const {
  return impl_->frameCount();
}

void SyntheticScene::render(std::int64_t frame, int camera_index, cv::Mat& out) const {
  impl_->render(frame, camera_index, out);
}

SceneTruth SyntheticScene::truth(std::int64_t frame) const {
  return impl_->truth(frame);
}

}  // namespace roomcast
