// roomcast-eval params: what the tracker parameter table
// (common/include/roomcast/common/tracker_param_table.hpp) generates for people to read:
//   --markdown   docs/tracker-parameters.md (every key, default, range, unit, wire field)
//   --yaml       a commented tracker: section of the room file (config/classroom.yaml's),
//                with the values of --config's room file or the defaults
// unit/tracking/test_tracker_param_table checks that the committed files are what this prints.
#include <iostream>

#include "eval_registry.hpp"
#include "roomcast/common/room_config.hpp"
#include "roomcast/common/tracker_params.hpp"

namespace roomcast::eval {
namespace {

struct Options {
  bool markdown = false;
  bool yaml = false;
  std::string config;
};

int run(const Options& o) {
  if (o.markdown == o.yaml) {
    std::cerr << "roomcast-eval params: give one of --markdown or --yaml\n";
    return 2;
  }
  if (o.markdown) {
    std::cout << trackerParamsMarkdown();
    return 0;
  }
  const TrackerSection section =
      o.config.empty() ? TrackerSection{} : loadRoomConfig(o.config).tracker;
  std::cout << trackerSectionYaml(section);
  return 0;
}

Registrar registrar("params",
                    "the tracker parameter table as a markdown reference or a room-file section",
                    [](CLI::App& app) -> Runner {
                      auto o = std::make_shared<Options>();
                      app.add_flag("--markdown", o->markdown,
                                   "the reference table (docs/tracker-parameters.md)");
                      app.add_flag("--yaml", o->yaml, "a commented tracker: section");
                      app.add_option("--config", o->config,
                                     "room file whose tracker values --yaml writes (default: "
                                     "the defaults)")
                          ->check(CLI::ExistingFile);
                      return [o] { return run(*o); };
                    });

}  // namespace
}  // namespace roomcast::eval
