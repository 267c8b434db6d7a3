#pragma once
// One framed TCP connection (Asio) carrying roomcast.v1.Envelope messages both ways.
// Used by the worker and the handheld (client side) and the editor (server side). Reading: a
// FrameDecoder turns the byte stream into envelopes; a malformed or oversized frame closes this one
// connection (with an Error sent first when possible) and nothing else. Writing: a queue with
// one write in flight; when a slow peer lets the queue grow past its cap (in bytes, and
// optionally in messages), the oldest droppable entries (frames) are dropped and counted; if
// non-droppable data alone exceeds the byte cap, the connection is closed. An optional idle
// timeout closes a silent peer.
//
// The stream is plain TCP or TLS (MaybeTlsStream, after its handshake): the same code for
// both. A plain connection whose peer starts with a TLS record is closed with a reason that
// says so (a TLS client against a plain editor), instead of a "frame too large".
//
// Closing (close(), or a malformed frame) is graceful, so the peer gets the last word (an
// Error saying why) instead of a reset: no message is delivered any more, what is queued is
// flushed, then the send side is shut (FIN) and whatever the peer still sends is read and
// discarded until it closes too, for at most Options::linger. Closing a socket that has
// unread input makes the kernel send a reset and drop unsent output, and with it the Error
// a flooding peer is sent.
//
// Lifecycle: construct with a connected socket or stream (make_shared), start() once, close() any
// number of times (also from the handlers). Handlers run on the socket's executor. send()
// may be called from any thread. The close handler runs exactly once, when the socket closes.

#include <atomic>
#include <chrono>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <utility>  // Boost 1.74 asio/awaitable.hpp uses std::exchange without it

#include <boost/asio.hpp>

#include "roomcast/common/framing.hpp"
#include "roomcast/common/tls.hpp"

namespace roomcast {

class FramedConnection : public std::enable_shared_from_this<FramedConnection> {
 public:
  struct Options {
    std::size_t max_message_bytes = kDefaultMaxFrameBytes;  // sent (and read, see below)
    // The longest message read from the peer; 0 = max_message_bytes. A longer frame header
    // closes the connection with ERROR_FRAME_TOO_LARGE before anything is buffered for it.
    std::size_t max_read_bytes = 0;
    std::size_t max_queue_bytes = 16u * 1024u * 1024u;
    // 0 = no limit; else past this many queued messages (the one being written included) the
    // oldest droppable ones go: the freshest wins (the handheld's motion vectors).
    std::size_t max_queue_messages = 0;
    std::chrono::milliseconds idle_timeout{0};  // 0 = none; reset by every byte received
    std::chrono::milliseconds linger{1000};     // close(): flush and drain for at most this
  };
  struct Stats {
    std::uint64_t bytes_in = 0, bytes_out = 0, messages_in = 0, messages_out = 0;
    std::uint64_t dropped_out = 0;      // droppable messages dropped for a slow peer
    std::uint64_t unsent_at_close = 0;  // still queued when the connection closed
  };
  using MessageHandler = std::function<void(const roomcast::v1::Envelope&)>;
  using CloseHandler = std::function<void(const std::string& reason)>;

  FramedConnection(boost::asio::ip::tcp::socket socket, Options options);
  FramedConnection(MaybeTlsStream stream, Options options);
  ~FramedConnection();
  FramedConnection(const FramedConnection&) = delete;
  FramedConnection& operator=(const FramedConnection&) = delete;

  void start(MessageHandler on_message, CloseHandler on_close);
  // Queues an envelope. droppable: may be dropped for a slow peer (frames, thumbnails).
  // Returns false when the connection is closed or the envelope is over the maximum size.
  bool send(const roomcast::v1::Envelope& envelope, bool droppable = false);
  void close(const std::string& reason);
  // Changes the read limit for the frames whose header has not been read yet (a header already
  // buffered is checked again: one over a lowered limit closes the connection as above). Call
  // on the connection's executor, e.g. from the message handler.
  void setMaxReadBytes(std::size_t max_bytes);
  std::size_t maxReadBytes() const { return decoder_.maxBytes(); }

  bool isOpen() const { return open_.load(); }
  const std::string& peer() const { return peer_; }
  Stats stats() const;
  std::size_t queuedBytes() const;
  boost::asio::any_io_executor executor() { return stream_.get_executor(); }
  bool isTls() const { return stream_.isTls(); }
  // The TLS session's channel binding (tlsChannelBinding()); "" on plain TCP.
  const std::string& channelBinding() const { return channel_binding_; }

 private:
  struct Entry {
    std::string bytes;
    bool droppable;
  };
  void doRead();
  void doWrite();
  void armIdleTimer();
  void closeNow(const std::string& reason);
  void closeGracefully(const std::string& reason);  // see the header comment
  void shutdownSend();                              // the queue is flushed: FIN, then drain
  void sendErrorAndClose(roomcast::v1::Error::Code code, const std::string& message);

  MaybeTlsStream stream_;
  boost::asio::steady_timer idle_timer_;
  Options options_;
  FrameDecoder decoder_;
  std::array<std::uint8_t, 64 * 1024> read_buf_{};
  std::string peer_;
  std::string channel_binding_;
  MessageHandler on_message_;
  CloseHandler on_close_;
  std::atomic<bool> open_{true};
  // Set by close() at once (any thread): nothing more is delivered or queued, also not the
  // rest of the read being delivered when a message handler calls close().
  std::atomic<bool> closing_{false};
  bool close_started_ = false;        // executor only: closeGracefully() ran
  bool closing_after_flush_ = false;  // guarded by mutex_: shutdownSend() once the queue is empty
  std::string close_reason_pending_;

  mutable std::mutex mutex_;  // guards queue_, queued_bytes_, writing_, in_flight_*, stats_
  std::deque<Entry> queue_;   // waiting entries only: never the one being written
  std::string in_flight_;     // the entry async_write reads; touched only between writes
  bool has_in_flight_ = false;
  std::size_t queued_bytes_ = 0;  // the waiting entries and the one in flight
  bool writing_ = false;          // a doWrite() is posted or a write is in flight
  Stats stats_;
};

// Splits "host:port" ("[::1]:7700" allowed). Returns false when malformed.
bool parseHostPort(const std::string& text, std::string& host, std::uint16_t& port);

}  // namespace roomcast
