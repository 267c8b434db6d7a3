#pragma once
// What the operator asks of the programme (POST /api/operator, the dashboard's buttons):
// pin one camera on air, show the wide shot, or give the programme back to the automatic
// director. parseOperatorCommand() turns the request's JSON body into a command or a clear
// error; the Direction applies it (direction.hpp). Pure functions, no state.
//
// Body: {"mode": "pin", "camera": "cam2"} | {"mode": "wide"} | {"mode": "auto"}.

#include <optional>
#include <string>
#include <string_view>

namespace roomcast::editor {

enum class OperatorMode {
  Automatic,  // the director decides (the editor starts in it)
  Pinned,     // one camera stays on air whatever the director prefers
  Wide,       // the wide camera (director.wide_camera) stays on air
};

// "auto", "pin", "wide": the names of the request and of /api/state.
const char* toString(OperatorMode mode);

struct OperatorCommand {
  OperatorMode mode = OperatorMode::Automatic;
  std::string camera;  // with Pinned only
};

// The command in `body`, or nullopt with `error` saying what is wrong (not JSON, not an
// object, no or an unknown mode, a camera missing for "pin" or given with another mode, an
// unknown key). Whether the camera exists is the Direction's business.
std::optional<OperatorCommand> parseOperatorCommand(std::string_view body, std::string& error);

}  // namespace roomcast::editor
