#include <gtest/gtest.h>

#include <cmath>

#include <memory>
#include <string>
#include <vector>

#include "roomcast/http/frame_hub.hpp"

using roomcast::http::Frame;
using roomcast::http::FrameHub;

namespace {
std::shared_ptr<const std::string> bytes(const std::string& s) {
  return std::make_shared<const std::string>(s);
}
}  // namespace

TEST(FrameHub, KeepsOnlyTheLatestFrameWhenNobodyWatches) {
  FrameHub hub;
  EXPECT_FALSE(hub.latest("programme"));
  hub.publish("programme", bytes("one"), 100);
  hub.publish("programme", bytes("two"), 200);
  const auto latest = hub.latest("programme");
  ASSERT_TRUE(latest);
  EXPECT_EQ(*latest->jpeg, "two");
  EXPECT_EQ(latest->capture_time_us, 200);
  EXPECT_EQ(latest->sequence, 2u);
  EXPECT_EQ(hub.consumers("programme"), 0);
  EXPECT_FALSE(hub.wanted("programme"));
}

TEST(FrameHub, ConsumersShareTheSameBytesAndAreCounted) {
  FrameHub hub;
  std::vector<std::pair<std::string, int>> changes;
  hub.setConsumersObserver([&](const std::string& s, int n) { changes.emplace_back(s, n); });
  std::vector<Frame> a, b;
  auto sub_a = hub.subscribe("cam1", [&](const Frame& f) { a.push_back(f); });
  auto sub_b = hub.subscribe("cam1", [&](const Frame& f) { b.push_back(f); });
  EXPECT_EQ(hub.consumers("cam1"), 2);
  EXPECT_TRUE(hub.wanted("cam1"));
  auto jpeg = bytes("frame");
  hub.publish("cam1", jpeg, 5);
  hub.publish("cam2", bytes("other"), 6);
  ASSERT_EQ(a.size(), 1u);
  ASSERT_EQ(b.size(), 1u);
  EXPECT_EQ(a[0].jpeg.get(), jpeg.get());  // fanned out, not copied
  EXPECT_EQ(b[0].jpeg.get(), jpeg.get());
  sub_a.reset();
  hub.publish("cam1", bytes("again"), 7);
  EXPECT_EQ(a.size(), 1u);  // never called after its subscription is gone
  EXPECT_EQ(b.size(), 2u);
  sub_b.reset();
  EXPECT_EQ(hub.consumers("cam1"), 0);
  const std::vector<std::pair<std::string, int>> expected{
      {"cam1", 1}, {"cam1", 2}, {"cam1", 1}, {"cam1", 0}};
  EXPECT_EQ(changes, expected);
}

TEST(FrameHub, OldFramesAreFreedWhenConsumersOnlyKeepTheFreshest) {
  FrameHub hub;
  std::optional<Frame> slot;  // what a viewer keeps: the freshest frame
  auto sub = hub.subscribe("programme", [&](const Frame& f) { slot = f; });
  std::weak_ptr<const std::string> first;
  for (int i = 0; i < 100; ++i) {
    auto jpeg = std::make_shared<const std::string>(std::string(10000, static_cast<char>(i)));
    if (i == 0) first = jpeg;
    hub.publish("programme", jpeg, i);
  }
  EXPECT_TRUE(first.expired());
  EXPECT_EQ(slot->jpeg.use_count(), 2);  // the slot and the hub's latest
  const auto streams = hub.streams();
  ASSERT_EQ(streams.size(), 1u);
  EXPECT_EQ(streams[0].frames, 100u);
  EXPECT_EQ(streams[0].consumers, 1);
}

TEST(FrameHub, IgnoresEmptyFrames) {
  FrameHub hub;
  hub.publish("programme", nullptr, 1);
  hub.publish("programme", bytes(""), 2);
  EXPECT_FALSE(hub.latest("programme"));
}

#include "roomcast/http/series_history.hpp"

TEST(SeriesHistory, KeepsTheWindowAtTheRate) {
  roomcast::http::SeriesHistory history(60.0, 5.0);
  for (int i = 0; i < 30 * 90; ++i) {  // 90 s of 30 Hz samples
    history.add("cam1", 1'000'000 + i * 33'333LL, i % 2 ? 0.5 : 0.75);
  }
  // At most 5 Hz over 60 s; the oldest sample is within the window.
  EXPECT_LE(history.size("cam1"), 302u);
  EXPECT_GE(history.size("cam1"), 250u);  // every 7th 30 Hz sample is >= 200 ms on
  const auto json = history.toJson("cam1");
  EXPECT_GE(json.front()[0].get<std::int64_t>(), json.back()[0].get<std::int64_t>() - 60'000'000);
  history.add("cam2", 0, std::nan(""));
  EXPECT_TRUE(history.toJson("cam2")[0][1].is_null());
  EXPECT_TRUE(history.toJson("nothing").empty());
}
