// libFuzzer target: the reading state machine of FramedConnection (framing, the read limit and
// its change, the TLS-record sniff, graceful close and drain) and its send queue, fed hostile
// bytes through a socketpair. The input: one option byte, then records [op (1 byte)]
// [length (1 byte)] [bytes]. The option byte chooses the read limit before "authentication"
// (64 bytes or none), the send queue's message cap and whether a message closes the
// connection. Ops: even = write the bytes to the connection (the peer's side), odd = the
// connection sends that many droppable (op & 2) or non-droppable replies, op 0xff = the peer
// stops reading for a while (the write queue backs up and drops). The first message raises the
// read limit to 1 MiB, as the editor does after a served hello. Nothing waits on a clock: the
// io_context is polled between records.
#include <fcntl.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <memory>
#include <string>

#include <spdlog/spdlog.h>

#include "roomcast/common/framed_connection.hpp"

namespace asio = boost::asio;
namespace v1 = roomcast::v1;
using roomcast::FramedConnection;

namespace {

void drain(int fd) {
  char buf[4096];
  while (::read(fd, buf, sizeof buf) > 0) {
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const bool quiet = [] {
    spdlog::set_level(spdlog::level::off);
    return true;
  }();
  (void)quiet;
  if (size < 1) return 0;
  const std::uint8_t opt = data[0];
  int fds[2];
  if (::socketpair(AF_UNIX, SOCK_STREAM, 0, fds) != 0) std::abort();
  const int small = 1;
  ::setsockopt(fds[0], SOL_SOCKET, SO_SNDBUF, &small, sizeof small);
  ::fcntl(fds[1], F_SETFL, O_NONBLOCK);
  const int peer = fds[1];
  {
    asio::io_context io;
    asio::ip::tcp::socket socket(io);
    socket.assign(asio::ip::tcp::v4(), fds[0]);
    FramedConnection::Options options;
    options.max_message_bytes = 1u << 20;
    options.max_read_bytes = (opt & 1) ? 64 : 0;
    options.max_queue_bytes = 64u * 1024u;
    options.max_queue_messages = (opt >> 1) & 7;  // 0 = no cap in messages
    options.linger = std::chrono::milliseconds(0);
    auto conn = std::make_shared<FramedConnection>(std::move(socket), options);
    std::uint64_t messages = 0;
    const bool close_on_error = opt & 0x10;
    std::weak_ptr<FramedConnection> weak = conn;
    conn->start(
        [&messages, weak, close_on_error](const v1::Envelope& e) {
          auto c = weak.lock();
          if (!c) return;
          if (messages++ == 0) c->setMaxReadBytes(1u << 20);
          if (e.has_clock_ping()) {
            v1::Envelope pong;
            pong.mutable_clock_pong()->set_id(e.clock_ping().id());
            c->send(pong);
          }
          if (close_on_error && e.has_error()) c->close("the peer reported an error");
        },
        [](const std::string&) {});
    bool reading = true;
    std::size_t pos = 1;
    while (pos + 2 <= size && conn->isOpen()) {
      const std::uint8_t op = data[pos];
      const std::size_t len = std::min<std::size_t>(data[pos + 1], size - pos - 2);
      pos += 2;
      if (op == 0xff) {
        reading = !reading;
      } else if (op % 2 == 0) {
        std::size_t off = 0;
        for (int tries = 0; off < len && tries < 64; ++tries) {
          const ssize_t n = ::write(peer, data + pos + off, len - off);
          if (n > 0) off += static_cast<std::size_t>(n);
          io.restart();
          io.poll();
        }
      } else {
        v1::Envelope reply;
        reply.mutable_frame()->set_jpeg(std::string(len * 16, 'j'));
        for (std::size_t i = 0; i < len % 9; ++i) conn->send(reply, op & 2);
      }
      pos += len;
      if (reading) drain(peer);
      io.restart();
      io.poll();
    }
    // The peer goes away; every handler runs to its end.
    ::shutdown(peer, SHUT_WR);
    for (int i = 0; i < 100 && conn->isOpen(); ++i) {
      drain(peer);
      io.restart();
      io.poll();
      if (i == 50) conn->close("fuzz end");
    }
    conn->close("fuzz end");
    io.restart();
    io.poll();
  }
  ::close(peer);
  return 0;
}
