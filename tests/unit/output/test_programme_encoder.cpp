#include <gtest/gtest.h>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "roomcast/common/image_codec.hpp"
#include "roomcast/output/h264_encoder.hpp"
#include "roomcast/output/programme_encoder.hpp"

extern "C" {
#include <libavcodec/avcodec.h>
}

using namespace roomcast::output;

namespace {

cv::Mat testImage(int width, int height, int value) {
  cv::Mat image(height, width, CV_8UC3, cv::Scalar(value, 255 - value, 128));
  cv::circle(image, {width / 2 + value % 40, height / 2}, height / 4, cv::Scalar(255, 255, 255),
             -1);
  return image;
}

std::shared_ptr<const std::string> jpegOf(const cv::Mat& image) {
  return std::make_shared<const std::string>(roomcast::encodeJpeg(image, 90));
}

// Collects what the encoder hands its sinks.
struct CollectSink : PacketSink {
  std::vector<StreamInfo> streams;
  std::vector<std::shared_ptr<const EncodedPacket>> packets;
  void onStream(const StreamInfo& info) override { streams.push_back(info); }
  void onPacket(const std::shared_ptr<const EncodedPacket>& p) override { packets.push_back(p); }
};

// Decodes Annex B packets with libavcodec's H.264 decoder: sizes and pictures out.
struct Decoder {
  AVCodecContext* ctx = nullptr;
  AVPacket* pkt = av_packet_alloc();
  AVFrame* frame = av_frame_alloc();
  std::vector<std::pair<int, int>> sizes;
  std::vector<cv::Mat> luma;
  Decoder() {
    const AVCodec* c = avcodec_find_decoder(AV_CODEC_ID_H264);
    ctx = avcodec_alloc_context3(c);
    avcodec_open2(ctx, c, nullptr);
  }
  ~Decoder() {
    avcodec_free_context(&ctx);
    av_packet_free(&pkt);
    av_frame_free(&frame);
  }
  void feed(const std::string& data) {
    pkt->data = reinterpret_cast<std::uint8_t*>(const_cast<char*>(data.data()));
    pkt->size = static_cast<int>(data.size());
    ASSERT_GE(avcodec_send_packet(ctx, pkt), 0);
    while (avcodec_receive_frame(ctx, frame) == 0) {
      sizes.emplace_back(frame->width, frame->height);
      luma.push_back(cv::Mat(frame->height, frame->width, CV_8UC1, frame->data[0],
                             static_cast<std::size_t>(frame->linesize[0]))
                         .clone());
    }
  }
};

ProgrammeEncoder::Options options(int width = 0, int height = 0) {
  ProgrammeEncoder::Options o;
  o.fps = 30;
  o.h264.width_px = width;
  o.h264.height_px = height;
  o.h264.preset = "ultrafast";
  o.h264.keyint_s = 1.0;
  return o;
}

}  // namespace

TEST(H264Encoder, MakesDecodableH264WithKeyFramesAtTheInterval) {
  H264Encoder enc;
  H264Encoder::Params p;
  p.width = 320;
  p.height = 240;
  p.fps = 30;
  p.keyint_s = 1.0;
  p.preset = "ultrafast";
  ASSERT_EQ(enc.open(p), "");
  EXPECT_FALSE(enc.info().extradata.empty());  // SPS/PPS for FLV/MP4 muxers
  std::vector<EncodedPacket> packets;
  for (int i = 0; i < 75; ++i) ASSERT_EQ(enc.encode(testImage(320, 240, i), i, false, packets), "");
  // Zero latency: one packet per frame, in order, no B-frames (pts == dts).
  ASSERT_EQ(packets.size(), 75u);
  std::vector<std::int64_t> keys;
  for (std::size_t i = 0; i < packets.size(); ++i) {
    EXPECT_EQ(packets[i].pts, static_cast<std::int64_t>(i));
    EXPECT_EQ(packets[i].dts, packets[i].pts);
    if (packets[i].key) keys.push_back(packets[i].pts);
  }
  EXPECT_EQ(keys, (std::vector<std::int64_t>{0, 30, 60}));
  Decoder d;
  for (const auto& pk : packets) d.feed(pk.data);
  EXPECT_EQ(d.sizes.size(), 75u);
  EXPECT_EQ(d.sizes.front(), std::make_pair(320, 240));
}

TEST(H264Encoder, KeyFrameOnRequestAndConstrainedBaseline) {
  H264Encoder enc;
  H264Encoder::Params p;
  p.width = 160;
  p.height = 120;
  p.profile = "baseline";
  p.preset = "ultrafast";
  ASSERT_EQ(enc.open(p), "");
  std::vector<EncodedPacket> packets;
  for (int i = 0; i < 10; ++i)
    ASSERT_EQ(enc.encode(testImage(160, 120, i), i, i == 7, packets), "");
  ASSERT_EQ(packets.size(), 10u);
  EXPECT_TRUE(packets[7].key);
  EXPECT_FALSE(packets[6].key);
  // The SPS's profile_idc (the byte after the NAL header 0x67): 66 = baseline, with
  // constraint_set1 (constrained baseline, what WebRTC decoders take).
  const std::string& sps = enc.info().extradata;
  const auto at = sps.find('\x67');
  ASSERT_NE(at, std::string::npos);
  EXPECT_EQ(static_cast<unsigned char>(sps[at + 1]), 66);
  EXPECT_TRUE(static_cast<unsigned char>(sps[at + 2]) & 0x40);
}

TEST(H264Encoder, RefusesOddSizes) {
  H264Encoder enc;
  H264Encoder::Params p;
  p.width = 321;
  EXPECT_NE(enc.open(p), "");
  EXPECT_FALSE(enc.isOpen());
}

TEST(FramePacer, SkipsTicksItMissedInsteadOfCatchingUp) {
  FramePacer pacer(1'000'000, 10.0);  // 100 ms period
  EXPECT_EQ(pacer.dueUs(), 1'000'000);
  EXPECT_EQ(pacer.catchUp(1'000'500), 0u);  // on time
  pacer.next();
  EXPECT_EQ(pacer.dueUs(), 1'100'000);
  EXPECT_EQ(pacer.catchUp(1'150'000), 0u);  // late, but within its own period
  pacer.next();
  // 350 ms late: ticks 2, 3 and 4 are gone; the current one (5) is served next.
  EXPECT_EQ(pacer.catchUp(1'550'000), 3u);
  EXPECT_EQ(pacer.tick(), 5);
  pacer.next();
  EXPECT_EQ(pacer.dueUs(), 1'600'000);
}

TEST(ProgrammeEncoder, RepeatsTheLastFrameAcrossAGapAtTheConstantRate) {
  ProgrammeEncoder enc(options());
  CollectSink sink;
  enc.addSink(&sink);
  enc.encodeTick(0, 0);  // nothing offered yet: nothing out
  EXPECT_TRUE(sink.packets.empty());
  enc.offer(jpegOf(testImage(320, 240, 10)), nullptr, 999'990'000);
  for (int t = 1; t <= 5; ++t) enc.encodeTick(t, 1'000'000'000);  // one frame, five ticks
  ASSERT_EQ(sink.streams.size(), 1u);
  EXPECT_EQ(sink.streams[0].width, 320);
  ASSERT_EQ(sink.packets.size(), 5u);
  EXPECT_NE(sink.packets[0]->capture_time_us, 0);
  for (int i = 1; i < 5; ++i) EXPECT_EQ(sink.packets[i]->capture_time_us, 0);  // repeats
  const auto s = enc.stats();
  EXPECT_EQ(s.frames_encoded, 5u);
  EXPECT_EQ(s.frames_repeated, 4u);
  EXPECT_EQ(s.width, 320);
  EXPECT_GT(s.bytes, 0u);
  EXPECT_GE(s.latency_ms_p99, 10.0);  // wall 1e9 us - capture 999'990'000 us = 10 ms + encode
}

TEST(ProgrammeEncoder, FreshestFrameWinsAndPixelsAreNotDecodedAgain) {
  ProgrammeEncoder enc(options());
  CollectSink sink;
  enc.addSink(&sink);
  enc.offer(jpegOf(testImage(320, 240, 10)), nullptr, 1);
  // Pixels given with the frame are used as they are (the JPEG is not even valid here).
  const cv::Mat white(240, 320, CV_8UC3, cv::Scalar::all(255));
  enc.offer(std::make_shared<const std::string>("not a jpeg"),
            std::make_shared<const cv::Mat>(white), 2);
  enc.encodeTick(0, 0);
  const auto s = enc.stats();
  EXPECT_EQ(s.frames_in, 2u);
  EXPECT_EQ(s.frames_replaced, 1u);
  EXPECT_EQ(s.errors, 0u);
  ASSERT_EQ(sink.packets.size(), 1u);
  EXPECT_EQ(sink.packets[0]->capture_time_us, 2);
  Decoder d;
  d.feed(sink.packets[0]->data);
  ASSERT_EQ(d.luma.size(), 1u);
  EXPECT_GT(cv::mean(d.luma[0])[0], 230);  // the white frame, not the JPEG's
}

TEST(ProgrammeEncoder, ScalesAFrameOfAnotherSizeIntoTheOutput) {
  ProgrammeEncoder enc(options(320, 240));
  CollectSink sink;
  enc.addSink(&sink);
  enc.offer(jpegOf(testImage(320, 240, 10)), nullptr, 1);
  enc.encodeTick(0, 0);
  // A cut to a camera of another size (and aspect): fitted, the stream keeps its size.
  enc.offer(nullptr,
            std::make_shared<const cv::Mat>(cv::Mat(720, 1280, CV_8UC3, cv::Scalar::all(255))), 2);
  enc.encodeTick(1, 0);
  ASSERT_EQ(sink.streams.size(), 1u);
  ASSERT_EQ(sink.packets.size(), 2u);
  EXPECT_EQ(enc.stats().frames_scaled, 1u);
  Decoder d;
  for (const auto& p : sink.packets) d.feed(p->data);
  ASSERT_EQ(d.luma.size(), 2u);
  EXPECT_EQ(d.sizes[1], std::make_pair(320, 240));
  // 16:9 into 4:3: white band in the middle, black bars above and below.
  EXPECT_GT(d.luma[1].at<std::uint8_t>(120, 160), 200);
  EXPECT_LT(d.luma[1].at<std::uint8_t>(5, 160), 40);
}

TEST(ProgrammeEncoder, UndecodableFrameIsCountedAndTheLastOneRepeats) {
  ProgrammeEncoder enc(options());
  CollectSink sink;
  enc.addSink(&sink);
  enc.offer(jpegOf(testImage(320, 240, 10)), nullptr, 1);
  enc.encodeTick(0, 0);
  enc.offer(std::make_shared<const std::string>("\xff\xd8 garbage"), nullptr, 2);
  enc.encodeTick(1, 0);
  const auto s = enc.stats();
  EXPECT_EQ(s.errors, 1u);
  EXPECT_NE(s.last_error.find("did not decode"), std::string::npos);
  EXPECT_EQ(sink.packets.size(), 2u);
  EXPECT_EQ(s.frames_repeated, 1u);
}

TEST(ProgrammeEncoder, OutputSizeFromTheFirstFrameRoundedToEven) {
  ProgrammeEncoder enc(options());
  CollectSink sink;
  enc.addSink(&sink);
  enc.offer(nullptr, std::make_shared<const cv::Mat>(testImage(321, 241, 3)), 1);
  enc.encodeTick(0, 0);
  ASSERT_EQ(sink.streams.size(), 1u);
  EXPECT_EQ(sink.streams[0].width, 320);
  EXPECT_EQ(sink.streams[0].height, 240);
  EXPECT_EQ(sink.packets.size(), 1u);
}
