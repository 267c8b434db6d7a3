#pragma once
// ConnectionLimit: how many connections on the editor port may wait to authenticate, in total
// and per source address (editor.max_unauthenticated_connections / _per_address). A
// connection takes a Slot when it is accepted, before its TLS handshake; the slot is given
// back when the peer's hello is served (it authenticated) or when the connection closes,
// whichever comes first. Over either cap, the Server closes the new connection at once and
// counts it; the sessions of authenticated workers and handhelds are not limited here. So a
// host that opens connections and never authenticates holds at most max_per_address of them
// (a few file descriptors and at most 64 KiB of buffered input each), and the workers of
// other addresses still get in.
//
// Lifecycle: one per Server, shared with the slots (a slot may be released after the Server
// is gone, when the io_context's handlers are destroyed). Thread-safe (a mutex): admit() runs
// on the io thread, a slot may be released from the core's callbacks.

#include <cstddef>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <string>

namespace roomcast::editor {

class ConnectionLimit : public std::enable_shared_from_this<ConnectionLimit> {
 public:
  struct Params {
    std::size_t max_total = 64;
    std::size_t max_per_address = 8;
  };
  enum class Verdict { Admitted, OverTotal, OverAddress };
  struct Stats {
    std::size_t pending = 0;                // waiting to authenticate now
    std::uint64_t admitted = 0;             // slots taken so far
    std::uint64_t refused_total = 0;        // over max_total
    std::uint64_t refused_per_address = 0;  // over max_per_address
  };

  // One waiting connection; release() (idempotent) or the destructor gives the slot back.
  class Slot {
   public:
    Slot(std::shared_ptr<ConnectionLimit> limit, std::string address)
        : limit_(std::move(limit)), address_(std::move(address)) {}
    ~Slot() { release(); }
    Slot(const Slot&) = delete;
    Slot& operator=(const Slot&) = delete;
    void release();

   private:
    std::shared_ptr<ConnectionLimit> limit_;
    std::string address_;
    std::once_flag released_;
  };

  explicit ConnectionLimit(Params params) : params_(params) {}
  static std::shared_ptr<ConnectionLimit> create(Params params) {
    return std::make_shared<ConnectionLimit>(params);
  }

  // A slot for a new connection from `address`, or null and the reason (counted) when over
  // a cap. `verdict` may be null.
  std::shared_ptr<Slot> admit(const std::string& address, Verdict* verdict = nullptr);
  Stats stats() const;
  std::size_t pendingFrom(const std::string& address) const;
  const Params& params() const { return params_; }

 private:
  void release(const std::string& address);

  const Params params_;
  mutable std::mutex mutex_;
  std::map<std::string, std::size_t> per_address_;  // addresses with a waiting connection
  Stats stats_;
};

}  // namespace roomcast::editor
