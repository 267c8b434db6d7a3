#pragma once
// AviMjpegWriter: writes JPEG frames as they are (no decoding, no re-encoding) into an
// MJPEG AVI file (RIFF 'AVI ', one 'MJPG' video stream, an idx1 index), the format ffmpeg,
// VLC and every editor read. open() writes the headers with zero counts; each frame is one
// '00dc' chunk; close() writes the index, patches the sizes and counts, and fsyncs, so a
// closed file is complete and durable. A file that was never closed (the process died) has
// its frames but no index. Files stay below 1 GiB (plain AVI 1.0 limit): full() says when
// to start the next one.
// Lifecycle: open(), writeFrame()*, close() (also from the destructor; safe twice). One
// thread. Errors are returned as -errno; nothing is logged here.

#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

namespace roomcast::recording {

struct JpegSize {
  int width = 0;
  int height = 0;
};
// The image size from a JPEG's SOF marker; {0, 0} when the bytes are not a JPEG.
JpegSize jpegSize(const std::string& jpeg);

class AviMjpegWriter {
 public:
  AviMjpegWriter() = default;
  ~AviMjpegWriter();
  AviMjpegWriter(const AviMjpegWriter&) = delete;
  AviMjpegWriter& operator=(const AviMjpegWriter&) = delete;

  int open(const std::string& path, int width, int height, double fps);
  int writeFrame(const std::string& jpeg);
  int close();

  bool isOpen() const { return file_ != nullptr; }
  bool full() const { return movi_bytes_ > kMaxFileBytes; }
  std::uint32_t frames() const { return static_cast<std::uint32_t>(index_.size()); }
  std::uint64_t bytes() const { return movi_bytes_; }
  const std::string& path() const { return path_; }

  static constexpr std::uint64_t kMaxFileBytes = 1000ull * 1000ull * 1000ull;

 private:
  struct IndexEntry {
    std::uint32_t offset;  // from the 'movi' fourcc
    std::uint32_t size;
  };
  int writeAt(long offset, std::uint32_t value);

  std::FILE* file_ = nullptr;
  std::string path_;
  std::vector<IndexEntry> index_;
  std::uint64_t movi_bytes_ = 0;
  std::uint32_t max_chunk_ = 0;
  double fps_ = 30.0;
  long movi_list_size_pos_ = 0;
  long movi_fourcc_pos_ = 0;
};

}  // namespace roomcast::recording
