#pragma once
// The worker's side of the wire contract (proto/roomcast.proto), without sockets: checks of
// what the editor sends (a message that fails them is "malformed": the connection is
// dropped and the worker reconnects), the authentication MACs, and the JSON line of one
// report for --report-file. Pure functions, callable from any thread.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "roomcast/common/auth.hpp"
#include "roomcast/proto/roomcast.pb.h"
#include "roomcast/tracking/geometry_prior.hpp"
#include "roomcast/tracking/tracker.hpp"

namespace roomcast::worker {

// "" when the config can drive this worker's tracker, else the reason (another camera's
// config, NaN or out-of-range values, models the tracker would reject).
std::string checkWorkerConfig(const v1::WorkerConfig& config, const std::string& camera_id);
// "" for a usable hint for this camera; NaN/inf, a degenerate line, a bad covariance or a
// fraction outside (0, 1] are malformed.
std::string checkReinitHint(const v1::ReinitHint& hint);
std::string checkStreamControl(const v1::StreamControl& control);
// "" for a usable ModelSample: finite values, half axes >= 1 px, motion within 1000 px per
// frame, a view name of 1-32 characters.
std::string checkModelSample(const v1::ModelSample& sample);

// The answer to `sample` from frame `frame_seq` (BGR, full resolution) after `tracker`'s
// update of that frame: the ellipse moved on by its motion since the sample's seq, refused
// (ModelSampleResult.refused says why) when the frame is more than 3 frames after it or
// before it, when the moved ellipse is not wholly inside the frame, or the histogram cannot
// be made; otherwise its colour histogram in the tracker's layout and the tracker's motion
// evidence there (the editor judges it).
v1::ModelSampleResult takeModelSample(const v1::ModelSample& sample, const cv::Mat& bgr,
                                      std::uint64_t frame_seq, const tracking::Tracker& tracker);

// The tracker the config asks for; `error` when the models cannot be converted.
bool trackerSetupFromConfig(const v1::WorkerConfig& config, tracking::Tracker::Params& params,
                            std::vector<tracking::TargetModel>& models, std::string& error);

// What a WorkerConfig's calibration and head geometry mean for this camera's tracker (the
// geometry cue), for frames of `frame_size` from `source_uri`: Keep the current cue (no
// calibration in the config, or one that does not parse: checkWorkerConfig refuses those),
// Clear it (the calibration does not fit the frames: common's fitCalibrationToFrame rule), or
// Set `prior`. `warning` is the fit's message when it refitted or refused the calibration.
struct ConfigGeometry {
  enum class Action { Keep, Clear, Set };
  Action action = Action::Keep;
  std::optional<tracking::GeometryPrior> prior;  // with Set
  std::string warning;
};
ConfigGeometry geometryFromConfig(const v1::WorkerConfig& config, const std::string& camera_id,
                                  cv::Size frame_size, const std::string& source_uri);

// HMAC-SHA256 proofs of the authentication handshake (see the proto header); they live in
// roomcast/common/auth.hpp, shared with the editor and the handheld.
inline std::string workerAuthMac(const std::string& key, const std::string& role,
                                 const std::string& identity, const std::string& nonce,
                                 const std::string& counter_nonce) {
  return clientAuthMac(key, role, identity, nonce, counter_nonce);
}
using roomcast::editorAuthMac;
using roomcast::randomBytes;

// One --report-file line. `editor_time_us` is absent before the clock is synchronised.
std::string reportJson(const v1::TrackReport& report, std::int64_t local_capture_us,
                       std::optional<std::int64_t> editor_time_us, bool tracking_active);

const char* statusName(v1::TrackStatus status, bool tracking_active);

}  // namespace roomcast::worker
