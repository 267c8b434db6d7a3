#include <gtest/gtest.h>

#include "roomcast/output/muxer.hpp"

using roomcast::output::formatForUrl;
using roomcast::output::redactUrl;

TEST(RedactUrl, HidesStreamKeysPasswordsAndQueryValues) {
  EXPECT_EQ(redactUrl("rtmp://stream.example.org/live/s3cr3t-key"),
            "rtmp://stream.example.org/live/***");
  EXPECT_EQ(redactUrl("rtmp://host:1935/live/a/b"), "rtmp://host:1935/live/***");
  EXPECT_EQ(redactUrl("rtmp://host/live"), "rtmp://host/live");
  EXPECT_EQ(redactUrl("rtsp://pub:hunter2@mediamtx:8554/room1"),
            "rtsp://pub:***@mediamtx:8554/room1");
  EXPECT_EQ(redactUrl("rtsp://token@h/x"), "rtsp://***@h/x");
  EXPECT_EQ(
      redactUrl("srt://h:8890?streamid=publish:room1:user:pass&mode=caller&passphrase=abcdefghij"),
      "srt://h:8890?streamid=***&mode=caller&passphrase=***");
  EXPECT_EQ(redactUrl("rtmp://h/app/key?token=abc"), "rtmp://h/app/***?token=***");
}

TEST(RedactUrl, NothingSecretLeftInAnyForm) {
  for (const char* url : {"rtmp://u:SECRET@h/app/SECRET", "rtsp://publisher:SECRET@h/p?pw=SECRET",
                          "srt://h:1?passphrase=SECRET&streamid=SECRET"})
    EXPECT_EQ(redactUrl(url).find("SECRET"), std::string::npos) << redactUrl(url);
}

TEST(FormatForUrl, MuxerByScheme) {
  EXPECT_EQ(formatForUrl("rtmp://h/a/k"), "flv");
  EXPECT_EQ(formatForUrl("rtmps://h/a/k"), "flv");
  EXPECT_EQ(formatForUrl("rtsp://h/p"), "rtsp");
  EXPECT_EQ(formatForUrl("srt://h:1"), "mpegts");
  EXPECT_EQ(formatForUrl("http://h/"), "");
}
