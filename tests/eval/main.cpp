// roomcast-eval: accuracy, speed and figure tools. `roomcast-eval <command> --help`.
#include <iostream>
#include <map>

#include "eval_registry.hpp"
#include "roomcast/common/log.hpp"
#include "roomcast/common/yaml_reader.hpp"

namespace roomcast::eval {
std::vector<Command>& commands() {
  static std::vector<Command> list;
  return list;
}
}  // namespace roomcast::eval

int main(int argc, char** argv) {
  CLI::App app{
      "roomcast-eval: measure roomcast's algorithms and system on synthetic and real data"};
  std::string log_level = "warn";
  app.add_option("--log-level", log_level, "trace, debug, info, warn, error, off")
      ->capture_default_str();
  app.require_subcommand(1);
  std::map<CLI::App*, roomcast::eval::Runner> runners;
  for (auto& cmd : roomcast::eval::commands()) {
    CLI::App* sub = app.add_subcommand(cmd.name, cmd.description);
    runners[sub] = cmd.setup(*sub);
  }
  CLI11_PARSE(app, argc, argv);
  roomcast::initLogging("roomcast-eval", log_level);
  for (auto& [sub, run] : runners) {
    if (sub->parsed()) {
      try {
        return run();
      } catch (const roomcast::ConfigError& e) {
        std::cerr << "roomcast-eval: " << e.what() << "\n";
        return 2;
      } catch (const std::exception& e) {
        std::cerr << "roomcast-eval " << sub->get_name() << ": " << e.what() << "\n";
        return 1;
      }
    }
  }
  return 2;
}
