#include "roomcast/common/framed_connection.hpp"

#include <spdlog/spdlog.h>

namespace roomcast {

namespace asio = boost::asio;
using boost::system::error_code;

FramedConnection::FramedConnection(asio::ip::tcp::socket socket, Options options)
    : FramedConnection(MaybeTlsStream(std::move(socket)), options) {}

FramedConnection::FramedConnection(MaybeTlsStream stream, Options options)
    : stream_(std::move(stream)),
      idle_timer_(stream_.get_executor()),
      options_(options),
      decoder_(options.max_read_bytes > 0 ? options.max_read_bytes : options.max_message_bytes) {
  error_code ec;
  auto ep = stream_.socket().remote_endpoint(ec);
  peer_ = ec ? std::string("?") : ep.address().to_string() + ":" + std::to_string(ep.port());
  stream_.socket().set_option(asio::ip::tcp::no_delay(true), ec);
  channel_binding_ = tlsChannelBinding(stream_);
}

FramedConnection::~FramedConnection() {
  error_code ec;
  stream_.socket().close(ec);
}

void FramedConnection::start(MessageHandler on_message, CloseHandler on_close) {
  on_message_ = std::move(on_message);
  on_close_ = std::move(on_close);
  armIdleTimer();
  doRead();
}

void FramedConnection::armIdleTimer() {
  if (options_.idle_timeout.count() <= 0) return;
  idle_timer_.expires_after(options_.idle_timeout);
  idle_timer_.async_wait([self = shared_from_this()](const error_code& ec) {
    if (ec == asio::error::operation_aborted || !self->isOpen()) return;
    self->closeNow("idle timeout");
  });
}

void FramedConnection::doRead() {
  stream_.async_read_some(asio::buffer(read_buf_), [self = shared_from_this()](const error_code& ec,
                                                                               std::size_t n) {
    if (!self->isOpen()) return;
    if (ec) {
      self->closeNow(ec == asio::error::eof || ec == asio::ssl::error::stream_truncated
                         ? "peer closed the connection"
                         : ec.message());
      return;
    }
    if (self->closing_) {
      // Draining until the peer closes (or the linger ends): nothing is delivered.
      std::lock_guard lock(self->mutex_);
      self->stats_.bytes_in += n;
    }
    if (self->closing_) return self->doRead();
    bool first = false;
    {
      std::lock_guard lock(self->mutex_);
      first = self->stats_.bytes_in == 0;
      self->stats_.bytes_in += n;
    }
    if (first && !self->stream_.isTls() && looksLikeTlsRecord(self->read_buf_.data(), n)) {
      // Answering with an Error frame would only confuse the peer's TLS stack: just close.
      spdlog::warn("Connection from {} speaks TLS, but this end is plain; closing it", self->peer_);
      self->closeNow(
          "the peer speaks TLS on a plain connection (enable TLS on both ends, "
          "or on neither)");
      return;
    }
    self->armIdleTimer();
    if (!self->decoder_.feed(std::span<const std::uint8_t>(self->read_buf_.data(), n))) {
      self->sendErrorAndClose(
          roomcast::v1::Error::ERROR_FRAME_TOO_LARGE,
          "frame longer than " + std::to_string(self->decoder_.maxBytes()) + " bytes");
      return self->doRead();  // drains
    }
    roomcast::v1::Envelope env;
    for (;;) {
      auto st = self->decoder_.next(env);
      if (st == FrameDecoder::Status::NeedMore) break;
      if (st == FrameDecoder::Status::Error) {
        self->sendErrorAndClose(roomcast::v1::Error::ERROR_MALFORMED, "unparsable envelope");
        return self->doRead();  // drains
      }
      {
        std::lock_guard lock(self->mutex_);
        ++self->stats_.messages_in;
      }
      if (self->on_message_) self->on_message_(env);
      if (!self->isOpen()) return;
      if (self->closing_) break;
      if (self->decoder_.error() == FrameError::TooLarge) {  // setMaxReadBytes() lowered it
        self->sendErrorAndClose(
            roomcast::v1::Error::ERROR_FRAME_TOO_LARGE,
            "frame longer than " + std::to_string(self->decoder_.maxBytes()) + " bytes");
        break;
      }
    }
    self->doRead();
  });
}

bool FramedConnection::send(const roomcast::v1::Envelope& envelope, bool droppable) {
  if (!isOpen() || closing_) return false;  // closing: the send side is (about to be) shut
  Entry entry{std::string(), droppable};
  if (!appendFrame(envelope, entry.bytes, options_.max_message_bytes)) return false;
  bool start_write = false;
  bool overflow = false;
  {
    std::lock_guard lock(mutex_);
    queued_bytes_ += entry.bytes.size();
    queue_.push_back(std::move(entry));
    // Slow peer: drop the oldest droppable entries. The one being written is not in queue_
    // (in_flight_), so erasing moves nothing that the write in flight reads.
    auto over_cap = [this] {
      const std::size_t messages = queue_.size() + (has_in_flight_ ? 1 : 0);
      return queued_bytes_ > options_.max_queue_bytes ||
             (options_.max_queue_messages > 0 && messages > options_.max_queue_messages);
    };
    for (auto it = queue_.begin(); over_cap() && it != queue_.end();) {
      if (it->droppable) {
        queued_bytes_ -= it->bytes.size();
        it = queue_.erase(it);
        ++stats_.dropped_out;
      } else {
        ++it;
      }
    }
    overflow = queued_bytes_ > options_.max_queue_bytes;
    if (!writing_ && !overflow) {
      writing_ = true;
      start_write = true;
    }
  }
  if (overflow) {
    asio::post(stream_.get_executor(),
               [self = shared_from_this()] { self->closeNow("peer too slow: send queue full"); });
    return false;
  }
  if (start_write)
    asio::post(stream_.get_executor(), [self = shared_from_this()] { self->doWrite(); });
  return true;
}

void FramedConnection::doWrite() {
  const std::string* front = nullptr;
  {
    std::lock_guard lock(mutex_);
    if (queue_.empty() || !isOpen()) {
      writing_ = false;
      if (closing_after_flush_ && isOpen()) {
        closing_after_flush_ = false;
        asio::post(stream_.get_executor(), [self = shared_from_this()] { self->shutdownSend(); });
      }
      return;
    }
    // Out of the queue before the write: send() may drop queued entries meanwhile.
    in_flight_ = std::move(queue_.front().bytes);
    has_in_flight_ = true;
    queue_.pop_front();
    front = &in_flight_;
  }
  asio::async_write(stream_, asio::buffer(*front),
                    [self = shared_from_this()](const error_code& ec, std::size_t n) {
                      if (ec) {
                        self->closeNow(ec.message());
                        return;
                      }
                      {
                        std::lock_guard lock(self->mutex_);
                        // closeNow() may have run after this write completed but before its
                        // handler: the accounting is reset then, nothing more is written.
                        if (!self->isOpen()) {
                          self->writing_ = false;
                          return;
                        }
                        self->stats_.bytes_out += n;
                        ++self->stats_.messages_out;
                        self->queued_bytes_ -= self->in_flight_.size();
                        self->in_flight_.clear();
                        self->has_in_flight_ = false;
                      }
                      self->doWrite();
                    });
}

void FramedConnection::sendErrorAndClose(roomcast::v1::Error::Code code,
                                         const std::string& message) {
  roomcast::v1::Envelope env;
  env.mutable_error()->set_code(code);
  env.mutable_error()->set_message(message);
  spdlog::warn("Closing connection from {}: {}", peer_, message);
  send(env);
  closeGracefully(message);
}

void FramedConnection::close(const std::string& reason) {
  closing_ = true;
  asio::post(stream_.get_executor(),
             [self = shared_from_this(), reason] { self->closeGracefully(reason); });
}

void FramedConnection::closeGracefully(const std::string& reason) {
  if (!isOpen() || close_started_) return;
  close_started_ = true;
  closing_ = true;
  close_reason_pending_ = reason;
  // The bound of the whole close: a peer that neither reads (the flush) nor closes (the
  // drain) is cut at the end of it.
  idle_timer_.expires_after(options_.linger);
  idle_timer_.async_wait([self = shared_from_this()](const error_code& ec) {
    if (ec == asio::error::operation_aborted) return;
    self->closeNow(self->close_reason_pending_);
  });
  bool flushed = false;
  {
    std::lock_guard lock(mutex_);
    flushed = !writing_ && queue_.empty();
    if (!flushed) closing_after_flush_ = true;  // doWrite() calls shutdownSend() at the end
  }
  if (flushed) shutdownSend();
}

void FramedConnection::shutdownSend() {
  if (!isOpen()) return;
  // TCP's FIN after the queued bytes (for TLS: after its records; no close_notify). The read
  // in flight goes on, discarding, until the peer's FIN or the linger timer.
  error_code ec;
  stream_.socket().shutdown(asio::ip::tcp::socket::shutdown_send, ec);
  if (ec) closeNow(close_reason_pending_);
}

void FramedConnection::closeNow(const std::string& reason) {
  bool expected = true;
  if (!open_.compare_exchange_strong(expected, false)) return;
  error_code ec;
  idle_timer_.cancel();
  stream_.socket().shutdown(asio::ip::tcp::socket::shutdown_both, ec);
  stream_.socket().close(ec);
  {
    std::lock_guard lock(mutex_);
    // in_flight_ stays: a write still in flight may read it until its handler runs.
    stats_.unsent_at_close += queue_.size() + (has_in_flight_ ? 1 : 0);
    queue_.clear();
    queued_bytes_ = 0;
  }
  const std::string why = close_reason_pending_.empty() ? reason : close_reason_pending_;
  if (auto handler = std::move(on_close_)) handler(why);
  on_message_ = nullptr;
}

void FramedConnection::setMaxReadBytes(std::size_t max_bytes) {
  // A header over the new limit puts the decoder in error; doRead() then closes the
  // connection (the handler's loop checks after every message, the next feed() fails too).
  decoder_.setMaxBytes(max_bytes);
}

FramedConnection::Stats FramedConnection::stats() const {
  std::lock_guard lock(mutex_);
  return stats_;
}

std::size_t FramedConnection::queuedBytes() const {
  std::lock_guard lock(mutex_);
  return queued_bytes_;
}

bool parseHostPort(const std::string& text, std::string& host, std::uint16_t& port) {
  const auto colon = text.rfind(':');
  if (colon == std::string::npos || colon == 0 || colon + 1 >= text.size()) return false;
  host = text.substr(0, colon);
  if (host.size() > 2 && host.front() == '[' && host.back() == ']')
    host = host.substr(1, host.size() - 2);
  unsigned long p = 0;
  for (std::size_t i = colon + 1; i < text.size(); ++i) {
    if (text[i] < '0' || text[i] > '9') return false;
    p = p * 10 + static_cast<unsigned long>(text[i] - '0');
    if (p > 65535) return false;
  }
  if (p == 0) return false;
  port = static_cast<std::uint16_t>(p);
  return true;
}

}  // namespace roomcast
