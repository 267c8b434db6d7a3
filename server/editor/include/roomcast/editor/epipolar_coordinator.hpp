#pragma once
// The epipolar coordinator (Nummiaro et al. 2003, §4): helps a camera that is searching for
// or has lost the person, from what the other, calibrated cameras see at the same moment.
// - One other camera tracks: the epipolar line of its estimate in the lost camera's image
//   (ReinitHint KIND_LINE); the worker spreads a fraction of its samples around it.
// - Two or more track: their estimates are triangulated (N-view DLT) and the 3-D head
//   reprojected into the lost camera (KIND_POINT) with a covariance propagated from the
//   trackers' uncertainty, and the expected head size from the 3-D head radius.
// - The consensus, robust when most cameras are wrong: every tracking camera offers its
//   estimate and its top hypotheses; every pair of candidates from two cameras is
//   triangulated, and the 3-D point must be a head (in front of both, at a head height of
//   the room, over its floor area, of a head's size at its depth in every view that
//   supports it). The other cameras' candidates that reproject within tolerance join it
//   (RANSAC over cameras and hypotheses, exhaustive: a room has few cameras). The set with
//   the most weight wins (each camera counts by its candidate's appearance against the
//   enrolled models, rho; continuing the 3-D HeadTrack counts extra), so one camera that
//   agrees with the track beats three wrong ones that do not agree with each other. Its
//   point feeds the HeadTrack; with one camera left, the point of its ray closest to the
//   track's prediction does. A tracking camera whose estimate is not where the consensus
//   puts the head is `unconfirmed`: it is hinted at the head's projection (most of its
//   samples) and the director keeps it off air while a confirmed camera tracks.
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
#include "roomcast/editor/head_track.hpp"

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
  // The consensus. The world frame of the calibrations has z up and the floor at z = 0.
  cv::Vec2d head_height_m{0.8, 2.2};   // the head centre's height range
  cv::Vec2d head_radius_m{0.05, 0.2};  // head radius a candidate may imply at its depth
  double max_radius_ratio = 1.6;       // the radii of one head seen by two cameras differ less
  double calibration_error_px = 10;    // allowed beyond the tracker's own error (real rooms: 10-40)
  // The floor area the head may be over, x_min, y_min, x_max, y_max (m); an empty area
  // (min > max): anywhere.
  cv::Vec4d floor_area_m{0, 0, -1, -1};
  // A set that continues the 3-D track counts up to this much more: all of it on the track's
  // prediction, nothing at track_gate_m (plus 3 sigma of the prediction) from it.
  double continuity_weight = 1.5;
  double track_gate_m = 0.3;
  double reacquire_after_s = 0.5;  // a set elsewhere replaces a track unsupported this long
  HeadTrackParams track;
};

// Whether a tracking camera's estimate is where the consensus puts the head.
enum class Agreement { Unknown, Confirmed, Unconfirmed };
const char* toString(Agreement a);  // "unknown", "confirmed", "unconfirmed"

// What the consensus found at one moment.
struct Consensus {
  // A head was placed: by two agreeing cameras, one and the track, or, while the track lives
  // and no camera of the moment supports it, the track's prediction (agreeing empty). Cameras
  // missing from the moment keep their previous verdict (judged_us).
  bool valid = false;
  std::int64_t time_us = 0;           // capture time of the moment
  cv::Vec3d head_m{0, 0, 0};          // the head it placed (the track's estimate after the update)
  std::vector<std::string> agreeing;  // cameras whose candidate supports it
  std::map<std::string, Agreement> cameras;       // every camera of the moment
  std::map<std::string, double> residual_px;      // tracking cameras: E[S] to the head's projection
  std::map<std::string, std::int64_t> judged_us;  // capture time of each camera's verdict
  double score = 0;                               // the winning set's weight
  bool continues_track = false;                   // its point continued the 3-D track
  // Heads that other sets of two or more cameras agree on, more than 0.35 m from the winning
  // set's (the other person; the model learner's occluders).
  std::vector<cv::Vec3d> other_heads_m;
};

// Where the consensus puts the head in one camera's image.
struct HeadInImage {
  double x_px = 0, y_px = 0, hx_px = 0, hy_px = 0;
  double vx_px = 0, vy_px = 0;  // its image motion per `frame_s` (the 3-D track's velocity)
};

// One camera's tracker estimate at one moment.
struct TrackObservation {
  std::string camera_id;
  std::int64_t capture_time_us = 0;
  roomcast::v1::TrackStatus status = roomcast::v1::TRACK_STATUS_UNSPECIFIED;
  double x_px = 0, y_px = 0;    // E[S] centre
  double hx_px = 0, hy_px = 0;  // E[S] half axes
  double rho = 0;               // E[S] against the best model (smoothed), [0, 1]
  // The tracker's other clusters (TrackReport.hypotheses, heaviest first): candidates for
  // the consensus when E[S] is on something else.
  struct Candidate {
    double x_px = 0, y_px = 0, hx_px = 0, hy_px = 0;
    double weight = 0;  // [0, 1]
    double rho = 0;
  };
  std::vector<Candidate> hypotheses;
  double person_evidence = -1;  // [0, 1] from the worker's person cues; -1 unknown
};

class EpipolarCoordinator {
 public:
  EpipolarCoordinator(EpipolarParams params, std::vector<CameraModel> cameras);

  // Runs the consensus on `moment` (see consensus()), then hints every camera in it that is
  // searching or lost, or unconfirmed (with disagreement_sigmas > 0): at the consensus's
  // head, or without one from the tracking cameras (the epipolar line of one, the point of two).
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
  // The consensus of the newest update() (valid = false before any).
  const Consensus& consensus() const { return consensus_; }
  // `camera`'s agreement in the newest consensus, Unknown when that is older than max_age_us
  // at `now_us` or has no head.
  Agreement agreement(const std::string& camera, std::int64_t now_us,
                      std::int64_t max_age_us = 1'000'000) const;
  const HeadTrack& track() const { return track_; }
  // The newest consensus's head projected into `camera` (its size as the agreeing cameras see
  // it at that depth, else the middle of head_radius_m), moving by the track's velocity over
  // `frame_s`; nullopt without a valid consensus, a calibration, or with the head behind the
  // camera. Also the projection of any world point (`point_m`).
  std::optional<HeadInImage> headIn(const std::string& camera, double frame_s) const;
  std::optional<cv::Point2d> project(const std::string& camera, const cv::Vec3d& point_m) const;
  std::uint64_t hintsSent() const { return hints_sent_; }
  std::uint64_t consensusRounds() const { return rounds_; }

 private:
  std::optional<roomcast::v1::ReinitHint> lineHint(const CameraModel& target,
                                                   const TrackObservation& from) const;
  std::optional<roomcast::v1::ReinitHint> pointHint(
      const CameraModel& target, const std::vector<TrackObservation>& from) const;

  Consensus findConsensus(const std::vector<TrackObservation>& moment);
  // The hint for `target` at the consensus's head (from the agreeing cameras' candidates,
  // or the track's projection when one camera placed it).
  std::optional<roomcast::v1::ReinitHint> consensusHint(const CameraModel& target) const;
  std::optional<HeadInImage> headAt(const CameraModel& target, double frame_s) const;
  // Pixel tolerance for a candidate of head radius r_px in `cam` (see the params).
  double tolerancePx(double r_px) const;

  EpipolarParams params_;
  std::vector<CameraModel> cameras_;
  cv::Vec4d floor_{0, 0, -1, -1};  // the floor area in use
  HeadTrack track_;
  Consensus consensus_;
  // The agreeing candidates of the newest consensus (for its hints).
  std::vector<TrackObservation> agreeing_obs_;
  std::uint64_t rounds_ = 0;
  std::map<std::string, std::int64_t> next_hint_us_;  // per camera, editor time
  std::uint64_t hints_sent_ = 0;
};

}  // namespace roomcast::editor
