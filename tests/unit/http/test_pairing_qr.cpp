// GET /api/pairing/qr.svg, the dashboard's QR code of the pairing URL (editor.public_url +
// /handheld#code=CODE): its modules drawn into a picture and decoded again, it is
// the URL of the open window (read back by zbar's zbarimg, an independent decoder; Debian's
// OpenCV has no QR decoder); behind the token; 404 while pairing is closed or without a URL;
// the URL leaves the state with the code for a client that did not prove the token.
#include <gtest/gtest.h>

#include <unistd.h>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <regex>
#include <string>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "roomcast/http/qr_svg.hpp"
#include "roomcast/http/request_handler.hpp"

using namespace roomcast::http;

namespace {

const std::string kUrl = "https://lecture-pc.local:8080/handheld#code=123456";

struct Fixture {
  Fixture() {
    stats = std::make_shared<HttpStats>(2);
    RequestHandler::Options options;
    options.token = "s3cret-token";
    options.metrics_public = true;
    HttpCallbacks callbacks;
    callbacks.state = [this] {
      nlohmann::json pairing = {{"enabled", true}, {"open", open}, {"code", "123456"}};
      if (!url.empty()) pairing["url"] = url;
      return nlohmann::json{{"pairing", pairing}};
    };
    handler = std::make_unique<RequestHandler>(options, hub, stats, callbacks);
  }
  HttpReply get(const std::string& target, bool token = true) {
    HttpRequest r;
    r.method = "GET";
    r.target = target;
    r.peer_loopback = false;
    r.peer = "192.0.2.7:5000";
    if (token) r.authorization = "Bearer s3cret-token";
    return handler->handle(r);
  }
  FrameHub hub;
  std::shared_ptr<HttpStats> stats;
  std::unique_ptr<RequestHandler> handler;
  bool open = true;
  std::string url = kUrl;
};

// The SVG's dark modules ("Mx yh1v1h-1z" in a viewBox of n modules) drawn 8 px each into a
// PNG, then read by zbarimg as a phone's camera app would.
std::string decode(const std::string& svg) {
  std::smatch box;
  if (!std::regex_search(svg, box, std::regex("viewBox=\"0 0 (\\d+) (\\d+)\""))) return "?";
  const int n = std::stoi(box[1]), scale = 8;
  cv::Mat img(n * scale, n * scale, CV_8U, cv::Scalar(255));
  const std::regex module("M(\\d+) (\\d+)h1v1h-1z");
  for (auto it = std::sregex_iterator(svg.begin(), svg.end(), module); it != std::sregex_iterator();
       ++it)
    cv::rectangle(img,
                  cv::Rect(std::stoi((*it)[1]) * scale, std::stoi((*it)[2]) * scale, scale, scale),
                  cv::Scalar(0), cv::FILLED);
  const std::string png = (std::filesystem::temp_directory_path() /
                           ("pairing_qr_" + std::to_string(::getpid()) + ".png"))
                              .string();
  cv::imwrite(png, img);
  std::string out;
  if (FILE* p = ::popen(("zbarimg --quiet --raw " + png + " 2>/dev/null").c_str(), "r")) {
    char buf[512];
    while (std::fgets(buf, sizeof buf, p)) out += buf;
    ::pclose(p);
  }
  std::filesystem::remove(png);
  while (!out.empty() && (out.back() == '\n' || out.back() == '\r')) out.pop_back();
  return out;
}

bool haveZbar() {
  return std::system("command -v zbarimg >/dev/null 2>&1") == 0;
}

}  // namespace

TEST(PairingQr, TheCodeDecodesToThePairingUrlOfTheOpenWindow) {
  if (!haveZbar()) GTEST_SKIP() << "zbarimg (zbar-tools) is not installed";
  Fixture f;
  const auto r = f.get("/api/pairing/qr.svg?code=123456");
  ASSERT_EQ(r.status, 200) << r.body;
  EXPECT_EQ(r.content_type, "image/svg+xml");
  EXPECT_EQ(decode(r.body), kUrl);
}

TEST(PairingQr, BehindTheTokenAndOnlyWhileAWindowIsOpenWithAUrl) {
  Fixture f;
  EXPECT_EQ(f.get("/api/pairing/qr.svg", false).status, 401);
  f.open = false;
  EXPECT_EQ(f.get("/api/pairing/qr.svg").status, 404);
  f.open = true;
  f.url.clear();
  const auto no_url = f.get("/api/pairing/qr.svg");
  EXPECT_EQ(no_url.status, 404);
  EXPECT_NE(no_url.body.find("editor.public_url"), std::string::npos);
}

TEST(PairingQr, TheUrlLeavesTheStateWithTheCodeWithoutTheToken) {
  Fixture f;
  EXPECT_EQ(f.handler->stateDocument(true)["pairing"]["url"], kUrl);
  const auto state = f.handler->stateDocument(false);
  EXPECT_FALSE(state["pairing"].contains("url"));
  EXPECT_FALSE(state["pairing"].contains("code"));
}

TEST(PairingQr, ATextTooLongForAQrCodeGivesNoImage) {
  EXPECT_TRUE(qrSvg(std::string(8000, 'x')).empty());
  EXPECT_FALSE(qrSvg(kUrl).empty());
}
