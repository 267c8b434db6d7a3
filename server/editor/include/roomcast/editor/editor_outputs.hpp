#pragma once
// EditorOutputs: what leaves the editor core, as callbacks the program wires (EditorApp: the
// FrameHub streams, the evals' observers). They are called on the core's thread with its
// mutex held: they must be quick and must not call back into the core. Any may be empty.

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <roomcast/proto/roomcast.pb.h>

#include "roomcast/editor/camera_registry.hpp"
#include "roomcast/editor/director.hpp"
#include "roomcast/editor/programme.hpp"

namespace roomcast::editor {

struct EditorOutputs {
  // A programme frame left the editor (JPEG shared, never modified). Returns the editor time
  // (wall microseconds) at which it left, for the programme's latency figures (the core reads
  // no clock); without it the frame counts as gone when its message arrived. The exception to
  // the rule above: with output.reframe it is called on the programme's reframe thread,
  // without the core's mutex (one thread at a time, frames in order; Programme).
  std::function<std::int64_t(const ProgrammeFrame&)> programme;
  // A camera's full frame / thumbnail, for its viewers and the dashboard.
  std::function<void(const std::string& camera, const JpegFrame&)> camera_full;
  std::function<void(const std::string& camera, const JpegFrame&)> camera_thumbnail;
  // Viewers of a camera's full-resolution stream (0 when empty).
  std::function<int(const std::string& camera)> viewers;
  // A cut was made (also logged and kept in the cut list).
  std::function<void(const Cut&)> cut;
  // The model learner learnt a view of `camera`: its whole model set now (the app saves it to
  // the camera's learnt-model file beside tracker.models).
  std::function<void(const std::string& camera, const std::vector<roomcast::v1::TargetModel>&)>
      learnt_models;
  // Today's lecturer was enrolled from the dashboard (click-to-enrol): the room's new models
  // (the app writes them to tracker.models and removes the cameras' learnt-model files).
  std::function<void(const std::vector<roomcast::v1::TargetModel>&)> enrolled;
  // A report was accepted (its camera_id filled in). For evaluation tools.
  std::function<void(const roomcast::v1::TrackReport&)> report;
};

}  // namespace roomcast::editor
