#pragma once
// The phone page served under /handheld: its HTML, scripts and the motion engine's
// WebAssembly module (client/motion, built by emcc), embedded into the library at build time
// from handheld/ and build/web/ (nothing is loaded from disk). handheldFile("index.html")
// etc.; an unknown name, or the engine when the build had no emscripten, gives nullopt.
#include <optional>
#include <string>
#include <string_view>

namespace roomcast::http {

struct HandheldFile {
  std::string_view bytes;
  std::string content_type;
};

std::optional<HandheldFile> handheldFile(std::string_view name);
// True when the engine's WebAssembly was built into this editor (emscripten installed).
bool handheldEngineBuilt();

}  // namespace roomcast::http
