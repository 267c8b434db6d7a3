#include <random>

#include <gtest/gtest.h>

#include "roomcast/common/framing.hpp"

using roomcast::FrameDecoder;
using roomcast::FrameError;
namespace v1 = roomcast::v1;

namespace {

v1::Envelope makeReport(std::uint64_t seq) {
  v1::Envelope env;
  auto* r = env.mutable_track_report();
  r->set_camera_id("cam" + std::to_string(seq % 3));
  r->set_seq(seq);
  r->set_capture_time_us(1'700'000'000'000'000 + static_cast<std::int64_t>(seq) * 33'333);
  r->set_status(v1::TRACK_STATUS_TRACKING);
  r->mutable_estimate()->set_x_px(100.5f + seq);
  for (int i = 0; i < 5; ++i) r->add_hypotheses()->set_weight(0.2f);
  return env;
}

std::string stream(int n) {
  std::string out;
  for (int i = 0; i < n; ++i) roomcast::appendFrame(makeReport(i), out);
  return out;
}

}  // namespace

TEST(Framing, HeaderIsBigEndianLength) {
  const auto env = makeReport(7);
  const std::string f = roomcast::encodeFrame(env);
  ASSERT_EQ(f.size(), 4 + env.ByteSizeLong());
  const auto* p = reinterpret_cast<const unsigned char*>(f.data());
  EXPECT_EQ((std::size_t{p[0]} << 24 | p[1] << 16 | p[2] << 8 | p[3]), env.ByteSizeLong());
}

// A negative enum read from a 5-byte varint re-encodes as 10 bytes (protobuf sign-extends
// int32 on the wire): a decoded message may be larger than its frame, never twice as large.
TEST(Framing, ReencodedMessageMayGrowAtMostTwofold) {
  // Envelope.track_report (field 3) { status (field 4) = -1 as a 5-byte varint }.
  const std::string body = {0x1a, 0x06, 0x20, '\xff', '\xff', '\xff', '\xff', 0x0f};
  std::string frame = {0, 0, 0, static_cast<char>(body.size())};
  frame += body;
  FrameDecoder dec(body.size());
  ASSERT_TRUE(dec.feed(frame));
  v1::Envelope env;
  ASSERT_EQ(dec.next(env), FrameDecoder::Status::Message);
  EXPECT_EQ(static_cast<int>(env.track_report().status()), -1);
  EXPECT_GT(env.ByteSizeLong(), body.size());
  EXPECT_LE(env.ByteSizeLong(), 2 * body.size());
}

TEST(Framing, DecodesRandomSplits) {
  const int n = 200;
  const std::string bytes = stream(n);
  std::mt19937 rng(42);
  for (int trial = 0; trial < 50; ++trial) {
    FrameDecoder dec;
    std::size_t pos = 0;
    std::uint64_t expected = 0;
    v1::Envelope env;
    while (pos < bytes.size()) {
      const std::size_t chunk = std::min<std::size_t>(bytes.size() - pos, 1 + rng() % 97);
      ASSERT_TRUE(dec.feed(std::string_view(bytes).substr(pos, chunk)));
      pos += chunk;
      while (dec.next(env) == FrameDecoder::Status::Message) {
        ASSERT_EQ(env.track_report().seq(), expected);
        ++expected;
      }
    }
    EXPECT_EQ(expected, static_cast<std::uint64_t>(n));
    EXPECT_EQ(dec.finish(), FrameError::None);
  }
}

TEST(Framing, EmptyEnvelopeIsAKeepAlive) {
  FrameDecoder dec;
  ASSERT_TRUE(dec.feed(std::string("\0\0\0\0", 4)));
  v1::Envelope env;
  ASSERT_EQ(dec.next(env), FrameDecoder::Status::Message);
  EXPECT_EQ(env.body_case(), v1::Envelope::BODY_NOT_SET);
}

TEST(Framing, OversizedLengthIsRejectedBeforeBuffering) {
  FrameDecoder dec(1024);
  // 2 GiB announced: the decoder must refuse at the header, holding nothing.
  EXPECT_FALSE(dec.feed(std::string("\x80\x00\x00\x00garbage", 11)));
  EXPECT_EQ(dec.error(), FrameError::TooLarge);
  EXPECT_EQ(dec.bufferedBytes(), 0u);
  v1::Envelope env;
  EXPECT_EQ(dec.next(env), FrameDecoder::Status::Error);
  EXPECT_FALSE(dec.feed(stream(1)));  // stays failed
}

TEST(Framing, OversizedLengthSplitAcrossChunks) {
  FrameDecoder dec(1024);
  ASSERT_TRUE(dec.feed(std::string("\x00", 1)));
  ASSERT_TRUE(dec.feed(std::string("\x01", 1)));
  EXPECT_FALSE(dec.feed(std::string("\x00\x01", 2)));  // 65537 > 1024
  EXPECT_EQ(dec.error(), FrameError::TooLarge);
}

TEST(Framing, OversizedSecondFrameInOneChunk) {
  FrameDecoder dec(1024);
  std::string bytes = stream(2);
  bytes += std::string("\x00\x10\x00\x00", 4);  // 1 MiB
  EXPECT_FALSE(dec.feed(bytes));
  EXPECT_EQ(dec.error(), FrameError::TooLarge);
}

TEST(Framing, MaxSizeFrameIsAccepted) {
  v1::Envelope env;
  env.mutable_frame()->set_jpeg(std::string(1000, 'x'));
  const std::string f = roomcast::encodeFrame(env);
  FrameDecoder dec(f.size() - 4);
  ASSERT_TRUE(dec.feed(f));
  v1::Envelope out;
  ASSERT_EQ(dec.next(out), FrameDecoder::Status::Message);
  EXPECT_EQ(out.frame().jpeg().size(), 1000u);
  FrameDecoder small(f.size() - 5);
  EXPECT_FALSE(small.feed(f));
}

TEST(Framing, TruncatedStreamIsReported) {
  const std::string bytes = stream(3);
  FrameDecoder dec;
  ASSERT_TRUE(dec.feed(std::string_view(bytes).substr(0, bytes.size() - 3)));
  v1::Envelope env;
  int got = 0;
  while (dec.next(env) == FrameDecoder::Status::Message) ++got;
  EXPECT_EQ(got, 2);
  EXPECT_EQ(dec.finish(), FrameError::Truncated);
}

TEST(Framing, GarbageBodyIsUnparsable) {
  FrameDecoder dec;
  // Field 3 (track_report) as a length-delimited field claiming 100 bytes, with 6 present.
  std::string body = "\x1a\x64garbag";
  std::string frame = std::string("\x00\x00\x00", 3) + static_cast<char>(body.size()) + body;
  ASSERT_TRUE(dec.feed(frame));
  v1::Envelope env;
  EXPECT_EQ(dec.next(env), FrameDecoder::Status::Error);
  EXPECT_EQ(dec.error(), FrameError::Unparsable);
}

TEST(Framing, RandomGarbageNeverCrashes) {
  std::mt19937 rng(7);
  for (int trial = 0; trial < 2000; ++trial) {
    FrameDecoder dec(4096);
    std::string junk(1 + rng() % 300, '\0');
    for (auto& c : junk) c = static_cast<char>(rng());
    dec.feed(junk);
    v1::Envelope env;
    int guard = 0;
    while (dec.next(env) == FrameDecoder::Status::Message && ++guard < 1000) {
    }
    EXPECT_LE(dec.bufferedBytes(), junk.size());
  }
}

TEST(Framing, AppendRefusesOversizedEnvelope) {
  v1::Envelope env;
  env.mutable_frame()->set_jpeg(std::string(2000, 'x'));
  std::string out;
  EXPECT_FALSE(roomcast::appendFrame(env, out, 1000));
  EXPECT_TRUE(out.empty());
}
