#pragma once
// The static geometry of the synthetic classroom (Room): walls, floor, ceiling, the board,
// windows, a door, a notice board, two rows of desks and the occluding pillar, each with its
// procedural material (planks, ceiling tiles, plaster, chalk writing) or a photograph mapped
// onto the walls and floor (scene.wall_texture, floor_texture), and the hard room's dark
// chairs, monitors and bags (boxes beside the desks), lit by the scene's one
// light (kLight, which also lights the people). Room::trace finds the nearest static surface
// along a ray and its shaded colour; the scene traces every pixel once, when it builds each
// camera's background. Pure computation: a Room is immutable after construction, so trace()
// may run on several threads at once.

#include <cstdint>
#include <utility>
#include <vector>

#include <opencv2/core.hpp>

#include "roomcast/common/room_config.hpp"
#include "scene/primitive.hpp"

namespace roomcast::scene {

// Light from above, towards the room (the same for the room and the people).
inline const cv::Vec3d kLight = cv::normalize(cv::Vec3d(0.25, 0.55, 0.8));
inline const cv::Vec3f kLightF(kLight);

class Room {
 public:
  // The room of `scene` (its size, pillar); `seed` draws its textures.
  Room(const SceneSection& scene, std::uint64_t seed);

  // Nearest static surface along the ray o + t d (d a unit vector): its colour (before camera
  // gain) and distance t_out.
  cv::Vec3d trace(const cv::Vec3d& o, const cv::Vec3d& d, double& t_out) const;

 private:
  // Albedo of the room box's face `axis` (0 x, 1 y, 2 z; `positive`: the face at the far
  // end of that axis) at point q.
  cv::Vec3d roomAlbedo(const cv::Vec3d& q, int axis, bool positive) const;
  // The front wall at (x, z): the blackboard in its frame, else `wall`.
  cv::Vec3d frontWall(double x, double z, const cv::Vec3d& wall) const;

  // The chairs, monitors and bags of scene_ as boxes beside the desks (rows: each desk
  // block's front y and x extent).
  void addClutter(const std::vector<std::pair<double, std::pair<double, double>>>& rows);
  cv::Vec3d textureAt(const cv::Mat3b& image, double u, double v) const;

  SceneSection scene_;
  std::uint64_t seed_;
  cv::Mat3b wall_texture_, floor_texture_;  // empty: procedural
  cv::Vec3d size_;
  cv::Vec2d board_lo_, board_hi_;
  std::vector<Box> desks_;  // the desks, then the clutter
};

}  // namespace roomcast::scene
