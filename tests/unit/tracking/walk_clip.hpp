#pragma once
// The walking clips of issue 27 item 5, for the tracker's unit tests and `roomcast-eval track
// --walk`: a person (blob_scene.hpp's two-coloured head over a shirt) walking at a constant
// speed given in head-box widths per frame over a textured, noisy background, deterministic
// per seed.
// - Occlusion: walks round an oval track (constant speed, the direction turning smoothly at
//   its ends) for `walk_frames`, then behind a board (a flat panel with a dark frame, static in
//   the image) that hides his head wholly for `hidden_frames`, and comes out walking on for
//   `walk_frames` more. A static look-alike (a dark chair-back) stands below the track.
// - Leave: walks right from the left third, out through the right edge, on until his head has
//   been wholly outside for about `hidden_frames`, turns and walks back in for `walk_frames`.
//   A static look-alike (a dark chair-back of the hair's colour) stands near that edge.
#include <algorithm>
#include <cmath>
#include <numbers>
#include <optional>

#include <opencv2/imgproc.hpp>

#include "blob_scene.hpp"
#include "roomcast/tracking/tracker.hpp"

namespace walk {

enum class Kind { Occlusion, Leave };

struct Clip {
  Kind kind = Kind::Occlusion;
  double speed_widths = 0.3;     // head-box widths per frame
  int walk_frames = 90;          // 3 s at 30 fps
  int hidden_frames = 30;        // 1 s
  bool chair_like_face = false;  // the chair has a cushion of the face's colour (rho ~0.9)
  int stand_frames = 0;          // stands at the start of the track this long before walking
  int seed = 1;
  cv::Size size{640, 360};
  double hx = 12, hy = 15;  // the head's half axes, px

  double speedPx() const { return speed_widths * 2 * hx; }

  // Leave: the turning point beyond the right edge, so that the head is wholly outside for
  // about hidden_frames.
  double leaveStartX() const { return size.width / 3.0; }
  double leaveTurnX() const { return size.width + hx + 0.5 * hidden_frames * speedPx(); }

  int frameCount() const {
    if (kind == Kind::Occlusion) return stand_frames + 2 * walk_frames + hidden_frames;
    const double out_and_back = 2 * (leaveTurnX() - leaveStartX());
    return stand_frames + static_cast<int>(std::ceil(out_and_back / speedPx())) + walk_frames;
  }

  // The head on frame i (it may lie outside the image).
  roomcast::tracking::Ellipse head(int i) const {
    const double s = std::max(0, i - stand_frames) * speedPx();  // distance walked
    if (kind == Kind::Leave) {
      const double x0 = leaveStartX(), turn = leaveTurnX();
      const double x = x0 + s <= turn ? x0 + s : 2 * turn - (x0 + s);
      return {x, size.height * 0.4, hx, hy};
    }
    // The oval: two straights of length 2a joined by half circles of radius r, clockwise from
    // the left end of the top straight.
    const double cx = size.width / 2.0, cy = size.height * 0.4, r = size.height * 0.22;
    const double a = size.width * 0.3;
    const double straight = 2 * a, bend = std::numbers::pi * r;
    double d = std::fmod(s, 2 * straight + 2 * bend);
    if (d < straight) return {cx - a + d, cy - r, hx, hy};
    d -= straight;
    if (d < bend) {
      const double phi = d / r - std::numbers::pi / 2;
      return {cx + a + r * std::cos(phi), cy + r * std::sin(phi), hx, hy};
    }
    d -= bend;
    if (d < straight) return {cx + a - d, cy + r, hx, hy};
    d -= straight;
    const double phi = d / r + std::numbers::pi / 2;
    return {cx - a + r * std::cos(phi), cy + r * std::sin(phi), hx, hy};
  }

  // The person's box on frame i: the head and the shirt below it.
  cv::Rect2d personBox(int i) const {
    const auto e = head(i);
    return {e.x - 1.3 * e.hx, e.y - e.hy, 2.6 * e.hx, 6 * e.hy};
  }

  // Occlusion: the board, every box of the person while he is to be hidden (2 px more).
  std::optional<cv::Rect2d> board() const {
    if (kind != Kind::Occlusion) return std::nullopt;
    const int from = stand_frames + walk_frames;
    cv::Rect2d r = personBox(from);
    for (int i = from + 1; i < from + hidden_frames; ++i) r |= personBox(i);
    return cv::Rect2d(r.x - 2, r.y - 2, r.width + 4, r.height + 4);
  }

  // The fraction of the head's box inside the image and not behind the board (0-1).
  double visible(int i) const {
    const auto e = head(i);
    const cv::Rect2d box(e.x - e.hx, e.y - e.hy, 2 * e.hx, 2 * e.hy);
    const cv::Rect2d in = box & cv::Rect2d(0, 0, size.width, size.height);
    double area = in.area();
    if (auto b = board()) area -= (in & *b).area();
    return std::max(0.0, area) / box.area();
  }

  // The static look-alike: a chair-back of the hair's colour, by the right edge (Leave) or
  // below the track near the board (Occlusion).
  roomcast::tracking::Ellipse chair() const {
    if (kind == Kind::Leave) return {size.width - 70.0, size.height * 0.4 + 70, hx, hy};
    return {size.width * 0.5, size.height * 0.4, hx, hy};
  }

  // A textured wall with the edges of a room on it (framed boards, posters, desks), which a
  // layout cue also learns.
  cv::Mat background() const {
    cv::Mat bg = blob::background(size, 100 + seed);
    cv::RNG rng(200 + seed);
    for (int k = 0; k < 14; ++k) {
      const int w = rng.uniform(40, 160), h = rng.uniform(30, 120);
      const cv::Rect r(rng.uniform(0, size.width - w), rng.uniform(0, size.height - h), w, h);
      const cv::Scalar fill(rng.uniform(60, 200), rng.uniform(70, 200), rng.uniform(60, 180));
      cv::rectangle(bg, r, fill, cv::FILLED);
      cv::rectangle(bg, r, fill * 0.35, 2);
    }
    return bg;
  }

  // Frame i over `bg` (background()), with the sensor noise of `rng`.
  cv::Mat frame(int i, const cv::Mat& bg, cv::RNG& rng) const {
    cv::Mat img = bg.clone();
    blob::drawHead(img, chair(), !chair_like_face);
    const auto e = head(i);
    cv::rectangle(img,
                  cv::Rect(cvRound(e.x - 1.3 * e.hx), cvRound(e.y + e.hy), cvRound(2.6 * e.hx),
                           cvRound(4 * e.hy)),
                  cv::Scalar(120, 60, 40), cv::FILLED);  // a dark-blue shirt
    blob::drawHead(img, e);
    if (auto b = board()) {
      const cv::Rect r(cvRound(b->x), cvRound(b->y), cvRound(b->width), cvRound(b->height));
      cv::rectangle(img, r, cv::Scalar(95, 115, 100), cv::FILLED);
      cv::rectangle(img, r, cv::Scalar(40, 45, 45), 3);
    }
    blob::addNoise(img, rng);
    return img;
  }

  // The front model, enrolled from frame 0 (another noise draw than the clip's).
  roomcast::tracking::TargetModel model() const {
    cv::RNG rng(999 + seed);
    roomcast::tracking::TargetModel m;
    roomcast::tracking::makeTargetModel("front", frame(0, background(), rng), head(0), {}, m);
    return m;
  }
};

}  // namespace walk
