#pragma once
// A fake connection for EditorCore's unit tests: link() hands the core a PeerLink whose send
// always succeeds and records the envelope in `sent`, whose close records the reason in
// `closed`, and which has no bytes_in (the core then counts no wire bytes). The peer must
// outlive the core's use of the link. Single-threaded, like the tests that use it.
#include <optional>
#include <string>
#include <vector>

#include "roomcast/editor/editor_core.hpp"

namespace fake {

struct FakePeer {
  std::vector<roomcast::v1::Envelope> sent;
  std::vector<std::string> closed;

  roomcast::editor::PeerLink link() {
    return roomcast::editor::PeerLink{[this](const roomcast::v1::Envelope& e, bool) {
                                        sent.push_back(e);
                                        return true;
                                      },
                                      [this](const std::string& r) { closed.push_back(r); },
                                      {}};
  }

  // Every sent envelope for which pred is true, in order.
  template <typename Pred>
  std::vector<roomcast::v1::Envelope> all(Pred pred) const {
    std::vector<roomcast::v1::Envelope> out;
    for (const auto& e : sent)
      if (pred(e)) out.push_back(e);
    return out;
  }

  // The last StreamControl sent, if any.
  std::optional<roomcast::v1::StreamControl> lastStreamControl() const {
    std::optional<roomcast::v1::StreamControl> sc;
    for (const auto& e : sent)
      if (e.has_stream_control()) sc = e.stream_control();
    return sc;
  }

  // The code of the last Error sent, if any.
  std::optional<roomcast::v1::Error::Code> lastError() const {
    for (auto it = sent.rbegin(); it != sent.rend(); ++it)
      if (it->has_error()) return it->error().code();
    return std::nullopt;
  }
};

}  // namespace fake
