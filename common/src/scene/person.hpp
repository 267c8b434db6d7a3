#pragma once
// The people of the synthetic classroom: how each looks (PersonLook: albedos and height), where
// a person stands and looks at one moment (PersonPose and its head frame), the face painted on
// the head ellipsoid (headAlbedo, and the facial feature points the truth reports), and the body
// built from a pose as ray-cast primitives (addPerson). A new person is a new look and a new
// pose source (see Motion). Pure computation: the looks are constants, the functions keep no
// state and may run on any thread.

#include <vector>

#include <opencv2/core.hpp>

#include "scene/primitive.hpp"

namespace roomcast::scene {

// Albedos in BGR, 0..255.
struct PersonLook {
  cv::Vec3d skin, hair, shirt, trousers, shoes, lips, iris;
  double height_m;  // head centre height when standing
};

inline const PersonLook kLecturer{{118, 150, 208}, {28, 40, 62},  {165, 88, 38}, {60, 52, 48},
                                  {25, 25, 28},    {70, 70, 160}, {40, 55, 75},  1.63};
inline const PersonLook kDistractor{{108, 140, 196}, {34, 55, 84},  {150, 98, 52}, {72, 62, 55},
                                    {30, 28, 30},    {78, 80, 150}, {45, 60, 70},  1.57};

// The hard room's distractor (scene.distractor_look: lecturer): dressed like the lecturer, a
// shirt of the same colour family, hair and trousers as dark; 9 cm taller.
inline const PersonLook kLecturerLike{{112, 146, 200}, {30, 44, 66},  {158, 94, 44}, {64, 55, 50},
                                      {27, 26, 29},    {72, 74, 156}, {42, 56, 72},  1.72};

// The person index (Primitive::person) of each look: 0 the lecturer, 1 the distractor, 2 the
// distractor dressed like the lecturer.
constexpr int kLecturerIndex = 0, kDistractorIndex = 1, kLecturerLikeIndex = 2;

// The look of person `person` (Primitive::person).
inline const PersonLook& personLook(int person) {
  return person == kLecturerIndex     ? kLecturer
         : person == kDistractorIndex ? kDistractor
                                      : kLecturerLike;
}

// The albedo a primitive of `material` shows (the head's skin before its face texture).
cv::Vec3d materialAlbedo(const PersonLook& look, Material material);

inline const cv::Vec3d kHeadSemiAxes{0.078, 0.098, 0.115};  // right, forward, up (m)

// Where a person stands and looks at one moment.
struct PersonPose {
  cv::Vec3d head_centre;
  cv::Vec3d facing, right, up;  // head frame (unit vectors)
  double yaw = 0, pitch = 0;    // radians
  double body_yaw = 0;          // radians
  double walk_phase = 0;        // radians, advances with the distance walked
  double walk_amount = 0;       // 0 standing .. 1 walking
};

// Sets the head frame (facing, right, up) of p from its yaw and pitch.
void setHeadFrame(PersonPose& p);

// The facial feature points of the head in pose p (room frame): the person's left eye (outer,
// inner corner), right eye (inner, outer corner), mouth left, right corner.
std::vector<cv::Vec3d> facePoints(const PersonPose& p);

// Albedo of the head surface at (azimuth, elevation) on the unit head sphere (radians; azimuth
// positive towards the person's right): hair, skin, eyebrows, eyes, nose, mouth.
cv::Vec3d headAlbedo(const PersonLook& look, double az, double el);

// Appends the primitives of a person in pose p: the head first (the truth relies on it), then
// neck, torso, shoulders, hips, arms, hands, legs and shoes.
void addPerson(std::vector<Primitive>& out, const PersonPose& p, const PersonLook& look,
               int person);

}  // namespace roomcast::scene
