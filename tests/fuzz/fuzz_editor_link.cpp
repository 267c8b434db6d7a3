// libFuzzer target: the handheld's EditorLink receiving whatever an editor (or something that
// accepted its connection) sends. A loopback acceptor stands in for the editor. The input: one
// byte choosing how the link starts (pairing with a code, authenticating with a token, or the
// hello directly, with or without a short handshake timeout), then records [kind (1 byte)]
// [length (2 bytes LE)] [bytes]: kind even = an Envelope's bytes, framed by the harness (so
// the link's message handling is reached: HandheldStatus, PairResponse, AuthChallenge, Error,
// ClockPing, anything); kind odd = raw bytes on the wire (broken framing). What the link sends
// is read and dropped. Time does not advance: the io_context is polled between records, so
// the link's own timers (handshake, reconnect backoff) never fire in a run.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <memory>
#include <string>

#include <spdlog/spdlog.h>

#include "roomcast/common/framing.hpp"
#include "roomcast/handheld/editor_link.hpp"

namespace asio = boost::asio;
namespace v1 = roomcast::v1;
using roomcast::handheld::EditorLink;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const bool quiet = [] {
    spdlog::set_level(spdlog::level::off);
    return true;
  }();
  (void)quiet;
  if (size < 1) return 0;
  const std::uint8_t how = data[0];
  asio::io_context io;
  asio::ip::tcp::acceptor acceptor(io, {asio::ip::make_address("127.0.0.1"), 0});
  roomcast::handheld::EditorLinkParams params;
  params.host = "127.0.0.1";
  params.port = acceptor.local_endpoint().port();
  params.hello.set_device_id("fuzz-phone");
  params.hello.set_mode("mouse");
  params.max_queued = how >> 4;
  if (how % 3 == 0) params.pair_code = "123456";
  if (how % 3 == 1) params.token = std::string(32, 't');
  auto link = std::make_shared<EditorLink>(io, params);
  link->on_status = [](const v1::HandheldStatus&) {};
  link->on_paired = [](const std::string&) {};
  asio::ip::tcp::socket server(io);
  bool accepted = false;
  acceptor.async_accept(server,
                        [&accepted](const boost::system::error_code& ec) { accepted = !ec; });
  link->start();
  for (int i = 0; i < 1000 && !accepted; ++i) io.run_one();
  if (!accepted) std::abort();
  server.non_blocking(true);
  std::array<char, 4096> sink{};
  auto poll = [&] {
    boost::system::error_code ec;
    for (int i = 0; i < 4; ++i) {
      io.restart();
      io.poll();
      while (server.read_some(asio::buffer(sink), ec) > 0) {
      }
    }
  };
  poll();
  std::size_t pos = 1;
  while (pos + 3 <= size && link->state() != EditorLink::State::Stopped) {
    const std::uint8_t kind = data[pos];
    const std::size_t len =
        std::min<std::size_t>(data[pos + 1] | (std::size_t{data[pos + 2]} << 8), size - pos - 3);
    pos += 3;
    std::string wire;
    if (kind % 2 == 0) {
      v1::Envelope env;
      if (env.ParseFromArray(data + pos, static_cast<int>(len))) wire = roomcast::encodeFrame(env);
    } else {
      wire.assign(reinterpret_cast<const char*>(data + pos), len);
    }
    pos += len;
    boost::system::error_code ec;
    std::size_t off = 0;
    for (int tries = 0; off < wire.size() && tries < 64; ++tries) {
      off += server.write_some(asio::buffer(wire.data() + off, wire.size() - off), ec);
      if (ec && ec != asio::error::would_block) break;
      poll();
    }
    if (ec && ec != asio::error::would_block) break;
    // Something the link sends while connected (vectors), droppable.
    v1::Envelope vector;
    vector.mutable_motion_vector()->set_seq(pos);
    link->send(vector);
    poll();
  }
  (void)link->failed();
  (void)link->framesSent();
  (void)link->framesDropped();
  link->stop();
  // No TIME_WAIT left behind for thousands of runs: the editor's side resets.
  boost::system::error_code ec;
  server.set_option(asio::socket_base::linger(true, 0), ec);
  server.close(ec);
  acceptor.close(ec);
  for (int i = 0; i < 200 && io.poll() > 0; ++i) io.restart();
  return 0;
}
