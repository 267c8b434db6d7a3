#include <gtest/gtest.h>

#include "roomcast/http/prometheus_text.hpp"

using roomcast::http::Histogram;
using roomcast::http::PrometheusText;

TEST(PrometheusText, OneHelpAndTypePerFamilyAndEscapedLabels) {
  PrometheusText text;
  text.counter("roomcast_frames_total", "frames", 3, {{"camera", "cam1"}});
  text.counter("roomcast_frames_total", "frames", 4.5, {{"camera", "a\"b\\c\nd"}});
  text.gauge("roomcast_viewers", "viewers", 2);
  const std::string expected =
      "# HELP roomcast_frames_total frames\n"
      "# TYPE roomcast_frames_total counter\n"
      "roomcast_frames_total{camera=\"cam1\"} 3\n"
      "roomcast_frames_total{camera=\"a\\\"b\\\\c\\nd\"} 4.5\n"
      "# HELP roomcast_viewers viewers\n"
      "# TYPE roomcast_viewers gauge\n"
      "roomcast_viewers 2\n";
  EXPECT_EQ(text.str(), expected);
}

TEST(PrometheusText, RejectsInvalidNames) {
  PrometheusText text;
  text.gauge("2bad", "x", 1);
  text.gauge("bad-name", "x", 1);
  EXPECT_EQ(text.str(), "");
  EXPECT_TRUE(PrometheusText::validName("roomcast_ok:sub_1"));
}

TEST(PrometheusText, HistogramIsCumulativeWithInfAndCount) {
  Histogram h({0.01, 0.1, 1.0});
  for (double v : {0.0078125, 0.0625, 0.0625, 0.5, 4.0}) h.observe(v);
  PrometheusText text;
  text.histogram("roomcast_latency_seconds", "latency", h.snapshot(), {{"stage", "out"}});
  const std::string& s = text.str();
  EXPECT_NE(s.find("# TYPE roomcast_latency_seconds histogram\n"), std::string::npos);
  EXPECT_NE(s.find("roomcast_latency_seconds_bucket{stage=\"out\",le=\"0.01\"} 1\n"),
            std::string::npos);
  EXPECT_NE(s.find("roomcast_latency_seconds_bucket{stage=\"out\",le=\"0.1\"} 3\n"),
            std::string::npos);
  EXPECT_NE(s.find("roomcast_latency_seconds_bucket{stage=\"out\",le=\"1\"} 4\n"),
            std::string::npos);
  EXPECT_NE(s.find("roomcast_latency_seconds_bucket{stage=\"out\",le=\"+Inf\"} 5\n"),
            std::string::npos);
  EXPECT_NE(s.find("roomcast_latency_seconds_sum{stage=\"out\"} 4.6328125\n"), std::string::npos);
  EXPECT_NE(s.find("roomcast_latency_seconds_count{stage=\"out\"} 5\n"), std::string::npos);
}

TEST(PrometheusText, FormatsSpecialValues) {
  EXPECT_EQ(PrometheusText::formatValue(1e300 * 1e10), "+Inf");
  EXPECT_EQ(PrometheusText::formatValue(12), "12");
  EXPECT_EQ(PrometheusText::formatValue(0.25), "0.25");
}
