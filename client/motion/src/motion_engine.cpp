#include "roomcast/motion/motion_engine.hpp"

#include <algorithm>
#include <cmath>

#include "portable_math.hpp"

namespace roomcast::motion {

namespace {
constexpr double kPi = 3.14159265358979323846;

// |p|, as OpenCV's cv::norm(cv::Point) computes it.
double norm(Point p) {
  return std::sqrt(static_cast<double>(p.x) * p.x + static_cast<double>(p.y) * p.y);
}
}  // namespace

MotionEngine::MotionEngine(MotionParams params)
    : params_(params), selector_(params.feature), quantiser_(params.levels) {
  params_.block_px = std::max(3, params_.block_px | 1);  // odd, so a block has a centre pixel
  params_.search_px = std::max(1, params_.search_px);
}

void MotionEngine::reset() {
  blocks_.clear();
  history_ = 0;
  theta_ = 0.0;
  last_turn_ = Point2d(1.0, 0.0);
  quantiser_.reset();
  reselect_ = false;
}

void MotionEngine::cut(const GreyImage& gray, TrackedBlock& block, Point origin) const {
  block.origin = origin;
  block.tmpl = GreyBuffer(gray.crop({origin.x, origin.y, params_.block_px, params_.block_px}));
}

bool MotionEngine::nearBorder(const GreyImage& gray, Point origin) const {
  const int h = params_.block_px / 2, m = params_.border_margin_px;
  const Point c = origin + Point{h, h};
  return c.x < h + m || c.y < h + m || c.x > gray.width - 1 - h - m ||
         c.y > gray.height - 1 - h - m;
}

bool MotionEngine::select(const GreyImage& gray) {
  const int h = params_.block_px / 2, m = params_.border_margin_px;
  Rect allowed{h + m, h + m, gray.width - 2 * (h + m), gray.height - 2 * (h + m)};
  if (allowed.width <= 0 || allowed.height <= 0)
    allowed = Rect{h, h, gray.width - 2 * h, gray.height - 2 * h};
  const Point centre{gray.width / 2, gray.height / 2};
  std::vector<Point> around;
  if (params_.mode == MotionMode::Rotation) {
    const int half = params_.rotation_baseline_px / 2;
    around = {centre - Point{half, 0}, centre + Point{half, 0}};
  } else {
    around = {centre};
  }
  // The camera keeps moving while the blocks change: new blocks inherit the last motion so
  // the prediction (and an adaptive window) stays right.
  const Point last_v = blocks_.empty() ? Point{} : blocks_.front().last_v;
  const Point prev_v = blocks_.empty() ? Point{} : blocks_.front().prev_v;
  const Point2d last_motion = blocks_.empty() ? Point2d{} : blocks_.front().last_motion;
  std::vector<TrackedBlock> chosen(around.size());
  std::vector<Point> taken;
  const int step = params_.feature.window_px;
  const double min_apart = params_.rotation_baseline_px / 2.0;
  for (std::size_t k = 0; k < around.size(); ++k) {
    // The centre window first, then rings of windows around it; the first block meeting
    // every criterion (and, in rotation mode, far enough from the other block) wins.
    Feature pick;
    for (int ring = 0; ring <= std::max(0, params_.selection_rings) && !pick.strong; ++ring) {
      for (int dy = -ring; dy <= ring && !pick.strong; ++dy) {
        for (int dx = -ring; dx <= ring && !pick.strong; ++dx) {
          if (std::max(std::abs(dx), std::abs(dy)) != ring) continue;
          const Feature f = selector_.select(gray, around[k] + Point{dx, dy} * step, allowed);
          if (!f.found) continue;
          bool apart = true;
          for (const Point& t : taken) apart = apart && norm(f.centre - t) >= min_apart;
          if (!apart) continue;
          if (f.strong || !pick.found) pick = f;
        }
      }
    }
    if (!pick.found) {
      blocks_.clear();
      return false;
    }
    taken.push_back(pick.centre);
    cut(gray, chosen[k], pick.centre - Point{h, h});
    chosen[k].strong = pick.strong;
    chosen[k].last_v = last_v;
    chosen[k].prev_v = prev_v;
    chosen[k].last_motion = last_motion;
  }
  blocks_ = std::move(chosen);
  reselect_ = false;
  return true;
}

Point2d MotionEngine::subpixel(const TrackedBlock& block, const GreyImage& gray, Point v,
                               std::uint32_t ssd0) const {
  Point2d out(v.x, v.y);
  if (!params_.subpixel) return out;
  const Point at = block.origin + v;
  const int b = params_.block_px;
  const GreyImage tmpl = block.tmpl.view();
  if (at.x >= 1 && at.x + b + 1 <= gray.width) {
    const double sm = FastBlockMatcher::ssd(tmpl, gray, at - Point{1, 0});
    const double sp = FastBlockMatcher::ssd(tmpl, gray, at + Point{1, 0});
    out.x += parabolaOffset(sm, ssd0, sp);
  }
  if (at.y >= 1 && at.y + b + 1 <= gray.height) {
    const double sm = FastBlockMatcher::ssd(tmpl, gray, at - Point{0, 1});
    const double sp = FastBlockMatcher::ssd(tmpl, gray, at + Point{0, 1});
    out.y += parabolaOffset(sm, ssd0, sp);
  }
  return out;
}

MotionResult MotionEngine::step(const GreyImage& gray) {
  MotionResult res;
  if (gray.empty()) return res;
  const int b = params_.block_px, h = b / 2;
  if (gray.width < b + 2 || gray.height < b + 2) return res;
  if (gray.size() != frame_size_) {
    frame_size_ = gray.size();
    blocks_.clear();
  }
  res.theta = theta_;
  res.rotation_level = quantiser_.level();
  if (blocks_.empty()) {
    res.reselected = select(gray);
    return res;
  }

  // Predicted vector per block.
  const std::size_t n = blocks_.size();
  std::vector<Point> pred(n);
  if (params_.mode == MotionMode::Rotation && n == 2) {
    const Point2d c0 = Point2d(blocks_[0].origin) + Point2d(h, h);
    const Point2d c1 = Point2d(blocks_[1].origin) + Point2d(h, h);
    const Point2d mid = 0.5 * (c0 + c1);
    const Point2d t = 0.5 * (blocks_[0].last_motion + blocks_[1].last_motion);
    const double cs = last_turn_.x, sn = last_turn_.y;
    const Point2d cur[2] = {c0, c1};
    for (std::size_t k = 0; k < 2; ++k) {
      const Point2d r = cur[k] - mid;
      const Point2d q(cs * r.x - sn * r.y + mid.x + t.x, sn * r.x + cs * r.y + mid.y + t.y);
      pred[k] = Point{static_cast<int>(std::lround(q.x - cur[k].x)),
                      static_cast<int>(std::lround(q.y - cur[k].y))};
    }
  } else {
    for (std::size_t k = 0; k < n; ++k) pred[k] = blocks_[k].last_v;
  }

  std::vector<BlockMatch> match(n);
  std::vector<Point2d> motion(n);
  double confidence = 1.0;
  bool degraded = false;
  const double px = static_cast<double>(b) * b;
  for (std::size_t k = 0; k < n; ++k) {
    TrackedBlock& blk = blocks_[k];
    SearchWindow window = SearchWindow::around({0, 0}, params_.search_px);
    if (params_.adaptive_window && history_ >= 2) {
      const Point dv = blk.last_v - blk.prev_v;
      const int change = std::max(std::abs(dv.x), std::abs(dv.y));
      const int radius = std::min(params_.search_px,
                                  params_.adaptive_min_radius_px +
                                      static_cast<int>(std::ceil(params_.adaptive_gain * change)));
      const int lim = 2 * params_.search_px;
      const Point c{std::clamp(pred[k].x, -lim + radius, lim - radius),
                    std::clamp(pred[k].y, -lim + radius, lim - radius)};
      window = SearchWindow::around(c, radius);
    }
    match[k] = matcher_.search(blk.tmpl.view(), gray, blk.origin, window, pred[k], &stats_);
    if (!match[k].valid) {
      blocks_.clear();
      history_ = 0;
      res.reselected = select(gray);
      return res;
    }
    const Point v = match[k].v;
    motion[k] = subpixel(blk, gray, v, match[k].ssd);
    const double ssd_px = match[k].ssd / px;
    double c = 1.0 / (1.0 + ssd_px / params_.confidence_ssd_per_px);
    if (!blk.strong) c *= 0.5;
    // A minimum on the window's edge may be the edge of a larger motion.
    if (v.x == window.min_dx || v.x == window.max_dx || v.y == window.min_dy ||
        v.y == window.max_dy)
      c *= 0.5;
    confidence = std::min(confidence, c);
    if (ssd_px > params_.reselect_ssd_per_px) degraded = true;
  }

  res.valid = true;
  ++history_;
  res.integer = match[0].v;
  res.ssd = match[0].ssd;
  res.confidence = confidence;
  if (params_.mode == MotionMode::Rotation && n == 2) {
    const Point2d a = Point2d(blocks_[1].origin - blocks_[0].origin);
    const Point2d e = a + motion[1] - motion[0];
    // The turn's cosine and sine come from the same cross and dot products, not from cos()
    // and sin(), which differ in the last bit between C libraries (portable_math.hpp).
    const double cross = a.x * e.y - a.y * e.x, dot = a.x * e.x + a.y * e.y;
    const double len = std::sqrt(cross * cross + dot * dot);
    res.dtheta = detail::atan2Portable(cross, dot);
    last_turn_ = len > 0.0 ? Point2d(dot / len, cross / len) : Point2d(1.0, 0.0);
    res.dx = 0.5 * (motion[0].x + motion[1].x);
    res.dy = 0.5 * (motion[0].y + motion[1].y);
    theta_ += res.dtheta;
  } else {
    res.dx = motion[0].x;
    res.dy = motion[0].y;
  }
  res.theta = theta_;
  res.rotation_level = quantiser_.update(theta_ * 180.0 / kPi);

  bool border = false;
  for (std::size_t k = 0; k < n; ++k) {
    TrackedBlock& blk = blocks_[k];
    blk.prev_v = blk.last_v;
    blk.last_v = match[k].v;
    blk.last_motion = motion[k];
    cut(gray, blk, blk.origin + match[k].v);
    border = border || nearBorder(gray, blk.origin);
  }
  if (reselect_ || border || degraded) res.reselected = select(gray);
  return res;
}

}  // namespace roomcast::motion
