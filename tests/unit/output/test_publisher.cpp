// Publisher against servers that refuse or never answer, without a streaming server: the
// failure is counted with the libav error, the state says so, nothing blocks the encoder's
// side (onPacket while not connected queues nothing), and stop() returns while a connect hangs.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <thread>

#include <gtest/gtest.h>

#include "roomcast/output/publisher.hpp"

using namespace roomcast::output;

namespace {

// A loopback TCP port that accepts connections into its backlog but never speaks.
struct SilentServer {
  int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  int port = 0;
  SilentServer() {
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    ::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a);
    ::listen(fd, 4);
    socklen_t n = sizeof a;
    ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &n);
    port = ntohs(a.sin_port);
  }
  ~SilentServer() { ::close(fd); }
};

// A closed loopback port: bound and closed again, so nothing listens there.
int closedPort() {
  SilentServer s;
  const int port = s.port;
  return port;
}

StreamInfo stream() {
  StreamInfo s;
  s.width = 320;
  s.height = 240;
  s.extradata = std::string("\0\0\0\1\x67\x42\xc0\x1e", 8);
  return s;
}

template <class Pred>
bool eventually(Pred pred) {
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while (std::chrono::steady_clock::now() < until) {
    if (pred()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return pred();
}

}  // namespace

TEST(Publisher, ARefusingServerIsCountedAndRetriedAndTheKeyIsNotShown) {
  Publisher::Options o;
  o.url = "rtmp://127.0.0.1:" + std::to_string(closedPort()) + "/live/s3cr3t";
  o.backoff = {0.05, 0.1, 2.0, 0.0};
  Publisher p(o);
  EXPECT_EQ(p.stats().url.find("s3cr3t"), std::string::npos);
  p.start();
  p.onStream(stream());
  ASSERT_TRUE(eventually([&] { return p.stats().failures >= 2; }));  // retried
  const auto s = p.stats();
  EXPECT_EQ(s.connects, 0u);
  EXPECT_NE(s.last_error.find("refused"), std::string::npos) << s.last_error;
  EXPECT_NE(s.state, Publisher::State::Publishing);
  // Not connected: packets are not queued for the server (nothing grows while it is away).
  auto packet = std::make_shared<EncodedPacket>();
  packet->key = true;
  for (int i = 0; i < 1000; ++i) p.onPacket(packet);
  EXPECT_EQ(p.stats().dropped, 0u);
  p.stop();
  EXPECT_EQ(p.stats().state, Publisher::State::Stopped);
}

TEST(Publisher, AServerThatNeverAnswersTimesOut) {
  SilentServer server;
  Publisher::Options o;
  o.url = "rtmp://127.0.0.1:" + std::to_string(server.port) + "/live/key";
  o.io_timeout_s = 0.3;
  o.backoff = {0.05, 0.1, 2.0, 0.0};
  Publisher p(o);
  p.start();
  p.onStream(stream());
  // The RTMP handshake gets no answer: the connect gives up after io_timeout_s, counted.
  ASSERT_TRUE(eventually([&] { return p.stats().failures >= 1; }));
  EXPECT_FALSE(p.stats().last_error.empty());
  EXPECT_EQ(p.stats().connects, 0u);
}

TEST(Publisher, StopDoesNotWaitForAHangingConnect) {
  SilentServer server;
  Publisher::Options o;
  o.url = "rtmp://127.0.0.1:" + std::to_string(server.port) + "/live/key";
  o.io_timeout_s = 3600;  // only the stop can end this connect (else the test times out)
  Publisher p(o);
  p.start();
  p.onStream(stream());
  ASSERT_TRUE(eventually([&] { return p.stats().state == Publisher::State::Connecting; }));
  std::this_thread::sleep_for(std::chrono::milliseconds(200));  // inside the handshake
  p.stop();
  EXPECT_EQ(p.stats().state, Publisher::State::Stopped);
  EXPECT_EQ(p.stats().failures, 0u);  // a stop is not a failure
}
