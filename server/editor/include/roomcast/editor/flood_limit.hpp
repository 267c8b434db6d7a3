#pragma once
// FloodLimit: one connection's budget of messages and bytes per second
// (editor.max_messages_per_s, editor.max_bytes_per_s). Two token buckets, each holding one
// second of its rate: a peer may burst up to a second's worth and sustain the rate; a
// message beyond either budget is refused, and the owner closes that connection (a flood is
// not a slow moment of a well-behaved peer: a worker at 30 fps sends about 70 messages a
// second, a handheld about as many).
//
// Lifecycle: construct with the limits (0 = that limit off) and the time of the connection;
// admit() every message received. Pure computation on the times it is given; not
// thread-safe (the editor core calls it under its mutex).

#include <cstddef>
#include <cstdint>
#include <string>

namespace roomcast::editor {

class FloodLimit {
 public:
  struct Params {
    double max_messages_per_s = 0;  // 0 = no limit
    double max_bytes_per_s = 0;     // wire bytes (length prefix included); 0 = no limit
  };
  enum class Verdict { Ok, TooManyMessages, TooManyBytes };

  FloodLimit() = default;
  FloodLimit(Params params, std::int64_t now_us);

  // Charges one message of `wire_bytes` at `now_us` (a clock that does not go backwards).
  Verdict admit(std::size_t wire_bytes, std::int64_t now_us);
  // "more than 500 messages/s" or "more than 33554432 bytes/s" for a refusal, "" for Ok.
  std::string describe(Verdict verdict) const;
  const Params& params() const { return params_; }

 private:
  Params params_;
  double message_tokens_ = 0;
  double byte_tokens_ = 0;
  std::int64_t last_us_ = 0;
};

}  // namespace roomcast::editor
