#include "roomcast/handheld/synthetic_source.hpp"

#include <cmath>
#include <thread>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "roomcast/common/clock.hpp"

namespace roomcast::handheld {

namespace {
constexpr double kPi = 3.14159265358979323846;

// Multi-scale smoothed noise: blobs, corners and fine grain, like a cluttered desk.
cv::Mat proceduralTexture(cv::Size size, unsigned seed) {
  cv::RNG rng(seed);
  cv::Mat acc = cv::Mat::zeros(size, CV_32F), layer(size, CV_32F);
  const double sigmas[] = {1.0, 2.5, 6.0, 14.0};
  const double weights[] = {0.6, 1.0, 1.2, 1.0};
  for (int k = 0; k < 4; ++k) {
    rng.fill(layer, cv::RNG::UNIFORM, -1.0, 1.0);
    cv::GaussianBlur(layer, layer, cv::Size(), sigmas[k]);
    cv::normalize(layer, layer, -1.0, 1.0, cv::NORM_MINMAX);
    acc += weights[k] * layer;
  }
  cv::normalize(acc, acc, 0, 255, cv::NORM_MINMAX);
  cv::Mat out;
  acc.convertTo(out, CV_8U);
  return out;
}
}  // namespace

SyntheticSource::SyntheticSource(std::string uri, SyntheticParams params)
    : uri_(std::move(uri)), params_(std::move(params)), rng_(params_.seed) {}

bool SyntheticSource::open(std::string& error) {
  if (params_.width_px < 64 || params_.height_px < 64 || !(params_.fps > 0)) {
    error = "width/height must be >= 64 px and fps > 0";
    return false;
  }
  if (texture_.empty()) {
    const cv::Size tex_size(2 * params_.width_px, 2 * params_.height_px);
    if (params_.texture.empty()) {
      texture_ = proceduralTexture(tex_size, params_.seed);
    } else {
      cv::Mat img = cv::imread(params_.texture, cv::IMREAD_GRAYSCALE);
      if (img.empty()) {
        error = "cannot read texture " + params_.texture;
        return false;
      }
      const double s =
          std::max(double(tex_size.width) / img.cols, double(tex_size.height) / img.rows);
      cv::resize(img, texture_, cv::Size(), s, s, cv::INTER_LINEAR);
    }
  }
  index_ = 0;
  rng_ = cv::RNG(params_.seed);
  start_ = std::chrono::steady_clock::now();
  open_ = true;
  return true;
}

void SyntheticSource::pose(long i, cv::Point2d& t, double& angle) const {
  const double r = std::max(1.0, params_.radius_px), v = params_.speed_px;
  const std::string& traj = params_.trajectory;
  t = {0.0, 0.0};
  angle = 0.0;
  if (traj == "circle") {
    const double w = v / r;
    t = {r * (std::cos(w * i) - 1.0), r * std::sin(w * i)};
  } else if (traj == "line") {
    // Triangle wave along x: constant speed, turning at +-radius_px.
    const double period = 4.0 * r / std::max(1e-9, v);
    const double ph = std::fmod(i / period, 1.0);
    const double tri = ph < 0.25 ? ph * 4 : ph < 0.75 ? 2 - ph * 4 : ph * 4 - 4;
    t = {r * tri, 0.0};
  } else if (traj == "rotate") {
    t = {0.25 * v * std::sin(2 * kPi * i / 200.0), 0.0};
  }
  const double amp = params_.rotation_deg * kPi / 180.0;
  if (amp != 0.0)
    angle = amp * std::sin(2 * kPi * i / std::max(2.0, params_.rotation_period_frames));
}

bool SyntheticSource::read(SourceFrame& frame) {
  if (!open_) return false;
  if (params_.frames > 0 && index_ >= params_.frames) return false;
  if (params_.realtime) {
    std::this_thread::sleep_until(
        start_ + std::chrono::microseconds(static_cast<std::int64_t>(1e6 * index_ / params_.fps)));
  }
  cv::Point2d p;
  double th = 0.0;
  pose(index_, p, th);
  // frame(x) = texture(R(-th) (x - c - p) + c_tex): the content moves by p and turns by th.
  const cv::Point2d c((params_.width_px - 1) / 2.0, (params_.height_px - 1) / 2.0);
  const cv::Point2d ct((texture_.cols - 1) / 2.0, (texture_.rows - 1) / 2.0);
  const double cs = std::cos(th), sn = std::sin(th);
  const double qx = c.x + p.x, qy = c.y + p.y;
  cv::Matx23d m(cs, sn, ct.x - (cs * qx + sn * qy), -sn, cs, ct.y - (-sn * qx + cs * qy));
  cv::Mat img;
  cv::warpAffine(texture_, img, m, size(), cv::INTER_LINEAR | cv::WARP_INVERSE_MAP,
                 cv::BORDER_REFLECT101);
  if (params_.noise_sigma > 0) {
    cv::Mat n(img.size(), CV_16S), wide;
    rng_.fill(n, cv::RNG::NORMAL, 0.0, params_.noise_sigma);
    img.convertTo(wide, CV_16S);
    wide += n;
    wide.convertTo(img, CV_8U);
  }
  frame.gray = img;
  frame.index = index_;
  frame.capture_us = wallTimeUs();
  frame.has_truth = index_ > 0;
  if (index_ > 0) {
    cv::Point2d p0;
    double th0 = 0.0;
    pose(index_ - 1, p0, th0);
    // The content at the frame centre moves by p - R(dth) p0 (see the mapping above).
    const double d = th - th0, c2 = std::cos(d), s2 = std::sin(d);
    frame.true_dx = p.x - (c2 * p0.x - s2 * p0.y);
    frame.true_dy = p.y - (s2 * p0.x + c2 * p0.y);
    frame.true_dtheta = d;
  } else {
    frame.true_dx = frame.true_dy = frame.true_dtheta = 0.0;
  }
  ++index_;
  return true;
}

}  // namespace roomcast::handheld
