#include "roomcast/http/frame_hub.hpp"

#include <algorithm>
#include <mutex>

#include "roomcast/common/clock.hpp"

namespace roomcast::http {

// One consumer. `mutex` serialises calls of the listener with unsubscription, which is what
// makes "never called after ~Subscription() returns" true.
struct FrameHub::Subscription::Entry {
  std::mutex mutex;
  bool active = true;
  Listener listener;
};

struct FrameHub::State {
  struct Stream {
    std::optional<Frame> latest;
    std::vector<std::shared_ptr<Subscription::Entry>> consumers;
    std::uint64_t frames = 0;
    std::uint64_t bytes = 0;
  };
  mutable std::mutex mutex;
  std::map<std::string, Stream> streams;
  ConsumersObserver observer;

  void unsubscribe(const std::string& name, const std::shared_ptr<Subscription::Entry>& entry) {
    {
      // Waits for a listener call in progress on another thread, then disables the entry.
      std::lock_guard entry_lock(entry->mutex);
      entry->active = false;
    }
    int count = 0;
    ConsumersObserver notify;
    {
      std::lock_guard lock(mutex);
      auto& list = streams[name].consumers;
      list.erase(std::remove(list.begin(), list.end(), entry), list.end());
      count = static_cast<int>(list.size());
      notify = observer;
    }
    if (notify) notify(name, count);
  }
};

FrameHub::Subscription::Subscription(std::shared_ptr<State> state, std::string stream,
                                     std::shared_ptr<Entry> entry)
    : state_(std::move(state)), stream_(std::move(stream)), entry_(std::move(entry)) {}

FrameHub::Subscription::~Subscription() {
  state_->unsubscribe(stream_, entry_);
}

FrameHub::FrameHub() : state_(std::make_shared<State>()) {}
FrameHub::~FrameHub() = default;

void FrameHub::publish(const std::string& stream, std::shared_ptr<const std::string> jpeg,
                       std::int64_t capture_time_us) {
  if (!jpeg || jpeg->empty()) return;
  Frame frame;
  frame.jpeg = std::move(jpeg);
  frame.capture_time_us = capture_time_us;
  frame.publish_time_us = monotonicUs();
  std::vector<std::shared_ptr<Subscription::Entry>> consumers;
  {
    std::lock_guard lock(state_->mutex);
    auto& s = state_->streams[stream];
    frame.sequence = ++s.frames;
    s.bytes += frame.jpeg->size();
    s.latest = frame;
    consumers = s.consumers;
  }
  // Listeners run outside the hub's lock so a consumer can read the hub from its listener.
  for (const auto& entry : consumers) {
    std::lock_guard entry_lock(entry->mutex);
    if (entry->active) entry->listener(frame);
  }
}

std::optional<Frame> FrameHub::latest(const std::string& stream) const {
  std::lock_guard lock(state_->mutex);
  auto it = state_->streams.find(stream);
  if (it == state_->streams.end()) return std::nullopt;
  return it->second.latest;
}

std::unique_ptr<FrameHub::Subscription> FrameHub::subscribe(const std::string& stream,
                                                            Listener listener) {
  auto entry = std::make_shared<Subscription::Entry>();
  entry->listener = std::move(listener);
  int count = 0;
  ConsumersObserver notify;
  {
    std::lock_guard lock(state_->mutex);
    auto& list = state_->streams[stream].consumers;
    list.push_back(entry);
    count = static_cast<int>(list.size());
    notify = state_->observer;
  }
  if (notify) notify(stream, count);
  return std::unique_ptr<Subscription>(new Subscription(state_, stream, std::move(entry)));
}

int FrameHub::consumers(const std::string& stream) const {
  std::lock_guard lock(state_->mutex);
  auto it = state_->streams.find(stream);
  return it == state_->streams.end() ? 0 : static_cast<int>(it->second.consumers.size());
}

std::vector<StreamInfo> FrameHub::streams() const {
  std::lock_guard lock(state_->mutex);
  std::vector<StreamInfo> out;
  out.reserve(state_->streams.size());
  for (const auto& [name, s] : state_->streams) {
    StreamInfo info;
    info.name = name;
    info.consumers = static_cast<int>(s.consumers.size());
    info.frames = s.frames;
    info.bytes = s.bytes;
    info.latest_publish_time_us = s.latest ? s.latest->publish_time_us : 0;
    out.push_back(std::move(info));
  }
  return out;
}

void FrameHub::setConsumersObserver(ConsumersObserver observer) {
  std::lock_guard lock(state_->mutex);
  state_->observer = std::move(observer);
}

}  // namespace roomcast::http
