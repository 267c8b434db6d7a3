#pragma once
// The motion of the synthetic classroom's people (Motion): the lecturer walks a looped path of
// key points (eased between them, stretched to the room's width), holds their gaze on one
// camera or the board at a time and turns smoothly between holds, with small natural head
// movements; the body turns part of the way towards where they walk. The distractor sways in
// place by the board, or walks across the room (LecturerPath, DistractorPath). Time is path time
// tau in [0, kPathPeriod) (the scene maps frames onto it). Pure computation: a Motion is immutable
// after construction, so its poses may be asked for from several threads at once.

#include <utility>
#include <vector>

#include <opencv2/core.hpp>

#include "scene/person.hpp"

namespace roomcast::scene {

// The path is authored for a 20 s loop in the default 8 x 6 m room and stretched to the
// configured duration and room width.
constexpr double kPathPeriod = 20.0;

// The lecturer's place on the path at one moment.
struct PathPoint {
  double x, y;
  double distance;  // walked since the loop started (m)
  double speed;     // m/s in path time
  double heading;   // radians
};

// The lecturer's paths: kBoard walks along the board; kCorners also walks into the front
// corners of the room, out of the views of the cameras on the far side, and back.
enum class LecturerPath { kBoard, kCorners };
// The distractor's: kSway sways in place by the board; kCrossing walks across the room and
// back between the lecturer and the cameras on the side walls and at the back.
enum class DistractorPath { kSway, kCrossing };

// Where the path is at path time tau (any value: the path loops); x_scale stretches it to
// the room's width (room width / 8 m).
PathPoint pathAt(double tau, double x_scale, LecturerPath path = LecturerPath::kBoard);

class Motion {
 public:
  // x_scale: room width / 8 m; camera_centres: the gaze targets, in the room config's camera
  // order; distractor_phase: radians, offsets the distractor's sway or crossing.
  Motion(double x_scale, std::vector<cv::Vec3d> camera_centres, double distractor_phase,
         LecturerPath lecturer_path = LecturerPath::kBoard,
         DistractorPath distractor_path = DistractorPath::kSway);

  PersonPose lecturer(double tau) const;
  PersonPose distractor(double tau) const;

 private:
  // Yaw and pitch (radians) that look from `head` at hold target `target`.
  std::pair<double, double> lookAt(const cv::Vec3d& head, int target) const;
  cv::Vec3d lecturerHead(double tau) const;

  double x_scale_;
  std::vector<cv::Vec3d> centres_;
  double distractor_phase_;
  LecturerPath lecturer_path_;
  DistractorPath distractor_path_;
};

}  // namespace roomcast::scene
