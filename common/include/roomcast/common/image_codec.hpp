#pragma once
// JPEG helpers shared by the worker (thumbnails, full frames) and the editor (programme).
#include <cstdint>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "roomcast/common/jpeg_header.hpp"

namespace roomcast {

// Encodes a BGR image as baseline JPEG. Returns an empty string on failure.
std::string encodeJpeg(const cv::Mat& bgr, int quality = 80);
// Decodes JPEG bytes to BGR. Returns an empty Mat when the bytes are not a JPEG image, when its
// header (readJpegHeader) declares more than `max_pixels`, or when the decoder fails (its
// exceptions, cv::Exception and std::bad_alloc, are caught); `why`, if given, says which.
cv::Mat decodeJpeg(const std::string& bytes, std::uint64_t max_pixels = kDefaultMaxImagePixels,
                   std::string* why = nullptr);
// Area-resized copy whose width is `width` (aspect kept); the image itself when narrower.
cv::Mat resizeToWidth(const cv::Mat& image, int width);

}  // namespace roomcast
