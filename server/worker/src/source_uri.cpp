#include "roomcast/worker/source_uri.hpp"

#include <charconv>
#include <cmath>
#include <cstdlib>

namespace roomcast::worker {

std::optional<SourceUri> SourceUri::parse(const std::string& text, std::string& error) {
  SourceUri uri;
  uri.text_ = text;
  const auto colon = text.find(':');
  if (colon == std::string::npos || colon == 0) {
    error = "source '" + text + "' has no scheme (expected v4l2:, file: or synthetic:)";
    return std::nullopt;
  }
  uri.scheme_ = text.substr(0, colon);
  std::string rest = text.substr(colon + 1);
  const auto q = rest.find('?');
  uri.path_ = rest.substr(0, q);
  if (uri.path_.empty()) {
    error = "source '" + text + "' has an empty path";
    return std::nullopt;
  }
  if (q != std::string::npos) {
    std::string query = rest.substr(q + 1);
    std::size_t pos = 0;
    while (pos <= query.size()) {
      const auto amp = query.find('&', pos);
      const std::string item =
          query.substr(pos, amp == std::string::npos ? std::string::npos : amp - pos);
      if (!item.empty()) {
        const auto eq = item.find('=');
        if (eq == std::string::npos || eq == 0) {
          error = "source '" + text + "': parameter '" + item + "' is not key=value";
          return std::nullopt;
        }
        uri.params_[item.substr(0, eq)] = item.substr(eq + 1);
      }
      if (amp == std::string::npos) break;
      pos = amp + 1;
    }
  }
  return uri;
}

std::string SourceUri::getString(const std::string& key, const std::string& fallback) {
  used_.insert(key);
  const auto it = params_.find(key);
  return it == params_.end() ? fallback : it->second;
}

int SourceUri::getInt(const std::string& key, int fallback, int min_value, int max_value) {
  used_.insert(key);
  const auto it = params_.find(key);
  if (it == params_.end()) return fallback;
  int value = 0;
  const auto& s = it->second;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), value);
  if (ec != std::errc() || end != s.data() + s.size() || value < min_value || value > max_value) {
    errors_.push_back(key + "=" + s + " (expected an integer in [" + std::to_string(min_value) +
                      ", " + std::to_string(max_value) + "])");
    return fallback;
  }
  return value;
}

double SourceUri::getDouble(const std::string& key, double fallback, double min_value,
                            double max_value) {
  used_.insert(key);
  const auto it = params_.find(key);
  if (it == params_.end()) return fallback;
  const auto& s = it->second;
  char* end = nullptr;
  const double value = std::strtod(s.c_str(), &end);
  if (s.empty() || end != s.c_str() + s.size() || !std::isfinite(value) || value < min_value ||
      value > max_value) {
    errors_.push_back(key + "=" + s + " (expected a number in [" + std::to_string(min_value) +
                      ", " + std::to_string(max_value) + "])");
    return fallback;
  }
  return value;
}

bool SourceUri::getBool(const std::string& key, bool fallback) {
  used_.insert(key);
  const auto it = params_.find(key);
  if (it == params_.end()) return fallback;
  const auto& s = it->second;
  if (s == "1" || s == "true" || s == "yes" || s == "on") return true;
  if (s == "0" || s == "false" || s == "no" || s == "off") return false;
  errors_.push_back(key + "=" + s + " (expected 0 or 1)");
  return fallback;
}

std::string SourceUri::finish() {
  for (const auto& [key, value] : params_) {
    if (!used_.count(key)) errors_.push_back("unknown parameter '" + key + "'");
  }
  std::string all;
  for (const auto& e : errors_) {
    if (!all.empty()) all += "; ";
    all += e;
  }
  return all.empty() ? all : "source '" + text_ + "': " + all;
}

}  // namespace roomcast::worker
