#pragma once
// One logger per program: one line per event, "time level [program] what happened".
#include <string>

#include <spdlog/spdlog.h>

namespace roomcast {

// Sets up the default spdlog logger on stderr. level: "trace".."off" (default "info").
void initLogging(const std::string& program, const std::string& level = "info");

}  // namespace roomcast
