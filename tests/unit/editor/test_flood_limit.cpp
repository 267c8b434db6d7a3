// Per-connection flood limits: the token buckets (one second of burst, the rate sustained),
// the room-file keys with file:line errors, and the editor core closing and counting the
// flooding peer while another peer's session keeps going.
#include <google/protobuf/unknown_field_set.h>
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "fake_peer.hpp"
#include "roomcast/common/room_config.hpp"
#include "roomcast/editor/editor_core.hpp"
#include "roomcast/editor/flood_limit.hpp"

using namespace roomcast::editor;
namespace v1 = roomcast::v1;

namespace {

constexpr std::int64_t kT0 = 1'700'000'000'000'000;

using fake::FakePeer;
using fake::workerHello;

v1::Envelope ping(std::uint64_t id, std::int64_t t) {
  v1::Envelope e;
  e.mutable_clock_ping()->set_id(id);
  e.mutable_clock_ping()->set_t0_us(t);
  return e;
}

roomcast::RoomConfig room(double messages_per_s, double bytes_per_s) {
  auto r = fake::classroom();
  r.editor.max_messages_per_s = messages_per_s;
  r.editor.max_bytes_per_s = bytes_per_s;
  return r;
}

std::string errorOf(const std::string& editor_keys) {
  const std::string text = "name: lab\neditor:\n" + editor_keys +
                           "cameras:\n  - id: cam1\n    source: synthetic\n"
                           "    pose: {position_m: [4, 5.8, 2.2], look_at_m: [4, 1.5, 1.3]}\n";
  try {
    roomcast::parseRoomConfig(text, "room.yaml", ".");
  } catch (const roomcast::ConfigError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(FloodLimit, BurstOfOneSecondThenTheRate) {
  FloodLimit f({100, 0}, kT0);
  for (int i = 0; i < 100; ++i) ASSERT_EQ(f.admit(10, kT0), FloodLimit::Verdict::Ok) << i;
  EXPECT_EQ(f.admit(10, kT0), FloodLimit::Verdict::TooManyMessages);
  // 100 messages/s sustained: one every 10 ms passes for a long time.
  FloodLimit g({100, 0}, kT0);
  for (int i = 0; i < 100; ++i) g.admit(10, kT0);
  for (int i = 1; i <= 1000; ++i)
    ASSERT_EQ(g.admit(10, kT0 + i * 10'000), FloodLimit::Verdict::Ok) << i;
  // ... but twice the rate runs out within about a second.
  FloodLimit h({100, 0}, kT0);
  int passed = 0;
  for (int i = 1; i <= 1000; ++i)
    if (h.admit(10, kT0 + i * 5'000) == FloodLimit::Verdict::Ok) ++passed;
  EXPECT_GE(passed, 590);  // 100 burst + 500 refilled over 5 s
  EXPECT_LE(passed, 610);
}

TEST(FloodLimit, BytesPerSecond) {
  FloodLimit f({0, 1000}, kT0);
  EXPECT_EQ(f.admit(600, kT0), FloodLimit::Verdict::Ok);
  EXPECT_EQ(f.admit(600, kT0), FloodLimit::Verdict::TooManyBytes);
  FloodLimit g({0, 1000}, kT0);
  EXPECT_EQ(g.admit(600, kT0), FloodLimit::Verdict::Ok);
  EXPECT_EQ(g.admit(600, kT0 + 700'000), FloodLimit::Verdict::Ok);  // 400 + 700 refilled
  EXPECT_NE(g.describe(FloodLimit::Verdict::TooManyBytes).find("1000 bytes/s"), std::string::npos);
  // Off: anything passes; a clock going backwards refills nothing and breaks nothing.
  FloodLimit off({0, 0}, kT0);
  for (int i = 0; i < 100000; ++i) ASSERT_EQ(off.admit(1 << 20, kT0), FloodLimit::Verdict::Ok);
  FloodLimit back({10, 0}, kT0);
  for (int i = 0; i < 10; ++i) back.admit(1, kT0);
  EXPECT_EQ(back.admit(1, kT0 - 5'000'000), FloodLimit::Verdict::TooManyMessages);
  EXPECT_EQ(back.admit(1, kT0 + 200'000), FloodLimit::Verdict::Ok);
}

TEST(FloodLimit, RoomFileKeysWithFileLine) {
  const auto r = roomcast::parseRoomConfig(
      "name: lab\neditor:\n  max_messages_per_s: 250\n  max_bytes_per_s: 20000000\ncameras:\n"
      "  - id: cam1\n    source: synthetic\n"
      "    pose: {position_m: [4, 5.8, 2.2], look_at_m: [4, 1.5, 1.3]}\n",
      "room.yaml", ".");
  EXPECT_DOUBLE_EQ(r.editor.max_messages_per_s, 250);
  EXPECT_DOUBLE_EQ(r.editor.max_bytes_per_s, 20000000);
  // Defaults: on, and the byte budget holds at least one largest message.
  EXPECT_EQ(errorOf(""), "");
  const auto d = roomcast::parseRoomConfig(
      "name: lab\neditor:\n  max_message_bytes: 100000000\ncameras:\n  - id: cam1\n"
      "    source: synthetic\n    pose: {position_m: [4, 5.8, 2.2], look_at_m: [4, 1.5, 1.3]}\n",
      "room.yaml", ".");
  EXPECT_GT(d.editor.max_messages_per_s, 0);
  EXPECT_GE(d.editor.max_bytes_per_s, 100000000);
  EXPECT_NE(errorOf("  max_messages_per_s: -1\n").find("room.yaml:3: editor.max_messages_per_s"),
            std::string::npos)
      << errorOf("  max_messages_per_s: -1\n");
  EXPECT_NE(errorOf("  max_messages_per_s: lots\n").find("room.yaml:3: editor.max_messages_per_s"),
            std::string::npos);
  const auto small = errorOf("  max_bytes_per_s: 1000\n");
  EXPECT_NE(small.find("room.yaml:3: editor.max_bytes_per_s"), std::string::npos) << small;
  EXPECT_NE(small.find("max_message_bytes"), std::string::npos) << small;
  EXPECT_EQ(errorOf("  max_bytes_per_s: 0\n  max_messages_per_s: 0\n"), "");  // both off
}

TEST(FloodLimit, CoreClosesAndCountsTheFloodingPeerOnly) {
  EditorCore core(room(50, 0), {}, {});
  FakePeer worker, flooder;
  core.onConnect(1, worker.link(), "10.77.0.11:4000", fake::at(kT0));
  core.onMessage(1, workerHello("cam1"), fake::at(kT0));
  core.onConnect(2, flooder.link(), "10.77.0.50:4001", fake::at(kT0));
  // The flooder pings before any hello (allowed, answered) far above 50 messages/s.
  std::int64_t t = kT0;
  int answered_before = 0;
  for (int i = 0; i < 500 && flooder.closed.empty(); ++i) {
    t += 100;  // 10 000 messages/s
    core.onMessage(2, ping(i, t), fake::at(t));
  }
  ASSERT_EQ(flooder.closed.size(), 1u);
  EXPECT_NE(flooder.closed[0].find("flood"), std::string::npos) << flooder.closed[0];
  for (const auto& e : flooder.sent)
    if (e.has_clock_pong()) ++answered_before;
  EXPECT_LE(answered_before, 51);  // the burst, then cut off
  ASSERT_FALSE(flooder.sent.empty());
  ASSERT_TRUE(flooder.sent.back().has_error());
  EXPECT_EQ(flooder.sent.back().error().code(), v1::Error::ERROR_RATE_LIMIT);
  // Nothing more is answered on the closed connection.
  const auto sent_after_close = flooder.sent.size();
  core.onMessage(2, ping(999, t + 1), fake::at(t + 1));
  EXPECT_EQ(flooder.sent.size(), sent_after_close);
  EXPECT_EQ(core.counters().flood_closed, 1u);
  EXPECT_EQ(core.counters().protocol_errors, 0u);
  EXPECT_EQ(core.stateJson(fake::at(t))["ingest"]["flood_closed"], 1);
  // The worker at a sane rate (30 pings/s for 3 s) keeps its session and is answered.
  const std::size_t before = worker.sent.size();
  for (int i = 0; i < 90; ++i) core.onMessage(1, ping(i, t + i * 33'333), fake::at(t + i * 33'333));
  EXPECT_TRUE(worker.closed.empty());
  int pongs = 0;
  for (std::size_t i = before; i < worker.sent.size(); ++i)
    if (worker.sent[i].has_clock_pong()) ++pongs;
  EXPECT_EQ(pongs, 90);
}

TEST(FloodLimit, CoreByteBudget) {
  EditorCore core(room(0, 100000), {}, {});
  FakePeer p;
  core.onConnect(1, p.link(), "10.77.0.50:4001", fake::at(kT0));
  v1::Envelope big = ping(1, kT0);
  // A ping carrying an unknown field of 40 kB: answered like any ping, but it costs bytes.
  big.GetReflection()->MutableUnknownFields(&big)->AddLengthDelimited(1000,
                                                                      std::string(40000, 'x'));
  ASSERT_GT(big.ByteSizeLong(), 40000u);
  core.onMessage(1, big, fake::at(kT0));
  core.onMessage(1, big, fake::at(kT0 + 1000));
  EXPECT_TRUE(p.closed.empty());
  core.onMessage(1, big, fake::at(kT0 + 2000));  // 120 kB within 2 ms
  ASSERT_EQ(p.closed.size(), 1u);
  EXPECT_NE(p.closed[0].find("bytes/s"), std::string::npos) << p.closed[0];
  EXPECT_EQ(core.counters().flood_closed, 1u);
}
