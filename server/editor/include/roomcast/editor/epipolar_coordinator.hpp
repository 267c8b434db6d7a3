#pragma once
// The epipolar coordinator (Nummiaro et al. 2003, §4): helps a camera that is searching for
// or has lost the person, from what the other, calibrated cameras see at the same moment.
// - One other camera tracks: the epipolar line of its estimate in the lost camera's image
//   (ReinitHint KIND_LINE); the worker spreads a fraction of its samples around it.
// - Two or more track: their estimates are triangulated (N-view DLT) and the 3-D head
//   reprojected into the lost camera (KIND_POINT) with a covariance propagated from the
//   trackers' uncertainty, and the expected head size from the 3-D head radius.
// Hints are rate-limited per camera and carry the capture time of the observations they
// come from. Observations must be "of the same moment" (the caller pairs them, see
// CameraRegistry::momentAt).
//
// Pure computation. Lifecycle: construct with the room's cameras; call update() with each
// new moment. Not thread-safe: one owner (the editor's network thread).

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <roomcast/proto/roomcast.pb.h>

#include "roomcast/common/camera.hpp"

namespace roomcast::editor {

struct EpipolarParams {
  bool enabled = true;
  double hint_rate_hz = 10.0;  // per camera
  double line_sigma_px = 6.0;  // spread across a line; also a tracker's position sigma
  double hint_fraction = 0.3;  // fraction of the lost camera's samples placed on the hint
  // A camera that reports tracking, but this many line_sigma_px (and at least two of its
  // head radii) away from where the other, mutually consistent cameras put the head (three
  // or more tracking cameras), is hinted too: it most likely settled on a look-alike while the
  // person was hidden from it (the classroom's pillar and second person). 0 = only searching/lost
  // cameras.
  double disagreement_sigmas = 5.0;
  double disagreement_fraction = 0.7;  // ... with this fraction of its samples on the hint
};

// One camera's tracker estimate at one moment.
struct TrackObservation {
  std::string camera_id;
  std::int64_t capture_time_us = 0;
  roomcast::v1::TrackStatus status = roomcast::v1::TRACK_STATUS_UNSPECIFIED;
  double x_px = 0, y_px = 0;    // E[S] centre
  double hx_px = 0, hy_px = 0;  // E[S] half axes
};

class EpipolarCoordinator {
 public:
  EpipolarCoordinator(EpipolarParams params, std::vector<CameraModel> cameras);

  // Hints for every camera in `moment` that is searching or lost, or that tracks somewhere
  // else than the other cameras agree on (see disagreement_sigmas), from the tracking ones.
  // `now_us` drives the rate limit (editor time). Cameras of the room without an
  // observation in `moment` get no hint.
  std::vector<roomcast::v1::ReinitHint> update(std::int64_t now_us,
                                               const std::vector<TrackObservation>& moment);

  // The hint for `target` from the given tracking observations, ignoring the rate limit;
  // nullopt when it cannot be made (no tracker, the point is behind or outside the
  // target's image, the line misses the image, degenerate geometry).
  std::optional<roomcast::v1::ReinitHint> hintFor(
      const std::string& target, const std::vector<TrackObservation>& tracking) const;

  const CameraModel* camera(const std::string& id) const;
  // Replaces the calibration of `camera.id` (adds it when absent), e.g. moved to the frame
  // size its worker delivers (fitCalibrationToFrame); removeCamera takes a camera out of the
  // geometry (its calibration does not fit its frames): it is neither hinted nor a source.
  void setCamera(const CameraModel& camera);
  void removeCamera(const std::string& id);
  // With three or more tracking cameras in `moment`: the one that tracks somewhere else than
  // the others agree on (leave-one-out: the others' reprojection error and the 3-D head
  // radii they imply agree, and its estimate is further than disagreement_sigmas allow from
  // their head reprojected), if any.
  std::optional<std::string> outlier(const std::vector<TrackObservation>& moment) const;
  std::uint64_t hintsSent() const { return hints_sent_; }

 private:
  std::optional<roomcast::v1::ReinitHint> lineHint(const CameraModel& target,
                                                   const TrackObservation& from) const;
  std::optional<roomcast::v1::ReinitHint> pointHint(
      const CameraModel& target, const std::vector<TrackObservation>& from) const;

  EpipolarParams params_;
  std::vector<CameraModel> cameras_;
  std::map<std::string, std::int64_t> next_hint_us_;  // per camera, editor time
  std::uint64_t hints_sent_ = 0;
};

}  // namespace roomcast::editor
