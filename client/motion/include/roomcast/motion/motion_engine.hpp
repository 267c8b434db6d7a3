#pragma once
// MotionEngine: the handheld's camera motion from one or two tracked blocks (Lam & Wong,
// "Mobile Motion Tracking using Onboard Camera"). Each frame, the block(s) cut from the
// previous frame are found in the new one by the exact fast SSD search (FastBlockMatcher),
// refined to sub-pixel by a parabola fit, and the blocks are re-cut at their new positions.
// Blocks are chosen by FeatureSelector near the frame centre and chosen again when they come
// near the border or when the match degrades.
//
// Translation mode tracks one block: (dx, dy) is its image motion. Rotation mode tracks two
// blocks rotation_baseline_px apart: dtheta is the change of the angle of the line between
// them, (dx, dy) the motion of their midpoint, and each block's next position is predicted
// with the rotation matrix of the last dtheta plus the last translation (the seed's
// derivation); the accumulated angle is quantised into levels with hysteresis.
//
// Coordinates are image pixels (x right, y down); an angle is positive from +x towards +y
// (clockwise on screen). dx > 0 means the image content moved right (the camera turned left).
//
// Lifecycle: construct with Params, call step() once per frame in capture order, reset()
// to forget the blocks. Pure computation, no I/O; not thread-safe (one engine per camera).
#include <cstdint>
#include <vector>

#include "roomcast/motion/block_matcher.hpp"
#include "roomcast/motion/feature_selector.hpp"
#include "roomcast/motion/grey_image.hpp"
#include "roomcast/motion/rotation_quantiser.hpp"

namespace roomcast::motion {

enum class MotionMode { Translation, Rotation };

struct MotionParams {
  MotionMode mode = MotionMode::Translation;
  int block_px = 17;     // tracked block side (odd)
  int search_px = 16;    // full search window: +-search_px around 0
  bool subpixel = true;  // parabola refinement of the SSD minimum
  // Adaptive window (the seed's): search only +-radius around the predicted vector, with
  // radius = adaptive_min_radius_px + adaptive_gain * |last change of the vector|, at most
  // search_px; the vector itself may then reach 2 * search_px. Faster, but not exact. The
  // first two vectors after a start or a loss use the full window (no motion history yet).
  bool adaptive_window = false;
  int adaptive_min_radius_px = 4;
  double adaptive_gain = 2.0;
  FeatureParams feature;  // selection of the block(s)
  // When the window at the centre has no block meeting the criteria (a blank wall), windows
  // around it are tried, ring by ring (8 per ring, one window apart), up to this many rings.
  int selection_rings = 2;
  int border_margin_px = 16;            // reselect when a block centre is this near the border
  double reselect_ssd_per_px = 300.0;   // reselect when the best SSD per pixel exceeds this
  double confidence_ssd_per_px = 60.0;  // confidence = 1 / (1 + ssd_per_px / this)
  int rotation_baseline_px = 96;        // distance between the two blocks' selection windows
  RotationLevelParams levels;           // quantisation of the accumulated angle
};

struct MotionResult {
  bool valid = false;  // false on the first frame, after reset, or when lost
  double dx = 0.0;     // image motion since the previous frame, pixels (sub-pixel)
  double dy = 0.0;
  double dtheta = 0.0;      // rotation since the previous frame, radians (rotation mode)
  double theta = 0.0;       // accumulated rotation, radians
  int rotation_level = 0;   // quantised accumulated rotation (0 = neutral)
  double confidence = 0.0;  // [0, 1]
  Point integer;            // integer vector of the first block
  std::uint32_t ssd = 0;    // best SSD of the first block
  bool reselected = false;  // blocks were (re)selected on this frame
};

// One tracked block: its template cut from the last frame and where it was cut.
struct TrackedBlock {
  Point origin;         // top-left of the template in the last frame
  GreyBuffer tmpl;      // block_px x block_px (owned copy)
  Point last_v;         // last integer vector
  Point prev_v;         // the one before (the adaptive window grows with the change)
  Point2d last_motion;  // last sub-pixel motion
  bool strong = false;  // the feature met every selection criterion
};

class MotionEngine {
 public:
  explicit MotionEngine(MotionParams params = {});

  // Feeds one 8-bit grey frame (motion/opencv.hpp's greyView() for a cv::Mat). A frame of
  // another size than the last one forgets the blocks.
  MotionResult step(const GreyImage& gray);
  void reset();

  const MotionParams& params() const { return params_; }
  const std::vector<TrackedBlock>& blocks() const { return blocks_; }
  const SearchStats& stats() const { return stats_; }
  // Forces a new feature selection on the next frame (benchmarks, user request).
  void requestReselect() { reselect_ = true; }

 private:
  bool select(const GreyImage& gray);
  void cut(const GreyImage& gray, TrackedBlock& block, Point origin) const;
  Point2d subpixel(const TrackedBlock& block, const GreyImage& gray, Point v,
                   std::uint32_t ssd0) const;
  bool nearBorder(const GreyImage& gray, Point origin) const;

  MotionParams params_;
  FeatureSelector selector_;
  FastBlockMatcher matcher_;
  RotationQuantiser quantiser_;
  std::vector<TrackedBlock> blocks_;
  SearchStats stats_;
  Size frame_size_;
  double theta_ = 0.0;
  Point2d last_turn_{1.0, 0.0};  // cos and sin of the last dtheta (the rotation prediction)
  bool reselect_ = false;
  int history_ = 0;  // vectors measured since the start (the adaptive window needs two)
};

}  // namespace roomcast::motion
