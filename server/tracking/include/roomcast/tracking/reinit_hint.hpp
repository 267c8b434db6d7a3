#pragma once
// ReinitHint: one re-initialisation hint from the editor (Tracker::hintLine, hintPoint), checked
// and normalised, and the positions the tracker redraws a fraction of its samples at: along the
// line a x + b y + c = 0 within the image (Gaussian sigma across it), or around a point with a
// covariance (p + L z, L its Cholesky factor). It also says whether a box lies well off the
// hint (the tracker's layout lock lets go of a box the editor disagrees with). Lifecycle: made
// by line() or point() (nullopt for bad input), clipTo() the frame, then draw() per sample;
// the tracker keeps one for the next update() only. Pure computation, one thread.

#include <optional>

#include <opencv2/core.hpp>

namespace roomcast::tracking {

class ReinitHint {
 public:
  // nullopt for NaN/inf values, sigma_px < 0, a degenerate line (a = b = 0), fraction outside
  // (0, 1] or negative axes.
  static std::optional<ReinitHint> line(double a, double b, double c, double sigma_px,
                                        double fraction, cv::Size2d axes);
  // nullopt for NaN/inf values, a covariance that is not positive semi-definite (px^2, the
  // off-diagonal terms averaged), fraction outside (0, 1] or negative axes.
  static std::optional<ReinitHint> point(cv::Point2d point, cv::Matx22d cov, double fraction,
                                         cv::Size2d axes);

  bool isLine() const { return line_; }
  double fraction() const { return fraction_; }  // of the samples to redraw, (0, 1]
  cv::Size2d axes() const { return axes_; }      // expected head size; 0: the tracker's own

  // Prepares draw() for an image of `size`: a line is clipped to [0, w-1] x [0, h-1]. False
  // when the line misses the image, or the point lies outside it by more than 3 sigma (the
  // covariance's larger axis) plus the head's half size (`axes`, else 0): no sample drawn
  // there could be on a head in the image.
  bool clipTo(cv::Size size);
  // One position (after clipTo() returned true): uniform along the clipped line then Gaussian
  // across it (two draws from `rng`, in that order), or p + L z (two Gaussian draws).
  cv::Point2d draw(cv::RNG& rng) const;

  // Whether `box` lies well off the hint: its centre more than 3 sigma plus half its diagonal
  // from the line, or from the point (sigma: the covariance's larger axis).
  bool misses(const cv::Rect2d& box) const;

 private:
  ReinitHint() = default;

  bool line_ = true;
  double a_ = 0, b_ = 0, c_ = 0, sigma_ = 0;  // line, a^2 + b^2 = 1
  cv::Point2d point_;                         // point: point + L z
  double l11_ = 0, l21_ = 0, l22_ = 0;
  double fraction_ = 0;
  cv::Size2d axes_;
  cv::Point2d p0_, p1_;  // the line within the image (clipTo())
};

}  // namespace roomcast::tracking
