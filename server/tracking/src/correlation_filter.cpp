#include "roomcast/tracking/correlation_filter.hpp"

#include <algorithm>
#include <array>
#include <cmath>

#include <opencv2/imgproc.hpp>

namespace roomcast::tracking {
namespace {

constexpr int kCellPx = 4;                    // a cell is 4x4 pixels of the resampled window
constexpr int kOrientations = 9;              // unsigned, over [0, pi)
constexpr int kChannels = kOrientations + 3;  // + grey, Lab a, Lab b
constexpr float kHogClip = 0.2f;

cv::Rect2d scaled(const cv::Rect2d& box, double s) {
  const double cx = box.x + box.width / 2, cy = box.y + box.height / 2;
  return {cx - s * box.width / 2, cy - s * box.height / 2, s * box.width, s * box.height};
}

// The peak's offset from its integer position along one axis, from its two neighbours.
double parabolaOffset(double left, double centre, double right) {
  const double d = left - 2 * centre + right;
  if (std::abs(d) < 1e-12) return 0;
  return std::clamp(0.5 * (left - right) / d, -0.5, 0.5);
}

// `m` is a spectrum in OpenCV's packed CCS layout (cv::dft of a real matrix) whose imaginary
// parts are 0, such as sum_l |F_l|^2: copies each real part into its imaginary slot, so that
// dividing a CCS spectrum by `m` elementwise divides each complex value by a real one.
void spreadRealParts(cv::Mat& m) {
  const int rows = m.rows, cols = m.cols;
  // Columns 1 .. cols - 1 (or cols - 2 when cols is even) of every row: Re, Im pairs.
  for (int y = 0; y < rows; ++y) {
    float* row = m.ptr<float>(y);
    for (int x = 1; x + 1 < cols; x += 2) row[x + 1] = row[x];
  }
  // Column 0, and the last column when cols is even: Re, Im pairs down rows 1, 2, ...
  auto pairs_down = [&](int x) {
    for (int y = 1; y + 1 < rows; y += 2) m.at<float>(y + 1, x) = m.at<float>(y, x);
  };
  pairs_down(0);
  if (cols > 1 && cols % 2 == 0) pairs_down(cols - 1);
}

}  // namespace

bool CorrelationFilter::init(const cv::Mat& bgr, const cv::Rect2d& box) {
  ready_ = false;
  if (bgr.empty() || bgr.type() != CV_8UC3 || !(box.width >= 2) || !(box.height >= 2) ||
      !std::isfinite(box.x) || !std::isfinite(box.y))
    return false;
  // Patch pixels per frame pixel, so that sqrt(w h) spans cells_across cells.
  const double k = params_.cells_across * kCellPx / std::sqrt(box.width * box.height);
  const double side = 1.0 + params_.padding;
  const int cw = cv::getOptimalDFTSize(
      std::max(4, static_cast<int>(std::lround(side * box.width * k / kCellPx))));
  const int ch = cv::getOptimalDFTSize(
      std::max(4, static_cast<int>(std::lround(side * box.height * k / kCellPx))));
  cells_ = {cw, ch};
  // The window's sides relative to the box's (the DFT sizes round them up a little).
  window_rel_ = {cw * kCellPx / (k * box.width), ch * kCellPx / (k * box.height)};
  cv::createHanningWindow(hann_, cells_, CV_32F);

  const double sigma = params_.sigma_factor * params_.cells_across;
  cv::Mat g(cells_, CV_32F);
  for (int y = 0; y < ch; ++y)
    for (int x = 0; x < cw; ++x) {
      const double dx = std::min(x, cw - x), dy = std::min(y, ch - y);  // peak at (0, 0)
      g.at<float>(y, x) =
          static_cast<float>(std::exp(-0.5 * (dx * dx + dy * dy) / (sigma * sigma)));
    }
  cv::dft(g, label_);

  extract(bgr, box);
  transform();
  learn(1.0);
  ready_ = true;
  return true;
}

void CorrelationFilter::extract(const cv::Mat& bgr, const cv::Rect2d& box) {
  const int pw = cells_.width * kCellPx, ph = cells_.height * kCellPx;
  const double ww = box.width * window_rel_.width, wh = box.height * window_rel_.height;
  const double cx = box.x + box.width / 2, cy = box.y + box.height / 2;
  // Patch pixel (u, v) <- frame (cx - ww/2 + (u + 0.5) ww/pw - 0.5, ...).
  const double sx = ww / pw, sy = wh / ph;
  const cv::Matx23d m(sx, 0, cx - ww / 2 + 0.5 * sx - 0.5, 0, sy, cy - wh / 2 + 0.5 * sy - 0.5);
  cv::warpAffine(bgr, patch_, m, {pw, ph}, cv::INTER_LINEAR | cv::WARP_INVERSE_MAP,
                 cv::BORDER_REPLICATE);
  cv::cvtColor(patch_, grey_, cv::COLOR_BGR2GRAY);
  grey_.convertTo(grey_, CV_32F, 1.0 / 255);
  // Central differences (Sobel with ksize 1, borders reflected: 0 on the patch's rim).
  gx_.create(ph, pw, CV_32F);
  gy_.create(ph, pw, CV_32F);
  for (int v = 0; v < ph; ++v) {
    const float* g = grey_.ptr<float>(v);
    const float* up = grey_.ptr<float>(v > 0 ? v - 1 : std::min(1, ph - 1));
    const float* down = grey_.ptr<float>(v + 1 < ph ? v + 1 : std::max(0, ph - 2));
    float* dx = gx_.ptr<float>(v);
    float* dy = gy_.ptr<float>(v);
    dx[0] = dx[pw - 1] = 0.f;
    for (int u = 1; u + 1 < pw; ++u) dx[u] = g[u + 1] - g[u - 1];
    for (int u = 0; u < pw; ++u) dy[u] = down[u] - up[u];
  }

  const int cw = cells_.width, ch = cells_.height;
  features_.resize(kChannels);
  for (auto& f : features_) f.create(cells_, CV_32F);
  for (int b = 0; b < kOrientations; ++b) features_[b].setTo(0);
  // Orientation histograms per cell, each pixel split between its two nearest bins.
  cv::cartToPolar(gx_, gy_, mag_, angle_);  // angle in [0, 2 pi)
  constexpr float kBinsPerRad = static_cast<float>(kOrientations / CV_PI);
  std::array<float*, kOrientations> rows{};
  for (int v = 0; v < ph; ++v) {
    const float* pm = mag_.ptr<float>(v);
    const float* pa = angle_.ptr<float>(v);
    for (int b = 0; b < kOrientations; ++b) rows[b] = features_[b].ptr<float>(v / kCellPx);
    for (int u = 0; u < pw; ++u) {
      const float mag = pm[u];
      if (!(mag > 0)) continue;
      const float pos = pa[u] * kBinsPerRad;  // [0, 18): a and a + pi share a bin
      int b0 = static_cast<int>(pos);
      const float f = pos - b0;
      b0 %= kOrientations;
      const int b1 = b0 + 1 == kOrientations ? 0 : b0 + 1;
      const int c = u / kCellPx;
      rows[b0][c] += mag * (1 - f);
      rows[b1][c] += mag * f;
    }
  }
  // Normalised by the gradient energy of the 2x2 cells up to and left of each cell.
  energy_.create(cells_, CV_32F);
  energy_.setTo(0);
  for (int b = 0; b < kOrientations; ++b) cv::accumulateSquare(features_[b], energy_);
  norm_.create(1, cw, CV_32F);
  for (int y = 0; y < ch; ++y) {
    const float* e0 = energy_.ptr<float>(std::max(0, y - 1));
    const float* e1 = energy_.ptr<float>(y);
    float* inv = norm_.ptr<float>(0);
    for (int x = 0; x < cw; ++x) {
      const int x0 = std::max(0, x - 1);
      inv[x] = 1.0f / (std::sqrt(e1[x] + e0[x] + e1[x0] + e0[x0]) + 1e-3f);
    }
    for (int b = 0; b < kOrientations; ++b) {
      float* h = features_[b].ptr<float>(y);
      for (int x = 0; x < cw; ++x) {
        const float v = h[x] * inv[x];
        h[x] = v < kHogClip ? v : kHogClip;
      }
    }
  }
  // Mean grey, a and b per cell (centred on 0).
  cv::resize(grey_, features_[kOrientations], cells_, 0, 0, cv::INTER_AREA);
  features_[kOrientations] -= 0.5;
  // The cells' mean colour, then Lab, converted in float.
  cv::resize(patch_, lab_, cells_, 0, 0, cv::INTER_AREA);
  lab_.convertTo(lab_float_, CV_32F, 1.0 / 255);
  cv::cvtColor(lab_float_, lab_float_, cv::COLOR_BGR2Lab);  // a, b in about [-127, 127]
  for (int y = 0; y < ch; ++y) {
    const cv::Vec3f* p = lab_float_.ptr<cv::Vec3f>(y);
    float* fa = features_[kOrientations + 1].ptr<float>(y);
    float* fb = features_[kOrientations + 2].ptr<float>(y);
    for (int x = 0; x < cw; ++x) {
      fa[x] = p[x][1] / 255.0f;
      fb[x] = p[x][2] / 255.0f;
    }
  }
  for (auto& f : features_) cv::multiply(f, hann_, f);
}

void CorrelationFilter::transform() {
  spectra_.resize(features_.size());
  for (std::size_t l = 0; l < features_.size(); ++l) cv::dft(features_[l], spectra_[l]);
}

void CorrelationFilter::learn(double rate) {
  numerator_.resize(spectra_.size());
  spectral_energy_.create(cells_, CV_32FC1);
  spectral_energy_.setTo(0);
  cv::Mat& energy = spectral_energy_;
  for (std::size_t l = 0; l < spectra_.size(); ++l) {
    cv::mulSpectrums(label_, spectra_[l], product_, 0, true);  // G conj(F_l)
    if (rate >= 1.0)
      product_.copyTo(numerator_[l]);
    else
      cv::addWeighted(numerator_[l], 1.0 - rate, product_, rate, 0.0, numerator_[l]);
    cv::mulSpectrums(spectra_[l], spectra_[l], product_, 0, true);  // |F_l|^2
    energy += product_;
  }
  spreadRealParts(energy);
  if (rate >= 1.0)
    energy.copyTo(denominator_);
  else
    cv::addWeighted(denominator_, 1.0 - rate, energy, rate, 0.0, denominator_);
  divisor_ = denominator_ + cv::Scalar(params_.lambda);
}

void CorrelationFilter::update(const cv::Mat& bgr, const cv::Rect2d& box) {
  if (!ready_ || bgr.empty() || bgr.type() != CV_8UC3 || !(box.width >= 2) || !(box.height >= 2))
    return;
  extract(bgr, box);
  transform();
  learn(params_.learning_rate);
}

CorrelationFilter::Detection CorrelationFilter::detect(const cv::Mat& bgr, const cv::Rect2d& box,
                                                       bool scales) {
  Detection best;
  if (!ready_ || bgr.empty() || bgr.type() != CV_8UC3 || !(box.width >= 2) || !(box.height >= 2) ||
      !std::isfinite(box.x) || !std::isfinite(box.y))
    return best;
  const int cw = cells_.width, ch = cells_.height;
  double best_score = -1e300;
  for (const double s : {1.0, 1.0 / params_.scale_step, params_.scale_step}) {
    if (!scales && s != 1.0) continue;
    const cv::Rect2d b = scaled(box, s);
    extract(bgr, b);
    transform();
    response_spec_ = cv::Mat::zeros(cells_, CV_32FC1);
    for (std::size_t l = 0; l < spectra_.size(); ++l) {
      cv::mulSpectrums(numerator_[l], spectra_[l], product_, 0, false);
      response_spec_ += product_;
    }
    cv::divide(response_spec_, divisor_, response_spec_);
    cv::idft(response_spec_, response_, cv::DFT_REAL_OUTPUT | cv::DFT_SCALE);
    double peak = 0;
    cv::Point at;
    cv::minMaxLoc(response_, nullptr, &peak, nullptr, &at);
    const double score = s == 1.0 ? peak : peak * params_.scale_penalty;
    if (score <= best_score) continue;
    best_score = score;

    auto r = [&](int y, int x) {
      return static_cast<double>(response_.at<float>((y + ch) % ch, (x + cw) % cw));
    };
    double dx = at.x > cw / 2 ? at.x - cw : at.x;
    double dy = at.y > ch / 2 ? at.y - ch : at.y;
    dx += parabolaOffset(r(at.y, at.x - 1), peak, r(at.y, at.x + 1));
    dy += parabolaOffset(r(at.y - 1, at.x), peak, r(at.y + 1, at.x));
    // Peak-to-sidelobe ratio: the response outside 3 sigma of the peak.
    const int ex =
        std::max(1, static_cast<int>(std::lround(3 * params_.sigma_factor * params_.cells_across)));
    double sum = 0, sum2 = 0;
    int count = 0;
    for (int y = 0; y < ch; ++y) {
      const int ddy = std::min((y - at.y + ch) % ch, (at.y - y + ch) % ch);
      const float* row = response_.ptr<float>(y);
      for (int x = 0; x < cw; ++x) {
        const int ddx = std::min((x - at.x + cw) % cw, (at.x - x + cw) % cw);
        if (ddx <= ex && ddy <= ex) continue;
        sum += row[x];
        sum2 += static_cast<double>(row[x]) * row[x];
        ++count;
      }
    }
    const double mean = count > 0 ? sum / count : 0;
    const double sd = count > 1 ? std::sqrt(std::max(0.0, sum2 / count - mean * mean)) : 0;

    const double ww = b.width * window_rel_.width, wh = b.height * window_rel_.height;
    best.ok = true;
    best.peak = peak;
    best.psr = sd > 1e-12 ? (peak - mean) / sd : 0;
    best.scale = s;
    best.box = {b.x + dx * ww / cw, b.y + dy * wh / ch, b.width, b.height};
  }
  return best;
}

}  // namespace roomcast::tracking
