#include "roomcast/editor/flood_limit.hpp"

#include <algorithm>

#include <fmt/format.h>

namespace roomcast::editor {

FloodLimit::FloodLimit(Params params, std::int64_t now_us)
    : params_(params),
      message_tokens_(params.max_messages_per_s),
      byte_tokens_(params.max_bytes_per_s),
      last_us_(now_us) {}

FloodLimit::Verdict FloodLimit::admit(std::size_t wire_bytes, std::int64_t now_us) {
  const double dt_s = now_us > last_us_ ? static_cast<double>(now_us - last_us_) * 1e-6 : 0.0;
  last_us_ = std::max(last_us_, now_us);
  // Refill, each bucket capped at one second of its rate.
  if (params_.max_messages_per_s > 0) {
    message_tokens_ =
        std::min(params_.max_messages_per_s, message_tokens_ + dt_s * params_.max_messages_per_s);
    if (message_tokens_ < 1.0) return Verdict::TooManyMessages;
    message_tokens_ -= 1.0;
  }
  if (params_.max_bytes_per_s > 0) {
    byte_tokens_ = std::min(params_.max_bytes_per_s, byte_tokens_ + dt_s * params_.max_bytes_per_s);
    // A single message larger than a second's budget can never pass: that is a flood too
    // (editor.max_message_bytes bounds one message; this bounds the rate).
    if (byte_tokens_ < static_cast<double>(wire_bytes)) return Verdict::TooManyBytes;
    byte_tokens_ -= static_cast<double>(wire_bytes);
  }
  return Verdict::Ok;
}

std::string FloodLimit::describe(Verdict verdict) const {
  switch (verdict) {
    case Verdict::TooManyMessages:
      return fmt::format("more than {:.0f} messages/s (editor.max_messages_per_s)",
                         params_.max_messages_per_s);
    case Verdict::TooManyBytes:
      return fmt::format("more than {:.0f} bytes/s (editor.max_bytes_per_s)",
                         params_.max_bytes_per_s);
    case Verdict::Ok:
      break;
  }
  return {};
}

}  // namespace roomcast::editor
