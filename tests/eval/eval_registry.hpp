#pragma once
// roomcast-eval subcommands register themselves: each eval_<name>.cpp defines a static
// roomcast::eval::Registrar whose setup adds options to its CLI11 subcommand and returns
// the function that runs it (its return value is the exit code).
#include <functional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

namespace roomcast::eval {

using Runner = std::function<int()>;
using Setup = std::function<Runner(CLI::App&)>;

struct Command {
  std::string name;
  std::string description;
  Setup setup;
};

std::vector<Command>& commands();

struct Registrar {
  Registrar(std::string name, std::string description, Setup setup) {
    commands().push_back({std::move(name), std::move(description), std::move(setup)});
  }
};

}  // namespace roomcast::eval
