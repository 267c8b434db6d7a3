#include "roomcast/editor/connection_limit.hpp"

namespace roomcast::editor {

void ConnectionLimit::Slot::release() {
  std::call_once(released_, [this] {
    if (limit_) limit_->release(address_);
  });
}

std::shared_ptr<ConnectionLimit::Slot> ConnectionLimit::admit(const std::string& address,
                                                              Verdict* verdict) {
  Verdict v = Verdict::Admitted;
  {
    std::lock_guard lock(mutex_);
    auto it = per_address_.find(address);
    const std::size_t from_address = it == per_address_.end() ? 0 : it->second;
    if (from_address >= params_.max_per_address) {
      v = Verdict::OverAddress;
      ++stats_.refused_per_address;
    } else if (stats_.pending >= params_.max_total) {
      v = Verdict::OverTotal;
      ++stats_.refused_total;
    } else {
      ++per_address_[address];
      ++stats_.pending;
      ++stats_.admitted;
    }
  }
  if (verdict) *verdict = v;
  if (v != Verdict::Admitted) return nullptr;
  return std::make_shared<Slot>(shared_from_this(), address);
}

void ConnectionLimit::release(const std::string& address) {
  std::lock_guard lock(mutex_);
  auto it = per_address_.find(address);
  if (it == per_address_.end()) return;
  if (--it->second == 0) per_address_.erase(it);
  --stats_.pending;
}

ConnectionLimit::Stats ConnectionLimit::stats() const {
  std::lock_guard lock(mutex_);
  return stats_;
}

std::size_t ConnectionLimit::pendingFrom(const std::string& address) const {
  std::lock_guard lock(mutex_);
  auto it = per_address_.find(address);
  return it == per_address_.end() ? 0 : it->second;
}

}  // namespace roomcast::editor
