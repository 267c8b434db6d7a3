#pragma once
// The best-view director: decides which camera is on air from what the workers report.
// The seed's rule (Nummiaro et al. 2003, §5): on air is the camera whose mean state E[S]
// has the highest Bhattacharyya coefficient against the *front* model, among cameras that
// track the person. The seed's own future work, done here: a challenger must beat the
// on-air camera for `switch_hold_s` (hysteresis): tracking throughout, ahead of it at every
// update of that span and by `switch_margin` on average over it (per frame the front rho of
// a frontal and a 45-degree view differ by only a few hundredths, about as much as the
// frame-to-frame noise, so a margin required at every single frame would keep resetting the
// hold). No shot is shorter than `min_shot_s`, the on-air camera
// may lose the target for `lost_grace_s` before it stops counting as tracking, and a configured
// wide camera is on air when nobody tracks. Every cut is kept with its reason. With a head pose
// (server/headpose) and `face_angle_weight` > 0, a tracking camera scores rho + weight * cos(face
// angle), so the camera the face looks at wins (setFaceAngles); without one, rho alone. A degraded
// camera (online, but its reports and frames come late, lossy or slow) counts as not tracking while
// a camera that is not degraded tracks: its frames would reach the programme late or not at
// all, so it neither challenges a healthy camera nor stays on air against one (it loses the
// shot as a camera that lost the target does, after lost_grace_s and the hold); among
// degraded cameras only, rho alone decides. A camera degraded within degraded_hold_s
// counts as degraded (the registry's state flips while a delay hovers about its limit). A
// camera the epipolar coordinator's consensus marks unconfirmed (it tracks where no head of
// the room is) counts as not tracking while another camera tracks that is not unconfirmed.
//
// Pure computation on a timeline given by the caller (editor-time microseconds, usually
// the newest capture time), so scripted report sequences test it exactly. Lifecycle:
// construct with the camera ids, call update() whenever observations change. Not
// thread-safe: one owner (the editor's network thread).

#include <cstdint>
#include <deque>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace roomcast::editor {

struct DirectorParams {
  double min_shot_s = 2.0;
  double switch_margin = 0.03;
  double switch_hold_s = 0.4;
  double lost_grace_s = 0.5;
  std::string wide_camera;         // empty: the first camera
  double face_angle_weight = 0.0;  // weight of cos(face angle) in the score; 0 = rho only
  double degraded_hold_s = 10.0;   // a camera degraded this recently still counts as degraded
};

// What the director knows of one camera at one moment.
struct CameraView {
  std::string camera_id;
  bool online = false;       // connected and delivering reports
  bool tracking = false;     // its tracker reports TRACKING
  double rho_front = 0;      // rho of E[S] against the front model, [0, 1]
  bool degraded = false;     // online, but its reports come late, lossy or slow (CameraRegistry)
  bool unconfirmed = false;  // it tracks where the cameras' consensus puts no head
};

struct Cut {
  std::int64_t time_us = 0;
  std::string from;  // empty for the first shot
  std::string to;
  std::string reason;  // the director's why, or "operator" for the operator's cuts
  std::string detail;  // an operator cut's what and who ("pin cam3 by 10.0.0.7:50122 (token)")
  double rho_from = 0;
  double rho_to = 0;
};

class Director {
 public:
  Director(DirectorParams params, std::vector<std::string> camera_ids);

  // Feeds the state of the cameras at `now_us` (cameras missing from `views` count as
  // offline). Returns the cut made at this moment, if any.
  std::optional<Cut> update(std::int64_t now_us, const std::vector<CameraView>& views);

  // Angle (deg) between the face's forward direction and each camera, from the newest
  // reliable head pose; used by the following update() calls. Empty: no pose (rho only).
  void setFaceAngles(std::map<std::string, double> angle_deg) {
    face_angle_deg_ = std::move(angle_deg);
  }

  const std::string& onAir() const { return on_air_; }
  std::int64_t shotStartUs() const { return shot_start_us_; }
  // The programme cut to this director's camera at `now_us` (the operator gave it back): its
  // shot starts there, so min_shot_s holds for the programme; the hysteresis state is kept.
  void restartShot(std::int64_t now_us) { shot_start_us_ = now_us; }
  const std::vector<Cut>& cuts() const { return cuts_; }
  const DirectorParams& params() const { return params_; }
  const std::string& wideCamera() const { return wide_; }
  // Shortest completed shot so far in seconds (the running shot excluded); -1 when none.
  double shortestShotS() const;

 private:
  struct Track {
    bool online = false;
    bool tracking = false;  // tracks, and is not degraded while a healthy camera tracks
    bool degraded = false;  // degraded now or within degraded_hold_s
    std::optional<std::int64_t> last_degraded_us;
    double rho = 0;
    double score = 0;  // rho, plus the frontal term when a head pose is known
    std::optional<std::int64_t> last_tracking_us;
    std::optional<std::int64_t> beating_since_us;   // continuously beating the on-air camera
    std::optional<std::int64_t> tracking_since_us;  // tracking without a break since
    struct Sample {
      std::int64_t time_us;
      double score;
      bool tracking;
    };
    std::deque<Sample> recent;  // the updates of the last switch_hold_s
  };
  // Whether `id` has beaten the on-air camera over the last switch_hold_s (see above); its
  // mean score and the on-air camera's over that span in `mean`, `on_mean`.
  bool ledForHold(const std::string& id, std::int64_t now_us, double& mean, double& on_mean) const;
  bool onAirUsable(std::int64_t now_us) const;
  Cut makeCut(std::int64_t now_us, const std::string& to, std::string reason);

  DirectorParams params_;
  std::vector<std::string> ids_;
  std::string wide_;
  std::map<std::string, Track> tracks_;
  std::string on_air_;
  std::int64_t shot_start_us_ = 0;
  std::optional<std::int64_t> nobody_since_us_;  // no camera tracking since
  std::vector<Cut> cuts_;
  std::map<std::string, double> face_angle_deg_;
};

}  // namespace roomcast::editor
