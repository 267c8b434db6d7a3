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

// A box the filter can work on: finite, at least 2x2 px, and not absurdly large or far (the
// window's integer grid is computed from it).
bool usable(const cv::Rect2d& box) {
  constexpr double kFar = 1e6;
  return std::isfinite(box.x) && std::isfinite(box.y) && box.width >= 2 && box.height >= 2 &&
         box.width <= kFar && box.height <= kFar && std::abs(box.x) <= kFar &&
         std::abs(box.y) <= kFar;
}

}  // namespace

bool CorrelationFilter::init(const cv::Mat& bgr, const cv::Rect2d& box) {
  ready_ = false;
  ++detections_;  // an earlier detection is another filter's (update(bgr, d) re-extracts)
  if (bgr.empty() || bgr.type() != CV_8UC3 || !usable(box)) return false;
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
  makePlans();

  extract(bgr, box);
  transform();
  makeLabel(box);
  learn(spectra_, 1.0);
  ready_ = true;
  return true;
}

void CorrelationFilter::makeLabel(const cv::Rect2d& box) {
  // The box's centre in the window, in cells from the window's centre: the window lies on
  // whole frame pixels, so it is up to half a pixel off the box.
  const int cw = cells_.width, ch = cells_.height;
  const double ox = (box.x + box.width / 2 - (window_.x + window_.width / 2)) * cw / window_.width;
  const double oy =
      (box.y + box.height / 2 - (window_.y + window_.height / 2)) * ch / window_.height;
  const double sigma = params_.sigma_factor * params_.cells_across;
  auto gauss = [&](int i, int n, double o) {
    const double d = (i <= n / 2 ? i : i - n) - o;  // the peak at (0, 0), wrapping round
    return static_cast<float>(std::exp(-0.5 * d * d / (sigma * sigma)));
  };
  label_gx_.resize(static_cast<std::size_t>(cw));
  for (int x = 0; x < cw; ++x) label_gx_[x] = gauss(x, cw, ox);
  label_img_.create(cells_, CV_32F);
  for (int y = 0; y < ch; ++y) {
    const float gy = gauss(y, ch, oy);
    float* row = label_img_.ptr<float>(y);
    for (int x = 0; x < cw; ++x) row[x] = gy * label_gx_[x];
  }
  forward(label_img_, label_);
}

void CorrelationFilter::extract(const cv::Mat& bgr, const cv::Rect2d& box) {
  const int pw = cells_.width * kCellPx, ph = cells_.height * kCellPx;
  // The window on whole frame pixels: its sides rounded, its centre within half a pixel of
  // the box's (makeLabel() and detect() use where it is). Inside the frame it is resampled
  // by cv::resize: the grey level at the patch's pixels, for the gradients, and the colour on
  // 2x2 points per cell, for the cells' mean colour. Where it reaches outside the frame
  // warpAffine samples the same points, borders repeated.
  const int ww = static_cast<int>(std::lround(std::max(2.0, box.width * window_rel_.width)));
  const int wh = static_cast<int>(std::lround(std::max(2.0, box.height * window_rel_.height)));
  const int wx = static_cast<int>(std::lround(box.x + box.width / 2 - ww / 2.0));
  const int wy = static_cast<int>(std::lround(box.y + box.height / 2 - wh / 2.0));
  window_ = cv::Rect2d(wx, wy, ww, wh);
  const cv::Rect window(wx, wy, ww, wh);
  const cv::Size colour_grid(2 * cells_.width, 2 * cells_.height);
  if ((window & cv::Rect(0, 0, bgr.cols, bgr.rows)) == window) {
    const cv::Mat roi = bgr(window);
    cv::cvtColor(roi, roi_grey_, cv::COLOR_BGR2GRAY);
    cv::resize(roi_grey_, patch_, {pw, ph}, 0, 0, cv::INTER_LINEAR);
    cv::resize(roi, colour_, colour_grid, 0, 0, cv::INTER_LINEAR);
  } else {
    // cv::resize's grid: target pixel (u, v) <- window (u + 0.5) w / n - 0.5, ...
    auto map = [&](cv::Size n) {
      const double sx = static_cast<double>(ww) / n.width, sy = static_cast<double>(wh) / n.height;
      return cv::Matx23d(sx, 0, wx + 0.5 * sx - 0.5, 0, sy, wy + 0.5 * sy - 0.5);
    };
    const int flags = cv::INTER_LINEAR | cv::WARP_INVERSE_MAP;
    cv::warpAffine(bgr, colour_, map({pw, ph}), {pw, ph}, flags, cv::BORDER_REPLICATE);
    cv::cvtColor(colour_, patch_, cv::COLOR_BGR2GRAY);
    cv::warpAffine(bgr, colour_, map(colour_grid), colour_grid, flags, cv::BORDER_REPLICATE);
  }
  patch_.convertTo(grey_, CV_32F, 1.0 / 255);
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
  // The cells' mean colour (of their 2x2 points), then Lab, converted in float.
  cv::resize(colour_, lab_, cells_, 0, 0, cv::INTER_AREA);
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

void CorrelationFilter::makePlans() {
  // What cv::dft and cv::idft build on each call (the same transforms), built once per grid.
  dft_ = cv::hal::DFT2D::create(cells_.width, cells_.height, CV_32F, 1, 1, 0);
  idft_ = cv::hal::DFT2D::create(cells_.width, cells_.height, CV_32F, 1, 1,
                                 CV_HAL_DFT_INVERSE | CV_HAL_DFT_SCALE);
}

void CorrelationFilter::forward(const cv::Mat& image, cv::Mat& spectrum) const {
  spectrum.create(cells_, CV_32FC1);
  dft_->apply(image.data, image.step, spectrum.data, spectrum.step);
}

void CorrelationFilter::transform() {
  spectra_.resize(features_.size());
  for (std::size_t l = 0; l < features_.size(); ++l) forward(features_[l], spectra_[l]);
}

void CorrelationFilter::learn(const std::vector<cv::Mat>& spectra, double rate) {
  numerator_.resize(spectra.size());
  spectral_energy_.create(cells_, CV_32FC1);
  spectral_energy_.setTo(0);
  cv::Mat& energy = spectral_energy_;
  for (std::size_t l = 0; l < spectra.size(); ++l) {
    cv::mulSpectrums(label_, spectra[l], product_, 0, true);  // G conj(F_l)
    if (rate >= 1.0)
      product_.copyTo(numerator_[l]);
    else
      cv::addWeighted(numerator_[l], 1.0 - rate, product_, rate, 0.0, numerator_[l]);
    cv::mulSpectrums(spectra[l], spectra[l], product_, 0, true);  // |F_l|^2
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
  if (!ready_ || bgr.empty() || bgr.type() != CV_8UC3 || !usable(box)) return;
  extract(bgr, box);
  transform();
  makeLabel(box);
  learn(spectra_, params_.learning_rate);
}

void CorrelationFilter::update(const cv::Mat& bgr, const Detection& d) {
  if (!ready_ || !d.ok) return;
  if (d.id != detections_ || detected_in_ != bgr.data || !(d.shift <= params_.reuse_cells)) {
    update(bgr, d.box);
    return;
  }
  window_ = detected_window_;
  makeLabel(d.box);
  learn(detected_spectra_, params_.learning_rate);
}

CorrelationFilter::Detection CorrelationFilter::detect(const cv::Mat& bgr, const cv::Rect2d& box,
                                                       bool scales) {
  Detection best;
  if (!ready_ || bgr.empty() || bgr.type() != CV_8UC3 || !usable(box)) return best;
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
    response_.create(cells_, CV_32FC1);
    idft_->apply(response_spec_.data, response_spec_.step, response_.data, response_.step);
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

    // The peak is where the target's centre lies in the window (makeLabel()).
    const double x = window_.x + window_.width / 2 + dx * window_.width / cw;
    const double y = window_.y + window_.height / 2 + dy * window_.height / ch;
    best.ok = true;
    best.peak = peak;
    best.psr = sd > 1e-12 ? (peak - mean) / sd : 0;
    best.scale = s;
    best.shift = std::hypot(dx, dy);
    best.box = {x - b.width / 2, y - b.height / 2, b.width, b.height};
    std::swap(spectra_, detected_spectra_);  // kept for update(bgr, best)
    detected_window_ = window_;
  }
  if (best.ok) {
    best.id = ++detections_;
    detected_in_ = bgr.data;
  }
  return best;
}

}  // namespace roomcast::tracking
