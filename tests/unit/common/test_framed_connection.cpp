#include <fcntl.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <thread>

#include <gtest/gtest.h>

#include "roomcast/common/framed_connection.hpp"

namespace asio = boost::asio;
using roomcast::FramedConnection;
namespace v1 = roomcast::v1;

namespace {

// A loopback acceptor that wraps every accepted socket in a FramedConnection.
struct Loopback {
  asio::io_context io;
  asio::ip::tcp::acceptor acceptor{io, {asio::ip::make_address("127.0.0.1"), 0}};
  std::vector<std::shared_ptr<FramedConnection>> server_side;
  std::vector<v1::Envelope> received;
  std::vector<std::string> closed;
  FramedConnection::Options options = [] {
    FramedConnection::Options o;
    o.linger = std::chrono::milliseconds(100);  // raw test peers seldom close by themselves
    return o;
  }();

  void acceptOne() {
    acceptor.async_accept([this](boost::system::error_code ec, asio::ip::tcp::socket s) {
      if (ec) return;
      auto c = std::make_shared<FramedConnection>(std::move(s), options);
      server_side.push_back(c);
      c->start([this](const v1::Envelope& e) { received.push_back(e); },
               [this](const std::string& why) { closed.push_back(why); });
    });
  }
  asio::ip::tcp::socket connectRaw() {
    asio::ip::tcp::socket s(io);
    s.connect(acceptor.local_endpoint());
    return s;
  }
  void runFor(std::chrono::milliseconds d) {
    io.restart();
    io.run_for(d);
  }
};

v1::Envelope ping(std::uint64_t id) {
  v1::Envelope e;
  e.mutable_clock_ping()->set_id(id);
  return e;
}

}  // namespace

TEST(FramedConnection, MessagesArriveInOrder) {
  Loopback lb;
  lb.acceptOne();
  auto client = std::make_shared<FramedConnection>(lb.connectRaw(), FramedConnection::Options{});
  client->start([](const v1::Envelope&) {}, [](const std::string&) {});
  for (int i = 0; i < 100; ++i) ASSERT_TRUE(client->send(ping(i)));
  for (int i = 0; i < 50 && lb.received.size() < 100; ++i) lb.runFor(std::chrono::milliseconds(10));
  ASSERT_EQ(lb.received.size(), 100u);
  for (int i = 0; i < 100; ++i)
    EXPECT_EQ(lb.received[i].clock_ping().id(), static_cast<std::uint64_t>(i));
}

TEST(FramedConnection, OversizedFrameClosesOnlyThatConnection) {
  Loopback lb;
  lb.options.max_message_bytes = 1024;
  lb.acceptOne();
  auto bad = lb.connectRaw();
  lb.runFor(std::chrono::milliseconds(20));
  lb.acceptOne();
  auto good = std::make_shared<FramedConnection>(lb.connectRaw(), FramedConnection::Options{});
  good->start([](const v1::Envelope&) {}, [](const std::string&) {});
  lb.runFor(std::chrono::milliseconds(20));
  ASSERT_EQ(lb.server_side.size(), 2u);
  const char header[4] = {0x7f, 0, 0, 0};  // ~2 GiB
  asio::write(bad, asio::buffer(header, 4));
  for (int i = 0; i < 50 && lb.closed.empty(); ++i) lb.runFor(std::chrono::milliseconds(10));
  ASSERT_EQ(lb.closed.size(), 1u);
  EXPECT_NE(lb.closed[0].find("frame longer than"), std::string::npos);
  EXPECT_FALSE(lb.server_side[0]->isOpen());
  EXPECT_TRUE(lb.server_side[1]->isOpen());
  good->send(ping(9));
  for (int i = 0; i < 50 && lb.received.empty(); ++i) lb.runFor(std::chrono::milliseconds(10));
  ASSERT_EQ(lb.received.size(), 1u);
  // The bad peer was told why.
  std::array<char, 256> buf{};
  boost::system::error_code ec;
  std::size_t n = bad.read_some(asio::buffer(buf), ec);
  ASSERT_GT(n, 4u);
  roomcast::FrameDecoder dec;
  dec.feed(std::string_view(buf.data(), n));
  v1::Envelope e;
  ASSERT_EQ(dec.next(e), roomcast::FrameDecoder::Status::Message);
  EXPECT_EQ(e.error().code(), v1::Error::ERROR_FRAME_TOO_LARGE);
}

TEST(FramedConnection, ClosingWaitsForThePeersFinNotTheWholeLinger) {
  Loopback lb;
  lb.options.linger = std::chrono::seconds(30);
  lb.acceptOne();
  auto bad = lb.connectRaw();
  const char junk[] = {0, 0, 0, 8, 0x1a, 0x64, 'g', 'a', 'r', 'b', 'a', 'g'};
  asio::write(bad, asio::buffer(junk, sizeof junk));
  lb.runFor(std::chrono::milliseconds(50));
  EXPECT_TRUE(lb.closed.empty());  // lingering: the peer has not closed yet
  // The peer reads the Error, then the end of the stream (the editor's FIN), and closes.
  std::string got;
  std::array<char, 256> buf{};
  boost::system::error_code ec;
  while (!ec) {
    const std::size_t n = bad.read_some(asio::buffer(buf), ec);
    got.append(buf.data(), n);
  }
  EXPECT_EQ(ec, asio::error::eof);
  roomcast::FrameDecoder dec;
  dec.feed(got);
  v1::Envelope e;
  ASSERT_EQ(dec.next(e), roomcast::FrameDecoder::Status::Message);
  EXPECT_EQ(e.error().code(), v1::Error::ERROR_MALFORMED);
  bad.close();
  for (int i = 0; i < 50 && lb.closed.empty(); ++i) lb.runFor(std::chrono::milliseconds(10));
  ASSERT_EQ(lb.closed.size(), 1u);
  EXPECT_EQ(lb.closed[0], "unparsable envelope");
}

TEST(FramedConnection, AFloodingPeerGetsTheErrorBeforeTheEnd) {
  // The peer never stops writing. Closing a socket with unread input makes the kernel reset
  // the connection and throw away unsent output, so an Error queued just before close() was
  // often lost. Now the Error goes out, then the FIN; the input is drained meanwhile.
  for (int run = 0; run < 10; ++run) {
    asio::io_context io;
    asio::ip::tcp::acceptor acceptor{io, {asio::ip::make_address("127.0.0.1"), 0}};
    std::shared_ptr<FramedConnection> conn;
    int delivered = 0;
    std::string closed;
    acceptor.async_accept([&](boost::system::error_code ec, asio::ip::tcp::socket s) {
      ASSERT_FALSE(ec);
      FramedConnection::Options o;
      o.linger = std::chrono::milliseconds(300);
      conn = std::make_shared<FramedConnection>(std::move(s), o);
      conn->start(
          [&](const v1::Envelope&) {
            if (++delivered != 200) return;
            v1::Envelope err;
            err.mutable_error()->set_code(v1::Error::ERROR_RATE_LIMIT);
            err.mutable_error()->set_message("flood");
            conn->send(err);
            conn->close("flood");
          },
          [&](const std::string& why) { closed = why; });
    });
    asio::io_context client_io;
    asio::ip::tcp::socket peer(client_io);
    peer.connect(acceptor.local_endpoint());
    std::string frames;
    for (int i = 0; i < 64; ++i) frames += roomcast::encodeFrame(ping(i));
    std::thread writer([&] {
      boost::system::error_code ec;
      while (!ec) asio::write(peer, asio::buffer(frames), ec);
    });
    std::string got;
    boost::system::error_code rec;
    std::thread reader([&] {
      std::array<char, 4096> buf{};
      while (!rec) {
        const std::size_t n = peer.read_some(asio::buffer(buf), rec);
        got.append(buf.data(), n);
      }
    });
    for (int i = 0; i < 200 && closed.empty(); ++i) {
      io.restart();
      io.run_for(std::chrono::milliseconds(10));
    }
    reader.join();
    boost::system::error_code ignored;
    peer.shutdown(asio::ip::tcp::socket::shutdown_both, ignored);  // ends a blocked write
    writer.join();
    EXPECT_EQ(closed, "flood") << "run " << run;
    EXPECT_LT(delivered, 200 + 64) << "run " << run;  // at most the rest of one read
    roomcast::FrameDecoder dec;
    dec.feed(got);
    v1::Envelope e;
    ASSERT_EQ(dec.next(e), roomcast::FrameDecoder::Status::Message)
        << "run " << run << ": " << got.size() << " bytes before " << rec.message();
    EXPECT_EQ(e.error().code(), v1::Error::ERROR_RATE_LIMIT);
    EXPECT_EQ(rec, asio::error::eof) << "run " << run;  // a FIN, not a reset
  }
}

TEST(FramedConnection, GarbageClosesConnection) {
  Loopback lb;
  lb.acceptOne();
  auto bad = lb.connectRaw();
  const char junk[] = {0, 0, 0, 8, 0x1a, 0x64, 'g', 'a', 'r', 'b', 'a', 'g'};
  asio::write(bad, asio::buffer(junk, sizeof junk));
  for (int i = 0; i < 50 && lb.closed.empty(); ++i) lb.runFor(std::chrono::milliseconds(10));
  ASSERT_EQ(lb.closed.size(), 1u);
  EXPECT_EQ(lb.closed[0], "unparsable envelope");
}

TEST(FramedConnection, IdleTimeoutClosesSilentPeer) {
  Loopback lb;
  lb.options.idle_timeout = std::chrono::milliseconds(50);
  lb.acceptOne();
  auto quiet = lb.connectRaw();
  for (int i = 0; i < 50 && lb.closed.empty(); ++i) lb.runFor(std::chrono::milliseconds(10));
  ASSERT_EQ(lb.closed.size(), 1u);
  EXPECT_EQ(lb.closed[0], "idle timeout");
}

TEST(FramedConnection, SlowPeerDropsOldestDroppableAndKeepsMemoryBounded) {
  Loopback lb;
  lb.acceptOne();
  auto raw_client = lb.connectRaw();  // never reads
  lb.runFor(std::chrono::milliseconds(20));
  ASSERT_EQ(lb.server_side.size(), 1u);
  auto& conn = lb.server_side[0];
  v1::Envelope frame;
  frame.mutable_frame()->set_jpeg(std::string(256 * 1024, 'j'));
  for (int i = 0; i < 400; ++i) {
    conn->send(frame, /*droppable=*/true);
    lb.runFor(std::chrono::milliseconds(1));
  }
  EXPECT_TRUE(conn->isOpen());
  EXPECT_LE(conn->queuedBytes(), 16u * 1024u * 1024u + 300u * 1024u);
  EXPECT_GT(conn->stats().dropped_out, 0u);
}

// The connection's end of a socketpair whose send buffer holds only a few small writes, so a
// test decides when the peer reads; `peer` is the other end (non-blocking), read with drain().
struct BlockedPeer {
  asio::io_context io;
  int peer = -1;
  std::shared_ptr<FramedConnection> conn;

  explicit BlockedPeer(FramedConnection::Options options) {
    int fds[2];
    EXPECT_EQ(::socketpair(AF_UNIX, SOCK_STREAM, 0, fds), 0);
    const int small = 1;  // the kernel rounds it up to its minimum (a few KiB)
    ::setsockopt(fds[0], SOL_SOCKET, SO_SNDBUF, &small, sizeof small);
    ::fcntl(fds[1], F_SETFL, O_NONBLOCK);
    peer = fds[1];
    asio::ip::tcp::socket s(io);
    s.assign(asio::ip::tcp::v4(), fds[0]);
    conn = std::make_shared<FramedConnection>(std::move(s), options);
    conn->start([](const v1::Envelope&) {}, [](const std::string&) {});
  }
  ~BlockedPeer() {
    if (conn) conn->close("test ends");
    io.restart();
    io.poll();
    ::close(peer);
  }
  void poll() {
    io.restart();
    io.poll();
  }
  // Reads what the connection sent until it has nothing queued and nothing more arrives.
  std::string drain() {
    std::string got;
    char buf[4096];
    for (int idle = 0; idle < 1000;) {
      poll();
      const ssize_t n = ::read(peer, buf, sizeof buf);
      if (n > 0) {
        got.append(buf, static_cast<std::size_t>(n));
        idle = 0;
      } else if (conn->queuedBytes() == 0) {
        ++idle;
      }
    }
    return got;
  }
};

TEST(FramedConnection, DroppingWhileAWriteIsInFlightKeepsItsBytes) {
  // A handheld's link: at most three messages queued, the one being written included.
  FramedConnection::Options options;
  options.max_queue_messages = 3;
  BlockedPeer bp(options);
  // Small non-droppable messages (keep-alives, 4 bytes on the wire) until one stays in
  // flight: the peer's buffer is full and the write waits.
  const v1::Envelope keep_alive;
  int keep_alives = 0;
  while (keep_alives < 100000 && bp.conn->queuedBytes() == 0) {
    ASSERT_TRUE(bp.conn->send(keep_alive));
    ++keep_alives;
    bp.poll();
  }
  ASSERT_GT(bp.conn->queuedBytes(), 0u) << "the write never blocked";
  // Droppable messages behind it: every one past the cap drops the oldest waiting one. The
  // queue's storage turns over many times meanwhile (a std::deque frees and reuses blocks).
  constexpr int kVectors = 60;
  for (int i = 0; i < kVectors; ++i) {
    ASSERT_TRUE(bp.conn->send(ping(i), /*droppable=*/true));
    bp.poll();
  }
  EXPECT_EQ(bp.conn->stats().dropped_out, static_cast<std::uint64_t>(kVectors - 2));
  // The peer reads: exactly the keep-alives, then the two freshest vectors.
  const std::string wire = bp.drain();
  roomcast::FrameDecoder decoder;
  ASSERT_TRUE(decoder.feed(wire));
  std::vector<v1::Envelope> got;
  v1::Envelope e;
  while (decoder.next(e) == roomcast::FrameDecoder::Status::Message) got.push_back(e);
  EXPECT_EQ(decoder.error(), roomcast::FrameError::None);
  EXPECT_EQ(decoder.bufferedBytes(), 0u);
  ASSERT_EQ(got.size(), static_cast<std::size_t>(keep_alives + 2));
  for (int i = 0; i < keep_alives; ++i)
    EXPECT_EQ(got[i].body_case(), v1::Envelope::BODY_NOT_SET) << "message " << i;
  EXPECT_EQ(got[keep_alives].clock_ping().id(), static_cast<std::uint64_t>(kVectors - 2));
  EXPECT_EQ(got[keep_alives + 1].clock_ping().id(), static_cast<std::uint64_t>(kVectors - 1));
  EXPECT_EQ(bp.conn->stats().messages_out, static_cast<std::uint64_t>(keep_alives + 2));
}

TEST(FramedConnection, ReadLimitRefusesALongerFrameUntilRaised) {
  Loopback lb;
  lb.options.max_read_bytes = 1024;  // the editor's limit before authentication, scaled down
  lb.acceptOne();
  auto raw = lb.connectRaw();
  for (int i = 0; i < 50 && lb.server_side.empty(); ++i) lb.runFor(std::chrono::milliseconds(10));
  ASSERT_EQ(lb.server_side.size(), 1u);
  EXPECT_EQ(lb.server_side[0]->maxReadBytes(), 1024u);
  // A frame within the limit arrives; then the limit is raised and a longer one arrives too.
  v1::Envelope small;
  small.mutable_frame()->set_jpeg(std::string(900, 'j'));
  asio::write(raw, asio::buffer(roomcast::encodeFrame(small)));
  for (int i = 0; i < 50 && lb.received.empty(); ++i) lb.runFor(std::chrono::milliseconds(10));
  ASSERT_EQ(lb.received.size(), 1u);
  lb.server_side[0]->setMaxReadBytes(1u << 20);
  v1::Envelope big;
  big.mutable_frame()->set_jpeg(std::string(100000, 'j'));
  asio::write(raw, asio::buffer(roomcast::encodeFrame(big)));
  for (int i = 0; i < 100 && lb.received.size() < 2; ++i) lb.runFor(std::chrono::milliseconds(10));
  ASSERT_EQ(lb.received.size(), 2u);
  EXPECT_TRUE(lb.closed.empty());
  // Lowered again: a header over it closes the connection with the reason.
  lb.server_side[0]->setMaxReadBytes(1024);
  const char header[4] = {0, 0, 0x10, 0};  // 4096 bytes announced
  asio::write(raw, asio::buffer(header, 4));
  for (int i = 0; i < 50 && lb.closed.empty(); ++i) lb.runFor(std::chrono::milliseconds(10));
  ASSERT_EQ(lb.closed.size(), 1u);
  EXPECT_EQ(lb.closed[0], "frame longer than 1024 bytes");
}

TEST(FramedConnection, ReadLimitAppliesBeforeAnythingIsBuffered) {
  Loopback lb;
  lb.options.max_read_bytes = 64 * 1024;
  lb.acceptOne();
  auto raw = lb.connectRaw();
  for (int i = 0; i < 50 && lb.server_side.empty(); ++i) lb.runFor(std::chrono::milliseconds(10));
  ASSERT_EQ(lb.server_side.size(), 1u);
  // Just over 64 KiB announced (well under max_message_bytes, 8 MiB): refused at the header.
  const char header[4] = {0, 1, 0, 1};
  asio::write(raw, asio::buffer(header, 4));
  for (int i = 0; i < 50 && lb.closed.empty(); ++i) lb.runFor(std::chrono::milliseconds(10));
  ASSERT_EQ(lb.closed.size(), 1u);
  EXPECT_EQ(lb.closed[0], "frame longer than 65536 bytes");
  // The peer got the reason before the end.
  roomcast::FrameDecoder decoder;
  char buf[256];
  boost::system::error_code ec;
  const std::size_t n = raw.read_some(asio::buffer(buf), ec);
  ASSERT_FALSE(ec);
  ASSERT_TRUE(decoder.feed(std::string_view(buf, n)));
  v1::Envelope e;
  ASSERT_EQ(decoder.next(e), roomcast::FrameDecoder::Status::Message);
  EXPECT_EQ(e.error().code(), v1::Error::ERROR_FRAME_TOO_LARGE);
}

TEST(HostPort, Parses) {
  std::string h;
  std::uint16_t p = 0;
  EXPECT_TRUE(roomcast::parseHostPort("127.0.0.1:7700", h, p));
  EXPECT_EQ(h, "127.0.0.1");
  EXPECT_EQ(p, 7700);
  EXPECT_TRUE(roomcast::parseHostPort("[::1]:80", h, p));
  EXPECT_EQ(h, "::1");
  EXPECT_FALSE(roomcast::parseHostPort("nohost", h, p));
  EXPECT_FALSE(roomcast::parseHostPort("h:99999", h, p));
  EXPECT_FALSE(roomcast::parseHostPort("h:", h, p));
  EXPECT_FALSE(roomcast::parseHostPort("h:12a", h, p));
}
