// The head's appearance on a generic ellipsoid (see face_texture.hpp).
#include "roomcast/headpose/face_texture.hpp"

#include <algorithm>
#include <cmath>

namespace roomcast::headpose {

namespace {

float bilinear(const cv::Mat& gray, double x, double y) {
  const int x0 = static_cast<int>(std::floor(x)), y0 = static_cast<int>(std::floor(y));
  const double fx = x - x0, fy = y - y0;
  const uchar* r0 = gray.ptr<uchar>(y0);
  const uchar* r1 = gray.ptr<uchar>(y0 + 1);
  return static_cast<float>((1 - fy) * ((1 - fx) * r0[x0] + fx * r0[x0 + 1]) +
                            fy * ((1 - fx) * r1[x0] + fx * r1[x0 + 1]));
}

}  // namespace

FaceTexture::FaceTexture(FaceTextureParams params) : params_(params) {
  const double step = std::max(0.5, params_.step_deg);
  cols_ = static_cast<int>(std::floor(2 * params_.az_max_deg / step)) + 1;
  rows_ = static_cast<int>(std::floor((params_.el_max_deg - params_.el_min_deg) / step)) + 1;
  params_.step_deg = step;
  clear();
}

void FaceTexture::clear() {
  value_ = cv::Mat::zeros(rows_, cols_, CV_32F);
  weight_ = cv::Mat::zeros(rows_, cols_, CV_32F);
  learnt_ = 0;
}

cv::Vec3d FaceTexture::texelPoint(int row, int col) const {
  const double az = (-params_.az_max_deg + col * params_.step_deg) * kDegToRad;
  const double el = (params_.el_min_deg + row * params_.step_deg) * kDegToRad;
  const cv::Vec3d& a = params_.semi_axes_m;
  return {a[0] * std::sin(az) * std::cos(el), a[1] * std::cos(az) * std::cos(el),
          a[2] * std::sin(el)};
}

int FaceTexture::learn(const cv::Mat& gray, const CameraModel& camera, const RigidTransform& pose,
                       double alpha) {
  if (gray.empty() || gray.type() != CV_8UC1 || !(alpha > 0)) return 0;
  const double min_cos = std::cos(params_.learn_max_angle_deg * kDegToRad);
  const cv::Vec3d o = camera.centre();
  const cv::Vec3d& a = params_.semi_axes_m;
  int written = 0;
  for (int r = 0; r < rows_; ++r)
    for (int c = 0; c < cols_; ++c) {
      const cv::Vec3d p = texelPoint(r, c);
      const cv::Vec3d n =
          pose.R * cv::normalize(
                       cv::Vec3d(p[0] / (a[0] * a[0]), p[1] / (a[1] * a[1]), p[2] / (a[2] * a[2])));
      const cv::Vec3d X = pose.apply(p);
      const double cosv = n.dot(cv::normalize(o - X));
      if (cosv < min_cos) continue;
      const auto px = camera.project(X);
      if (!px || px->x < 0 || px->y < 0 || px->x >= gray.cols - 1 || px->y >= gray.rows - 1)
        continue;
      const float v = bilinear(gray, px->x, px->y);
      float& w = weight_.at<float>(r, c);
      float& val = value_.at<float>(r, c);
      if (w <= 0) {
        val = v;
        ++learnt_;
      } else {
        // A view that sees the texel much more obliquely than the one it was learnt in
        // only nudges it (its sample is a blur of several texels).
        const double k = alpha * std::min(1.0, cosv / w);
        val = static_cast<float>(val + k * (v - val));
      }
      w = std::max(w, static_cast<float>(cosv));
      ++written;
    }
  return written;
}

std::optional<HeadRendering> FaceTexture::render(const CameraModel& camera,
                                                 const RigidTransform& pose,
                                                 const cv::Mat* rays) const {
  const cv::Vec3d& a = params_.semi_axes_m;
  // The box: the projections of the ellipsoid's bounding box corners.
  double x0 = 1e9, y0 = 1e9, x1 = -1e9, y1 = -1e9;
  for (int sx : {-1, 1})
    for (int sy : {-1, 1})
      for (int sz : {-1, 1}) {
        const auto p = camera.project(pose.apply({sx * a[0], sy * a[1], sz * a[2]}));
        if (!p) return std::nullopt;
        x0 = std::min(x0, p->x);
        y0 = std::min(y0, p->y);
        x1 = std::max(x1, p->x);
        y1 = std::max(y1, p->y);
      }
  const cv::Rect box =
      cv::Rect(
          cv::Point(static_cast<int>(std::floor(x0)), static_cast<int>(std::floor(y0))),
          cv::Point(static_cast<int>(std::ceil(x1)) + 1, static_cast<int>(std::ceil(y1)) + 1)) &
      cv::Rect(0, 0, camera.image_size.width, camera.image_size.height);
  if (box.width < 4 || box.height < 4) return std::nullopt;
  HeadRendering out;
  out.box = box;
  out.patch = cv::Mat::zeros(box.size(), CV_32F);
  out.mask = cv::Mat::zeros(box.size(), CV_8U);
  const double min_cos = std::cos(params_.render_max_angle_deg * kDegToRad);
  const cv::Matx33d Rt = pose.R.t();
  const cv::Vec3d ol_m = Rt * (camera.centre() - pose.t);
  const cv::Vec3d ol(ol_m[0] / a[0], ol_m[1] / a[1], ol_m[2] / a[2]);
  const double C = ol.dot(ol) - 1.0;
  if (C <= 0) return std::nullopt;  // the camera inside the head
  const double inv_step = 1.0 / params_.step_deg;
  for (int y = 0; y < box.height; ++y)
    for (int x = 0; x < box.width; ++x) {
      const int ix = box.x + x, iy = box.y + y;
      cv::Vec3d d;
      if (rays && !rays->empty()) {
        const cv::Vec3f& f = rays->at<cv::Vec3f>(iy, ix);
        d = cv::Vec3d(f[0], f[1], f[2]);
        if (d[0] == 0 && d[1] == 0 && d[2] == 0) d = camera.rayDirection({double(ix), double(iy)});
      } else {
        d = camera.rayDirection({static_cast<double>(ix), static_cast<double>(iy)});
      }
      const cv::Vec3d dm = Rt * d;
      const cv::Vec3d dl(dm[0] / a[0], dm[1] / a[1], dm[2] / a[2]);
      const double A = dl.dot(dl), B = ol.dot(dl);
      const double h = B * B - A * C;
      if (h < 0) continue;
      const double s = (-B - std::sqrt(h)) / A;
      if (!(s > 0)) continue;
      const cv::Vec3d q = ol + dl * s;  // on the unit sphere
      const cv::Vec3d n = cv::normalize(cv::Vec3d(q[0] / a[0], q[1] / a[1], q[2] / a[2]));
      if (-n.dot(dm) < min_cos) continue;
      const double az = std::atan2(q[0], q[1]) / kDegToRad;
      const double el = std::asin(std::clamp(q[2], -1.0, 1.0)) / kDegToRad;
      const double cf = (az + params_.az_max_deg) * inv_step;
      const double rf = (el - params_.el_min_deg) * inv_step;
      const int c0 = static_cast<int>(std::floor(cf)), r0 = static_cast<int>(std::floor(rf));
      if (c0 < 0 || r0 < 0 || c0 + 1 >= cols_ || r0 + 1 >= rows_) continue;
      const double fc = cf - c0, fr = rf - r0;
      double sum = 0, wsum = 0;
      for (int dr = 0; dr < 2; ++dr)
        for (int dc = 0; dc < 2; ++dc) {
          if (weight_.at<float>(r0 + dr, c0 + dc) <= 0) continue;
          const double w = (dr ? fr : 1 - fr) * (dc ? fc : 1 - fc);
          sum += w * value_.at<float>(r0 + dr, c0 + dc);
          wsum += w;
        }
      if (wsum < 0.5) continue;
      out.patch.at<float>(y, x) = static_cast<float>(sum / wsum);
      out.mask.at<uchar>(y, x) = 255;
      ++out.known;
    }
  return out;
}

cv::Mat pixelRays(const CameraModel& camera, const cv::Rect& region) {
  cv::Mat rays = cv::Mat::zeros(camera.image_size, CV_32FC3);
  const cv::Rect r = region & cv::Rect(0, 0, camera.image_size.width, camera.image_size.height);
  for (int y = r.y; y < r.y + r.height; ++y)
    for (int x = r.x; x < r.x + r.width; ++x) {
      const cv::Vec3d d = camera.rayDirection({static_cast<double>(x), static_cast<double>(y)});
      rays.at<cv::Vec3f>(y, x) = cv::Vec3f(d);
    }
  return rays;
}

}  // namespace roomcast::headpose
