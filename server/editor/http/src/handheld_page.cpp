#include "roomcast/http/handheld_page.hpp"

namespace roomcast::http {

// Defined by the files embed_file.cmake generates from handheld/ and build/web/.
namespace handheld {
std::string_view index_html();
std::string_view handheld_js();
std::string_view engine_worker_js();
std::string_view envelope_js();
#if defined(ROOMCAST_HTTP_WASM)
std::string_view roomcast_motion_js();
std::string_view roomcast_motion_wasm();
#endif
}  // namespace handheld

std::optional<HandheldFile> handheldFile(std::string_view name) {
  const char* js = "text/javascript; charset=utf-8";
  if (name == "index.html") return HandheldFile{handheld::index_html(), "text/html; charset=utf-8"};
  if (name == "handheld.js") return HandheldFile{handheld::handheld_js(), js};
  if (name == "engine_worker.js") return HandheldFile{handheld::engine_worker_js(), js};
  if (name == "envelope.js") return HandheldFile{handheld::envelope_js(), js};
#if defined(ROOMCAST_HTTP_WASM)
  if (name == "roomcast_motion.js") return HandheldFile{handheld::roomcast_motion_js(), js};
  // application/wasm: WebAssembly.instantiateStreaming refuses any other type.
  if (name == "roomcast_motion.wasm")
    return HandheldFile{handheld::roomcast_motion_wasm(), "application/wasm"};
#endif
  return std::nullopt;
}

bool handheldEngineBuilt() {
#if defined(ROOMCAST_HTTP_WASM)
  return true;
#else
  return false;
#endif
}

}  // namespace roomcast::http
