#include <spdlog/spdlog.h>

#include <cstring>

#include "roomcast/input/pointer_injector.hpp"
#include "roomcast/input/uinput_injector.hpp"
#ifdef ROOMCAST_HAVE_XTEST
#include "roomcast/input/xtest_injector.hpp"
#endif

namespace roomcast::input {

bool haveXTest() {
#ifdef ROOMCAST_HAVE_XTEST
  return true;
#else
  return false;
#endif
}

namespace {

std::unique_ptr<PointerInjector> tryOpen(std::unique_ptr<PointerInjector> injector,
                                         bool fallback_follows) {
  int ret = injector->open();
  if (ret == 0) return injector;
  if (fallback_follows)
    spdlog::info("Pointer injector {} not usable: {}, trying the next one", injector->name(),
                 injector->describe());
  else
    spdlog::error("Pointer injector {} not usable: {}", injector->name(), injector->describe());
  return nullptr;
}

std::unique_ptr<PointerInjector> makeXTest(const InjectorOptions& options, bool fallback) {
#ifdef ROOMCAST_HAVE_XTEST
  return tryOpen(
      std::make_unique<XTestInjector>(XTestInjector::Params{options.x_display, options.x_sync}),
      fallback);
#else
  (void)options;
  if (fallback)
    spdlog::info("Pointer injector xtest not built (libX11/libXtst missing), trying the next one");
  else
    spdlog::error("Pointer injector xtest not built (libX11/libXtst missing)");
  return nullptr;
#endif
}

std::unique_ptr<PointerInjector> makeUinput(const InjectorOptions& options, bool fallback) {
  UinputInjector::Params params;
  params.path = options.uinput_path;
  return tryOpen(std::make_unique<UinputInjector>(params), fallback);
}

std::unique_ptr<PointerInjector> chosen(std::unique_ptr<PointerInjector> injector,
                                        const std::string& kind) {
  if (injector)
    spdlog::info("Pointer injector '{}' chosen ({}): {}, handheld motion will move this pointer",
                 injector->name(), kind, injector->describe());
  return injector;
}

}  // namespace

std::unique_ptr<PointerInjector> makeInjector(const std::string& kind,
                                              const InjectorOptions& options) {
  if (kind == "uinput") return chosen(makeUinput(options, false), kind);
  if (kind == "xtest") return chosen(makeXTest(options, false), kind);
  if (kind == "none") {
    auto none = std::make_unique<NullInjector>();
    none->open();
    return chosen(std::move(none), kind);
  }
  if (kind != "auto") {
    spdlog::error("Unknown pointer injector '{}' (expected auto, uinput, xtest or none)", kind);
    return nullptr;
  }
  if (auto u = makeUinput(options, true)) return chosen(std::move(u), kind);
  if (auto x = makeXTest(options, true)) return chosen(std::move(x), kind);
  auto none = std::make_unique<NullInjector>();
  none->open();
  spdlog::warn(
      "No pointer injector usable (no /dev/uinput access, no X display): handheld "
      "motion will be counted but move nothing");
  return chosen(std::move(none), kind);
}

}  // namespace roomcast::input
