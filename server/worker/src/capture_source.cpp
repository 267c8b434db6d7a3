#include "roomcast/worker/capture_source.hpp"

#include "roomcast/worker/file_source.hpp"
#include "roomcast/worker/synthetic_source.hpp"
#include "roomcast/worker/v4l2_source.hpp"

namespace roomcast::worker {

std::string_view sourceStateName(SourceState state) {
  switch (state) {
    case SourceState::Closed:
      return "closed";
    case SourceState::Online:
      return "online";
    case SourceState::Offline:
      return "offline";
    case SourceState::Ended:
      return "ended";
  }
  return "?";
}

std::unique_ptr<CaptureSource> createCaptureSource(const std::string& uri_text,
                                                   std::string& error) {
  auto uri = SourceUri::parse(uri_text, error);
  if (!uri) return nullptr;
  if (uri->scheme() == "v4l2") {
    auto params = V4l2Source::parseParams(*uri, error);
    if (!params) return nullptr;
    return std::make_unique<V4l2Source>(std::move(*params));
  }
  if (uri->scheme() == "file") {
    auto params = FileSource::parseParams(*uri, error);
    if (!params) return nullptr;
    return std::make_unique<FileSource>(std::move(*params));
  }
  if (uri->scheme() == "synthetic") {
    auto params = SyntheticSource::parseParams(*uri, error);
    if (!params) return nullptr;
    return std::make_unique<SyntheticSource>(std::move(*params));
  }
  error = "source '" + uri_text + "': unknown scheme '" + uri->scheme() +
          "' (expected v4l2:, file: or synthetic:)";
  return nullptr;
}

}  // namespace roomcast::worker
