#pragma once
// The room file's tracker section as the wire carries it (WorkerConfig.tracker). The one
// conversion both sides use: the editor hands it to every worker, and the tracking library
// turns a room file into Tracker::Params through it (tracking::paramsFromSection), so a
// worker run from the room file alone gets the same (float) values as one the editor
// configures, and a new tracker key travels once it is set here.
#include "roomcast/common/room_config.hpp"
#include "roomcast/proto/roomcast.pb.h"

namespace roomcast {

// Every key of the section, optional fields included (a field left out would arrive as 0,
// which the worker takes literally: no appearance floor, no search samples, no surround).
v1::TrackerParams trackerParams(const TrackerSection& section);

}  // namespace roomcast
