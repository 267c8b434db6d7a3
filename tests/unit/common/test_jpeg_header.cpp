// readJpegHeader / checkJpegSize: the size of a JPEG read from its markers (what OpenCV's
// encoder writes, grey and colour, baseline and progressive), crafted headers declaring huge
// sizes, and every truncation and corruption of a real image refused with a reason, never read
// beyond the bytes given. decodeJpeg refuses what the header check refuses.
#include <string>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "roomcast/common/image_codec.hpp"
#include "roomcast/common/jpeg_header.hpp"

using namespace roomcast;

namespace {

std::string encode(const cv::Mat& img, std::vector<int> params = {}) {
  std::vector<std::uint8_t> buf;
  EXPECT_TRUE(cv::imencode(".jpg", img, buf, params));
  return std::string(buf.begin(), buf.end());
}

cv::Mat pattern(int w, int h, int type) {
  cv::Mat m(h, w, type);
  cv::randu(m, 0, 255);
  return m;
}

// SOI, an APP0, a baseline frame header declaring width x height (1 component), DQT-less scan
// header and a few bytes of "entropy-coded data": what an attacker sends.
std::string craftedJpeg(int width, int height, unsigned char sof = 0xC0) {
  std::string j = "\xFF\xD8";
  j += std::string("\xFF\xE0\x00\x10JFIF\x00\x01\x01\x00\x00\x01\x00\x01\x00\x00", 18);
  j += std::string("\xFF", 1) + static_cast<char>(sof);
  j += std::string("\x00\x0B\x08", 3);
  j += static_cast<char>(height >> 8);
  j += static_cast<char>(height & 0xFF);
  j += static_cast<char>(width >> 8);
  j += static_cast<char>(width & 0xFF);
  j += std::string("\x01\x01\x11\x00", 4);
  j += std::string("\xFF\xDA\x00\x08\x01\x01\x00\x00\x3F\x00", 10);
  j += std::string(64, '\x55');
  j += "\xFF\xD9";
  return j;
}

}  // namespace

TEST(JpegHeader, ReadsTheSizeOpenCvWrote) {
  struct Case {
    int w, h, type, components;
    std::vector<int> params;
    unsigned sof;
  };
  for (const Case& c : {Case{640, 480, CV_8UC3, 3, {}, 0xC0}, Case{37, 5, CV_8UC1, 1, {}, 0xC0},
                        Case{1, 1, CV_8UC3, 3, {}, 0xC0},
                        Case{321, 123, CV_8UC3, 3, {cv::IMWRITE_JPEG_PROGRESSIVE, 1}, 0xC2}}) {
    const std::string bytes = encode(pattern(c.w, c.h, c.type), c.params);
    const JpegHeaderResult r = readJpegHeader(bytes);
    ASSERT_TRUE(r.ok) << r.error;
    EXPECT_EQ(r.header.width_px, c.w);
    EXPECT_EQ(r.header.height_px, c.h);
    EXPECT_EQ(r.header.components, c.components);
    EXPECT_EQ(r.header.precision_bits, 8);
    EXPECT_EQ(r.header.sof, c.sof);
    EXPECT_GT(r.header.sos_offset, 0u);
    EXPECT_LT(r.header.sos_offset, bytes.size());
    EXPECT_EQ(checkJpegSize(bytes, c.w, c.h, static_cast<std::uint64_t>(c.w) * c.h), "");
  }
}

TEST(JpegHeader, ACraftedHugeHeaderIsReadWithoutDecoding) {
  const std::string j = craftedJpeg(60000, 60000);
  const JpegHeaderResult r = readJpegHeader(j);
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_EQ(r.header.width_px, 60000);
  EXPECT_EQ(r.header.height_px, 60000);
  EXPECT_EQ(r.header.pixels(), 3'600'000'000ull);
  EXPECT_NE(checkJpegSize(j, 640, 480, 0).find("60000x60000, larger than 640x480"),
            std::string::npos);
  EXPECT_NE(checkJpegSize(j, 0, 0, kDefaultMaxImagePixels).find("more than the maximum"),
            std::string::npos);
  EXPECT_EQ(checkJpegSize(j, 0, 0, 0), "");  // no limit given
  // decodeJpeg refuses it by its header, with the reason.
  std::string why;
  EXPECT_TRUE(decodeJpeg(j, kDefaultMaxImagePixels, &why).empty());
  EXPECT_NE(why.find("60000x60000"), std::string::npos) << why;
  // A progressive one too (its decoder keeps every coefficient of the image).
  EXPECT_EQ(readJpegHeader(craftedJpeg(65535, 65535, 0xC2)).header.width_px, 65535);
}

TEST(JpegHeader, EveryTruncationOfARealImageIsRefusedOrReadsTheSameSize) {
  const std::string bytes = encode(pattern(64, 48, CV_8UC3));
  const std::size_t sos = readJpegHeader(bytes).header.sos_offset;
  for (std::size_t n = 0; n < bytes.size(); ++n) {
    const JpegHeaderResult r = readJpegHeader(std::string_view(bytes.data(), n));
    if (n <= sos + 3) {
      EXPECT_FALSE(r.ok) << n;
      EXPECT_FALSE(r.error.empty()) << n;
    } else {
      ASSERT_TRUE(r.ok) << n << ": " << r.error;  // the header is whole: the size is known
      EXPECT_EQ(r.header.width_px, 64);
      EXPECT_EQ(r.header.height_px, 48);
    }
  }
}

TEST(JpegHeader, MalformedHeadersAreRefusedWithAReason) {
  auto refused = [](const std::string& bytes, const char* why) {
    const JpegHeaderResult r = readJpegHeader(bytes);
    EXPECT_FALSE(r.ok) << why;
    EXPECT_NE(r.error.find(why), std::string::npos) << r.error;
  };
  refused("", "no SOI");
  refused("\x89PNG\r\n\x1a\n", "no SOI");
  refused(std::string("\xFF\xD8\xFF\xD9", 4), "end of image");
  refused(std::string("\xFF\xD8\xFF\xD8\x00\x00", 6), "second SOI");
  refused(std::string("\xFF\xD8\xFF\xE0\x00\x01", 6), "has length 1");
  refused(std::string("\xFF\xD8\xFF\xE0\xFF\xFF\x00\x00", 8), "truncated segment 0xE0");
  refused(std::string("\xFF\xD8\xFF\xDA\x00\x08\x01\x01\x00\x00\x3F\x00", 12), "before a frame");
  refused(craftedJpeg(0, 480), "size 0x480");  // height from a DNL marker: unknown size
  refused(craftedJpeg(640, 0), "size 640x0");
  std::string two = craftedJpeg(64, 64);
  const std::size_t sof = two.find("\xFF\xC0");
  two.insert(sof, two.substr(sof, 13));
  refused(two, "second frame header");
  std::string comps = craftedJpeg(64, 64);
  comps[comps.find("\xFF\xC0") + 9] = 9;  // 9 components in a segment sized for one
  refused(comps, "9 components");
  std::string len = craftedJpeg(64, 64);
  len[len.find("\xFF\xC0") + 3] = 14;  // length 14 for one component
  refused(len, "length 14 for 1 components");
  std::string precision = craftedJpeg(64, 64);
  precision[precision.find("\xFF\xC0") + 4] = 3;
  refused(precision, "precision 3 bits");
}

TEST(JpegHeader, BytesBetweenSegmentsAreSkippedAsLibjpegDoes) {
  // libjpeg warns about "extraneous bytes before marker" and decodes on: so does the reader.
  const std::string bytes = encode(pattern(40, 30, CV_8UC3));
  std::string padded = bytes;
  const std::size_t at = padded.find("\xFF\xDB");  // before the first DQT
  padded.insert(at, std::string("\x12\x34\xFF\xFF\x00\x56", 6));
  const JpegHeaderResult r = readJpegHeader(padded);
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_EQ(r.header.width_px, 40);
  const cv::Mat decoded = decodeJpeg(padded);
  ASSERT_FALSE(decoded.empty());
  EXPECT_EQ(decoded.cols, r.header.width_px);
  EXPECT_EQ(decoded.rows, r.header.height_px);
}

// OpenCV's imdecode picks its decoder by signature: bytes that start FF D8 but not FF D8 FF
// are not its JPEG, and with "DICM" at byte 128 they went to GDCM, which asserted and aborted
// the process (found by fuzz_jpeg_header). The reader refuses them, so decodeJpeg never hands
// them over; a real JPEG that also carries "DICM" at byte 128 decodes as the JPEG it is.
TEST(JpegHeader, BytesOpenCvWouldTakeForAnotherFormatAreRefused) {
  std::string dicomish = craftedJpeg(16, 12);
  dicomish[2] = '\xA5';  // garbage after SOI, which libjpeg would skip
  dicomish.insert(4, std::string(140, 'M'));
  dicomish.replace(128, 4, "DICM");
  const JpegHeaderResult r = readJpegHeader(dicomish);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.error.find("no marker after SOI"), std::string::npos) << r.error;
  std::string why;
  EXPECT_TRUE(decodeJpeg(dicomish, kDefaultMaxImagePixels, &why).empty());
  EXPECT_NE(why.find("no marker after SOI"), std::string::npos) << why;

  std::string real = encode(pattern(16, 12, CV_8UC3));
  std::string comment("\xFF\xFE\x00\xA0", 4);  // a COM segment of 158 bytes
  comment += std::string(158, 'c');
  real.insert(2, comment);
  real.replace(128, 4, "DICM");
  ASSERT_TRUE(readJpegHeader(real).ok) << readJpegHeader(real).error;
  const cv::Mat decoded = decodeJpeg(real);
  EXPECT_EQ(decoded.size(), cv::Size(16, 12));
}
