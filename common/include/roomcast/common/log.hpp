#pragma once
// One logger per program: one line per event, "time level [program] what happened".
#include <cstddef>
#include <string>
#include <string_view>

#include <spdlog/spdlog.h>

namespace roomcast {

// Sets up the default spdlog logger on stderr. level: "trace".."off" (default "info").
void initLogging(const std::string& program, const std::string& level = "info");

// How much of a peer's string a log line shows (bytes of the original).
constexpr std::size_t kLogPeerStringBytes = 96;
// How much of a composed message that may quote a peer (an Error's text, a refusal) it shows.
constexpr std::size_t kLogMessageBytes = 400;

// A string a peer controls (a camera or device id, a device name, a hello's fields, an error
// text it sent, a user agent), made safe to put in one log line: newlines, tabs and other
// control characters, DEL, bytes that are not UTF-8, and the Unicode line separators and
// bidirectional controls are escaped ("\n", "\t", "\x1b", "\u{202e}"), a backslash is doubled,
// and beyond `max_bytes` of the original the rest is cut and its size shown
// ("...(+4000 bytes)"). Valid UTF-8 text shows as it is. Pure; any thread.
std::string printable(std::string_view text, std::size_t max_bytes = kLogPeerStringBytes);

}  // namespace roomcast
