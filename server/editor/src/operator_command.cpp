#include "roomcast/editor/operator_command.hpp"

#include <nlohmann/json.hpp>

namespace roomcast::editor {

const char* toString(OperatorMode mode) {
  switch (mode) {
    case OperatorMode::Automatic:
      return "auto";
    case OperatorMode::Pinned:
      return "pin";
    case OperatorMode::Wide:
      return "wide";
  }
  return "auto";
}

std::optional<OperatorCommand> parseOperatorCommand(std::string_view body, std::string& error) {
  const nlohmann::json j = nlohmann::json::parse(body, nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded()) {
    error =
        "the body is not JSON: send {\"mode\": \"pin\", \"camera\": \"ID\"}, "
        "{\"mode\": \"wide\"} or {\"mode\": \"auto\"}";
    return std::nullopt;
  }
  if (!j.is_object()) {
    error = "the body must be a JSON object with \"mode\"";
    return std::nullopt;
  }
  for (const auto& [key, value] : j.items())
    if (key != "mode" && key != "camera") {
      error = "unknown key '" + key + "' (only \"mode\" and \"camera\")";
      return std::nullopt;
    }
  const auto mode = j.find("mode");
  if (mode == j.end() || !mode->is_string()) {
    error = "\"mode\" is missing or not a string: \"pin\", \"wide\" or \"auto\"";
    return std::nullopt;
  }
  OperatorCommand cmd;
  const auto& m = mode->get_ref<const std::string&>();
  if (m == "pin")
    cmd.mode = OperatorMode::Pinned;
  else if (m == "wide")
    cmd.mode = OperatorMode::Wide;
  else if (m == "auto")
    cmd.mode = OperatorMode::Automatic;
  else {
    error = "unknown mode '" + m + "': \"pin\", \"wide\" or \"auto\"";
    return std::nullopt;
  }
  const auto camera = j.find("camera");
  if (cmd.mode == OperatorMode::Pinned) {
    if (camera == j.end() || !camera->is_string() ||
        camera->get_ref<const std::string&>().empty()) {
      error = "mode \"pin\" needs \"camera\": the id of a camera of the room";
      return std::nullopt;
    }
    cmd.camera = camera->get<std::string>();
  } else if (camera != j.end()) {
    error = std::string("\"camera\" goes with mode \"pin\" only, not \"") + m + "\"";
    return std::nullopt;
  }
  return cmd;
}

}  // namespace roomcast::editor
