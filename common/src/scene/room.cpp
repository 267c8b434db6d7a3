#include "scene/room.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>

#include <opencv2/imgcodecs.hpp>

#include "scene/noise.hpp"

namespace roomcast::scene {

namespace {

cv::Mat3b loadTexture(const std::string& path, const char* key) {
  if (path.empty()) return {};
  cv::Mat3b image = cv::imread(path, cv::IMREAD_COLOR);
  if (image.empty())
    throw std::runtime_error(std::string("scene.") + key + ": cannot read image '" + path + "'");
  return image;
}

// Dark colours of hair (BGR): the clutter a colour histogram of a head may match.
constexpr std::array<std::array<double, 3>, 4> kHairLike{
    {{28, 40, 62}, {34, 55, 84}, {25, 25, 28}, {40, 46, 58}}};

}  // namespace

Room::Room(const SceneSection& scene, std::uint64_t seed)
    : scene_(scene),
      seed_(seed),
      wall_texture_(loadTexture(scene.wall_texture, "wall_texture")),
      floor_texture_(loadTexture(scene.floor_texture, "floor_texture")) {
  size_ = scene.room_size_m;
  const double sx = size_[0] / 8.0;
  board_lo_ = {1.2 * sx, 0.9};
  board_hi_ = {6.8 * sx, 2.1};
  // Two rows of student desks.
  const cv::Vec3d desk{120, 160, 192};
  std::vector<std::pair<double, std::pair<double, double>>> rows;  // desk front y, x0..x1
  for (double y : {3.2, 4.5}) {
    if (y + 0.6 > size_[1] - 0.2) continue;
    for (auto [x0, x1] : {std::pair{1.0, 3.3}, std::pair{4.7, 7.0}}) {
      desks_.push_back({{x0 * sx, y, 0.71}, {x1 * sx, y + 0.6, 0.75}, desk});
      desks_.push_back({{x0 * sx, y + 0.55, 0.3}, {x1 * sx, y + 0.58, 0.71}, desk * 0.7});
      rows.push_back({y, {x0 * sx, x1 * sx}});
    }
  }
  addClutter(rows);
}

// Chairs behind the desks, monitors on them, bags on the floor in front of them: boxes in
// hair-like colours at seeded places (none of them where the people walk: y < 2.95 m).
void Room::addClutter(const std::vector<std::pair<double, std::pair<double, double>>>& rows) {
  if (rows.empty()) return;
  auto colour = [&](std::uint64_t salt, int i) {
    const auto& c = kHairLike[static_cast<std::size_t>(hash01(seed_ + salt, i) * 4) % 4];
    return cv::Vec3d(c[0], c[1], c[2]) * (0.85 + 0.3 * hash01(seed_ + salt + 1, i));
  };
  auto place = [&](std::uint64_t salt, int i, double width, double& x, double& y) {
    const auto& row =
        rows[static_cast<std::size_t>(hash01(seed_ + salt, i) * rows.size()) % rows.size()];
    const double span = std::max(0.0, row.second.second - row.second.first - width);
    x = row.second.first + span * hash01(seed_ + salt + 1, i);
    y = row.first;
  };
  for (int i = 0; i < scene_.chairs; ++i) {
    double x, y;
    place(100, i, 0.45, x, y);
    if (y + 1.2 > size_[1]) continue;
    const cv::Vec3d c = colour(110, i);
    desks_.push_back({{x, y + 0.72, 0.42}, {x + 0.45, y + 1.12, 0.47}, c});            // seat
    desks_.push_back({{x, y + 1.08, 0.47}, {x + 0.45, y + 1.13, 0.95}, c});            // back
    desks_.push_back({{x + 0.2, y + 0.9, 0.0}, {x + 0.25, y + 0.95, 0.42}, c * 0.8});  // leg
  }
  for (int i = 0; i < scene_.monitors; ++i) {
    double x, y;
    place(120, i, 0.5, x, y);
    const cv::Vec3d c = colour(130, i);
    desks_.push_back({{x, y + 0.12, 0.75}, {x + 0.5, y + 0.16, 1.07}, c});       // screen
    desks_.push_back({{x + 0.2, y + 0.16, 0.75}, {x + 0.3, y + 0.3, 0.78}, c});  // foot
  }
  for (int i = 0; i < scene_.bags; ++i) {
    double x, y;
    place(140, i, 0.32, x, y);
    const cv::Vec3d c = colour(150, i);
    desks_.push_back({{x, y - 0.22, 0.0}, {x + 0.32, y - 0.04, 0.36}, c});
  }
}

// The photograph `image` as an albedo at (u, v) metres on its surface, repeating every
// scene.texture_tile_m, bilinear.
cv::Vec3d Room::textureAt(const cv::Mat3b& image, double u, double v) const {
  const double tile = scene_.texture_tile_m;
  const double fu = (u / tile - std::floor(u / tile)) * image.cols;
  const double fv = (1.0 - (v / tile - std::floor(v / tile))) * image.rows;
  const int u0 = std::clamp(static_cast<int>(std::floor(fu)), 0, image.cols - 1);
  const int v0 = std::clamp(static_cast<int>(std::floor(fv)), 0, image.rows - 1);
  const int u1 = (u0 + 1) % image.cols, v1 = (v0 + 1) % image.rows;
  const double a = std::clamp(fu - u0, 0.0, 1.0), b = std::clamp(fv - v0, 0.0, 1.0);
  const auto px = [&](int r, int c) {
    const cv::Vec3b& p = image(r, c);
    return cv::Vec3d(p[0], p[1], p[2]);
  };
  return (px(v0, u0) * (1 - a) + px(v0, u1) * a) * (1 - b) +
         (px(v1, u0) * (1 - a) + px(v1, u1) * a) * b;
}

cv::Vec3d Room::trace(const cv::Vec3d& o, const cv::Vec3d& d, double& t_out) const {
  // Exit point of the room box.
  double t = std::numeric_limits<double>::infinity();
  int axis = 0;
  for (int i = 0; i < 3; ++i) {
    if (std::abs(d[i]) < 1e-12) continue;
    const double ti = ((d[i] > 0 ? size_[i] : 0.0) - o[i]) / d[i];
    if (ti < t) {
      t = ti;
      axis = i;
    }
  }
  cv::Vec3d n{0, 0, 0};
  n[axis] = d[axis] > 0 ? -1 : 1;
  int hit = 0;  // 0 room, 1 pillar, 2 desk
  const Box* desk_hit = nullptr;
  if (scene_.occluder) {
    const double px = scene_.pillar_xy_m[0], py = scene_.pillar_xy_m[1], r = scene_.pillar_radius_m;
    const double ox = o[0] - px, oy = o[1] - py;
    const double a = d[0] * d[0] + d[1] * d[1], b = ox * d[0] + oy * d[1];
    const double c = ox * ox + oy * oy - r * r;
    const double h = b * b - a * c;
    if (a > 1e-12 && h >= 0) {
      const double tp = (-b - std::sqrt(h)) / a;
      if (tp > 0 && tp < t) {
        t = tp;
        hit = 1;
        const cv::Vec3d q = o + d * tp;
        n = cv::normalize(cv::Vec3d(q[0] - px, q[1] - py, 0));
      }
    }
  }
  for (const Box& box : desks_) {
    double tb;
    cv::Vec3d nb;
    if (hitBox(box, o, d, tb, nb) && tb < t) {
      t = tb;
      n = nb;
      hit = 2;
      desk_hit = &box;
    }
  }
  t_out = t;
  const cv::Vec3d q = o + d * t;
  cv::Vec3d albedo;
  if (hit == 1) {
    const double ang = std::atan2(q[1] - scene_.pillar_xy_m[1], q[0] - scene_.pillar_xy_m[0]);
    albedo = cv::Vec3d(150, 152, 155) * (0.88 + 0.2 * fbm(seed_ + 40, ang * 3.0, q[2] * 6.0));
  } else if (hit == 2) {
    albedo = desk_hit->albedo * (0.92 + 0.12 * valueNoise(seed_ + 50, q[0] * 20, q[1] * 2));
  } else {
    albedo = roomAlbedo(q, axis, d[axis] > 0);
  }
  double shade = 0.62 + 0.38 * std::max(0.0, n.dot(kLight));
  // A little ambient occlusion towards the room's edges.
  if (hit == 0) {
    double edge = 1e9;
    for (int i = 0; i < 3; ++i)
      if (i != axis) edge = std::min({edge, q[i], size_[i] - q[i]});
    shade *= 1.0 - 0.18 * std::exp(-edge / 0.25);
  }
  return albedo * shade;
}

cv::Vec3d Room::roomAlbedo(const cv::Vec3d& q, int axis, bool positive) const {
  const double x = q[0], y = q[1], z = q[2];
  if (axis == 2 && !positive && !floor_texture_.empty()) return textureAt(floor_texture_, x, y);
  if (axis == 2 && !positive) {  // floor: wooden planks along x
    const double plank_w = 0.14;
    const auto j = static_cast<std::int64_t>(std::floor(y / plank_w));
    const double off = hash01(seed_ + 10, j) * 1.3;
    const auto k = static_cast<std::int64_t>(std::floor((x + off) / 1.3));
    const double tone = 0.8 + 0.35 * hash01(seed_ + 11, j, k);
    const double grain = 0.88 + 0.16 * valueNoise(seed_ + 12, x * 6.0, y * 60.0);
    const double fy = y / plank_w - std::floor(y / plank_w);
    const double fx = (x + off) / 1.3 - std::floor((x + off) / 1.3);
    const double gap = (fy < 0.05 || fx < 0.006) ? 0.55 : 1.0;
    return cv::Vec3d(58, 92, 138) * (tone * grain * gap);
  }
  if (axis == 2) {  // ceiling tiles
    const double fx = x / 0.6 - std::floor(x / 0.6), fy = y / 0.6 - std::floor(y / 0.6);
    const bool line = fx < 0.03 || fy < 0.03;
    return cv::Vec3d(222, 226, 228) *
           (line ? 0.8 : 0.97 + 0.03 * valueNoise(seed_ + 13, x * 9, y * 9));
  }
  // Walls: a plaster texture, a skirting board.
  const double u = axis == 0 ? y : x;  // horizontal coordinate along the wall
  if (z < 0.1) return {62, 64, 70};
  cv::Vec3d wall = !wall_texture_.empty()
                       ? textureAt(wall_texture_, u, z)
                       : cv::Vec3d(172, 196, 214) *
                             (0.9 + 0.14 * fbm(seed_ + 20 + axis * 2 + positive, u * 3.0, z * 3.0));
  if (axis == 1 && !positive) return frontWall(x, z, wall);
  if (axis == 0 && positive) {  // right wall: two windows
    for (double y0 : {1.2, 3.2}) {
      if (y > y0 && y < y0 + 1.4 && z > 1.0 && z < 2.4) {
        const double fy = y - y0, fz = z - 1.0;
        const bool frame =
            fy < 0.05 || fy > 1.35 || fz < 0.05 || fz > 1.35 || std::abs(fy - 0.7) < 0.025;
        if (frame) return {225, 228, 230};
        return cv::Vec3d(245, 222, 190) * (0.9 + 0.1 * fz / 1.4) +
               cv::Vec3d(10, 10, 10) * valueNoise(seed_ + 30, y * 2, z * 2);
      }
    }
  }
  if (axis == 0 && !positive) {  // left wall: a notice board with papers
    if (y > 3.8 && y < 5.2 && z > 1.1 && z < 1.8) {
      for (int i = 0; i < 6; ++i) {
        const double py = 3.9 + 1.15 * hash01(seed_ + 31, i),
                     pz = 1.15 + 0.4 * hash01(seed_ + 32, i);
        if (y > py && y < py + 0.2 && z > pz && z < pz + 0.26)
          return cv::Vec3d(235, 238, 240) - cv::Vec3d(30, 10, 0) * hash01(seed_ + 33, i);
      }
      return cv::Vec3d(70, 120, 165) * (0.85 + 0.25 * valueNoise(seed_ + 34, y * 40, z * 40));
    }
  }
  if (axis == 1 && positive) {  // back wall: a door
    if (x > 0.6 && x < 1.5 && z < 2.1) {
      if (std::abs(x - 1.38) < 0.03 && std::abs(z - 1.0) < 0.02) return {160, 165, 170};
      return cv::Vec3d(48, 78, 118) * (0.9 + 0.15 * valueNoise(seed_ + 35, x * 3, z * 30));
    }
  }
  return wall;
}

// The blackboard: a green board in an aluminium frame with lines of chalk writing.
cv::Vec3d Room::frontWall(double x, double z, const cv::Vec3d& wall) const {
  const double frame = 0.035;
  if (x < board_lo_[0] - frame || x > board_hi_[0] + frame || z < board_lo_[1] - frame ||
      z > board_hi_[1] + frame)
    return wall;
  if (x < board_lo_[0] || x > board_hi_[0] || z < board_lo_[1] || z > board_hi_[1])
    return {178, 180, 184};
  cv::Vec3d board = cv::Vec3d(52, 78, 44) * (0.9 + 0.2 * fbm(seed_ + 40, x * 2.5, z * 2.5));
  // Chalk writing: rows of words, each a run of glyph cells with a random 3x5 bitmap.
  const double row_h = 0.13, glyph_w = 0.045, glyph_h = 0.075;
  const double rz = (board_hi_[1] - 0.08 - z) / row_h;
  const auto row = static_cast<std::int64_t>(std::floor(rz));
  const double in_row = (rz - std::floor(rz)) * row_h;
  if (row >= 0 && row < 7 && in_row < glyph_h) {
    const double line_len =
        (0.35 + 0.6 * hash01(seed_ + 41, row)) * (board_hi_[0] - board_lo_[0] - 0.3);
    const double gx = (x - board_lo_[0] - 0.15) / glyph_w;
    if (gx > 0 && gx * glyph_w < line_len) {
      const auto cell = static_cast<std::int64_t>(std::floor(gx));
      const bool space = hash01(seed_ + 42, row, cell) < 0.16;
      if (!space) {
        const double cx = (gx - std::floor(gx)) * 4.0;  // 3 columns + 1 spacing
        const double cy = in_row / glyph_h * 5.0;
        if (cx < 3.0) {
          const auto bits = static_cast<std::uint32_t>(hash01(seed_ + 43, row, cell) * 32768.0);
          const int bit = static_cast<int>(cy) * 3 + static_cast<int>(cx);
          if ((bits >> bit) & 1u) return {200, 212, 210};
        }
      }
    }
  }
  return board;
}

}  // namespace roomcast::scene
