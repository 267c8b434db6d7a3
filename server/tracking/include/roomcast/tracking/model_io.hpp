#pragma once
// The target-model file (OpenCV FileStorage YAML) and conversions between the tracker's
// types and the room file / wire contract: TrackerSection <-> Tracker::Params,
// Tracker::Params <-> roomcast::v1::TrackerParams, TargetModel <-> roomcast::v1::TargetModel,
// TrackResult -> the tracker fields of roomcast::v1::TrackReport. Text in, text out: no
// files here (model_file.hpp reads and writes them).
//
// File format (a FileStorage YAML, so OpenCV's tools can read it):
//   %YAML:1.0
//   ---
//   format: roomcast-target-models
//   version: 1
//   models:
//      - { view: front, color_space: bgr, bins: [ 8, 8, 8 ], hx_px: 22., hy_px: 28.,
//          histogram: !!opencv-matrix { rows: 1, cols: 512, dt: f, data: [ ... ] },
//          grey_template: !!opencv-matrix { rows: 1, cols: 144, dt: f, data: [ ... ] } }
//   grey_template (the enrolled box's grey template, see target_model.hpp) is optional.

#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "roomcast/common/room_config.hpp"
#include "roomcast/proto/roomcast.pb.h"
#include "roomcast/tracking/target_model.hpp"
#include "roomcast/tracking/tracker.hpp"

namespace roomcast::tracking {

// A model file that cannot be read; the message names the origin and the problem.
class ModelFileError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

std::string modelsToYaml(const std::vector<TargetModel>& models);
// Throws ModelFileError ("<origin>: models[1]: histogram has 256 values, 8x8x8 bgr needs 512").
std::vector<TargetModel> modelsFromYaml(const std::string& text, const std::string& origin);

// Tracker::Params and the room file's section, through the parameter table
// (common/tracker_param_table.hpp): the same values (the layout's bin count is bins_c0's, as
// the room file and the wire carry one for all channels).
TrackerSection toSection(const Tracker::Params& params);
Tracker::Params toParams(const TrackerSection& section);
// What a worker configured by an editor from this section gets: through the wire's form, so
// real numbers carried as float are rounded as they would be.
Tracker::Params paramsFromSection(const TrackerSection& section);
Tracker::Params paramsFromProto(const v1::TrackerParams& proto);
v1::TrackerParams toProto(const Tracker::Params& params);
// "" when every parameter is in the table's range (and the layout valid), else the first
// that is not: "num_particles: value 0 out of range [10, 100000]". Tracker::validate's check.
std::string checkParams(const Tracker::Params& params);
// One NAME=VALUE override (roomcast-eval track --param), parsed and checked as the room
// file's key; false with the reason (naming the key) for an unknown key or a bad value.
bool setParam(Tracker::Params& params, std::string_view assignment, std::string& error);

v1::TargetModel toProto(const TargetModel& model);
// False (with a reason in `error`) for an unknown colour space or a histogram of the wrong
// size; the layout check against a tracker is Tracker::validate's.
bool fromProto(const v1::TargetModel& proto, TargetModel& out, std::string* error = nullptr);

v1::TrackStatus toProto(TrackStatus status);
// Fills status, estimate, hypotheses, scores, best_view, appearance_threshold,
// found_fraction, processing_ms and hint_applied; the caller sets ids, seq and times.
void fillReport(const TrackResult& result, v1::TrackReport& report);

}  // namespace roomcast::tracking
