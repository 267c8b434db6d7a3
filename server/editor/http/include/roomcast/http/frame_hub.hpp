#pragma once
// FrameHub: named streams of JPEG frames ("programme", "cam1", "cam1/thumbnail", ...) fanned
// out to any number of consumers (HTTP viewers, the recorder). A stream keeps only its latest
// frame; a frame is a reference-counted JPEG shared by every consumer, never copied. A
// consumer's listener is told of each new frame and keeps at most one pending frame itself
// (the freshest wins), so a slow consumer never slows the publisher and memory is bounded by
// (consumers x 2 + streams) frames whatever consumers do. The number of consumers per stream
// is what the editor turns into StreamControl for workers: no work without a consumer.
//
// Lifecycle: construct once; publish() and subscribe() from any thread. A Subscription is an
// RAII handle: once its destructor returns its listener is never called again (so a listener
// must not destroy its own Subscription). Listeners run on the publisher's thread and must
// be quick (post to an executor, swap a slot). The consumers-changed observer runs on the
// thread that subscribed or unsubscribed, outside the hub's lock.

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace roomcast::http {

inline constexpr const char* kProgrammeStream = "programme";
// The full-resolution stream of a camera and its thumbnail stream.
inline std::string cameraStream(const std::string& camera_id) {
  return camera_id;
}
inline std::string thumbnailStream(const std::string& camera_id) {
  return camera_id + "/thumbnail";
}

struct Frame {
  std::shared_ptr<const std::string> jpeg;  // shared by all consumers, never modified
  std::int64_t capture_time_us = 0;         // as published (editor wall time)
  std::int64_t publish_time_us = 0;         // monotonicUs() at publish()
  std::uint64_t sequence = 0;               // per stream, 1 for the first frame
};

struct StreamInfo {
  std::string name;
  int consumers = 0;
  std::uint64_t frames = 0;  // published so far (== sequence of the latest frame)
  std::uint64_t bytes = 0;
  std::int64_t latest_publish_time_us = 0;  // monotonic; 0 when nothing was published
};

class FrameHub {
  struct State;

 public:
  using Listener = std::function<void(const Frame&)>;
  using ConsumersObserver = std::function<void(const std::string& stream, int consumers)>;

  class Subscription {
   public:
    ~Subscription();
    Subscription(const Subscription&) = delete;
    Subscription& operator=(const Subscription&) = delete;
    const std::string& stream() const { return stream_; }

   private:
    friend class FrameHub;
    struct Entry;
    Subscription(std::shared_ptr<State> state, std::string stream, std::shared_ptr<Entry> entry);
    std::shared_ptr<State> state_;
    std::string stream_;
    std::shared_ptr<Entry> entry_;
  };

  FrameHub();
  ~FrameHub();
  FrameHub(const FrameHub&) = delete;
  FrameHub& operator=(const FrameHub&) = delete;

  // Makes `jpeg` the stream's latest frame and tells its consumers. Empty or null: ignored.
  void publish(const std::string& stream, std::shared_ptr<const std::string> jpeg,
               std::int64_t capture_time_us);
  std::optional<Frame> latest(const std::string& stream) const;

  // Registers a consumer of `stream` (which need not exist yet). The listener gets every
  // frame published from now on; it is not called with the current latest frame.
  std::unique_ptr<Subscription> subscribe(const std::string& stream, Listener listener);

  int consumers(const std::string& stream) const;
  bool wanted(const std::string& stream) const { return consumers(stream) > 0; }
  std::vector<StreamInfo> streams() const;  // every stream published or subscribed, by name

  // Called whenever a stream's consumer count changes. Set before the first subscribe().
  void setConsumersObserver(ConsumersObserver observer);

 private:
  std::shared_ptr<State> state_;
};

}  // namespace roomcast::http
