#pragma once
// roomcast-eval headpose's helpers (eval_headpose_support.cpp).
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "roomcast/common/synthetic_scene.hpp"
#include "roomcast/headpose/acquisition.hpp"
#include "roomcast/headpose/head_tracker.hpp"

namespace roomcast::eval {

// --set name=value for the numeric headpose TrackerParams (and the facial model's
// colour-centre offset) the eval is used to tune. Throws std::runtime_error for an unknown
// name or a bad value.
void applyHeadPoseSet(headpose::TrackerParams& p, headpose::AcquisitionParams& a,
                      const std::string& kv);

// One PNG per frame in `dir` (--dump): for each camera of the pair, the head crop enlarged,
// with the ground truth's features (green), the tracker's fitted model (red: reliable, blue:
// not), and that camera's feature templates below it. `r` may be null (no pose this frame).
void dumpHeadPoseFrame(const std::string& dir, long frame, const std::vector<cv::Mat>& images,
                       const std::vector<int>& idx, const SceneTruth& t,
                       const headpose::HeadPoseTracker& tracker, const headpose::HeadPoseResult* r);

}  // namespace roomcast::eval
