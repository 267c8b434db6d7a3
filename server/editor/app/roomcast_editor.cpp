// roomcast-editor: the virtual editor. Serves the room's workers and handhelds on
// editor.listen and the dashboard, streams and API on editor.http; runs until SIGINT/SIGTERM.
// Pairing is closed until --pair-window, SIGUSR1 or the dashboard opens a window.
#include <iostream>
#include <string>

#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>

#include "roomcast/common/log.hpp"
#include "roomcast/common/room_config.hpp"
#include "roomcast/common/yaml_reader.hpp"
#include "roomcast/editor/paired_devices.hpp"
#include "roomcast/editor_app/editor_app.hpp"

int main(int argc, char** argv) {
  CLI::App app{
      "The roomcast editor: collects every camera worker's tracking, picks the best view, "
      "helps lost cameras through epipolar geometry, serves the edited programme (MJPEG), "
      "the dashboard and the API, and moves the pointer for handhelds"};
  std::string config_path, models_file, injector, log_level = "info", secret_file, devices_file,
                                                  revoke;
  bool list_paired = false, pair_window = false;
  app.add_option("--config", config_path, "room file (YAML)")->required()->check(CLI::ExistingFile);
  app.add_option("--models", models_file,
                 "target-model file (roomcast-enroll); default: tracker.models, or for a synthetic "
                 "room enrolment from the scene's ground truth")
      ->check(CLI::ExistingFile);
  app.add_option("--injector", injector,
                 "pointer injector: auto, uinput, xtest, none (default: mouse.injector)")
      ->check(CLI::IsMember({"auto", "uinput", "xtest", "none"}));
  app.add_option("--secret-file", secret_file,
                 "room secret every worker proves (overrides editor.secret_file)");
  app.add_option("--devices-file", devices_file,
                 "paired handhelds (overrides editor.devices_file)");
  app.add_option("--revoke", revoke,
                 "remove the paired handheld ID and exit (a running editor closes its session)");
  app.add_flag("--list-paired", list_paired, "print the paired handhelds and exit");
  app.add_flag("--pair-window", pair_window,
               "open a pairing window at start (editor.pairing_code_s) and print its code on "
               "standard output: 'pairing code CODE valid S s: ...' (SIGUSR1 and the "
               "dashboard open one later; each window pairs one handheld)");
  app.add_option("--log-level", log_level, "trace, debug, info, warn, error, off");
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::cerr << "roomcast-editor: " << e.what() << " (see --help)\n";
    return 2;
  }
  roomcast::initLogging("roomcast-editor", log_level);

  roomcast::RoomConfig room;
  try {
    room = roomcast::loadRoomConfig(config_path);
  } catch (const roomcast::ConfigError& e) {
    std::cerr << "roomcast-editor: " << e.what() << "\n";
    return 2;
  }
  if (!revoke.empty() || list_paired) {
    const std::string path = !devices_file.empty() ? devices_file
                             : !room.editor.devices_file.empty()
                                 ? room.editor.devices_file
                                 : roomcast::editor::PairedDevices::defaultPath();
    roomcast::editor::PairedDevices devices(path);
    if (auto err = devices.load(); !err.empty()) {
      std::cerr << "roomcast-editor: " << err << "\n";
      return 2;
    }
    if (list_paired) {
      for (const auto& d : devices.list())
        std::cout << d.id << "\t" << d.name << "\tpaired " << d.paired_unix_s << "\n";
      if (devices.list().empty()) std::cout << "no paired handhelds in " << path << "\n";
      return 0;
    }
    try {
      if (!devices.revoke(revoke)) {
        std::cerr << "roomcast-editor: handheld '" << revoke << "' is not paired (" << path
                  << "; see --list-paired)\n";
        return 1;
      }
    } catch (const std::exception& e) {
      std::cerr << "roomcast-editor: " << e.what() << "\n";
      return 1;
    }
    spdlog::info("Revoked handheld {} in {}; a running editor closes its session within a second",
                 revoke, path);
    return 0;
  }
  try {
    roomcast::editor_app::EditorApp::Options options;
    options.secret_file = secret_file;
    options.devices_file = devices_file;
    options.models_file = models_file;
    options.injector = injector;
    options.handle_signals = true;
    options.print_pairing_code = true;
    roomcast::editor_app::EditorApp editor(room, options);
    if (auto err = editor.start(); !err.empty()) {
      std::cerr << "roomcast-editor: " << err << "\n";
      return 1;
    }
    if (pair_window) editor.openPairingWindow("--pair-window");
    editor.wait();
    editor.stop();
  } catch (const std::exception& e) {
    // A calibration or model file named in the room file that cannot be read.
    std::cerr << "roomcast-editor: " << e.what() << "\n";
    return 2;
  }
  return 0;
}
