#pragma once
// A capture source URI: `scheme:path[?key=value&key=value]`, e.g.
// `v4l2:/dev/video0?width=640&height=480&fps=30&format=mjpeg`, `file:clip.avi?loop=1`,
// `synthetic:room.yaml?camera=cam1&seed=7`. Parsing is pure; every getter that converts a
// value records a readable error instead of throwing, so a source can report all of its bad
// parameters in one message. Not thread-safe (built and read by one thread at open time).

#include <cstdint>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

namespace roomcast::worker {

class SourceUri {
 public:
  // Returns nullopt (with `error` set) when the text has no `scheme:` or an empty path, or
  // a query item without `=`.
  static std::optional<SourceUri> parse(const std::string& text, std::string& error);

  const std::string& text() const { return text_; }
  const std::string& scheme() const { return scheme_; }
  const std::string& path() const { return path_; }
  bool has(const std::string& key) const { return params_.count(key) != 0; }

  // Typed getters: the default when the key is absent; on a bad value the default too,
  // and the problem is appended to errors().
  std::string getString(const std::string& key, const std::string& fallback);
  int getInt(const std::string& key, int fallback, int min_value, int max_value);
  double getDouble(const std::string& key, double fallback, double min_value, double max_value);
  bool getBool(const std::string& key, bool fallback);

  // Keys that no getter asked for are errors too (a typo must not be silently ignored).
  // Call after all getters; returns all problems joined, empty when none.
  std::string finish();
  const std::vector<std::string>& errors() const { return errors_; }

 private:
  std::string text_, scheme_, path_;
  std::map<std::string, std::string> params_;
  std::set<std::string> used_;
  std::vector<std::string> errors_;
};

}  // namespace roomcast::worker
