#pragma once
// Checked reading of YAML config files. Every mistake (unknown key, wrong type, missing
// required key, bad value) becomes a ConfigError naming the file, the line and the key
// path, e.g. "config/classroom.yaml:42: director.min_shot_s: expected a number, got 'two'".

#include <functional>
#include <memory>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>

namespace roomcast {

class ConfigError : public std::runtime_error {
 public:
  ConfigError(const std::string& file, int line, const std::string& key, const std::string& what);
  const std::string& file() const { return file_; }
  int line() const { return line_; }
  const std::string& key() const { return key_; }
  const std::string& problem() const { return problem_; }  // `what` without file, line, key

 private:
  std::string file_;
  int line_;
  std::string key_;
  std::string problem_;
};

// A view of one YAML map. Reads keys with types and defaults, remembers which keys were
// read, and finish() reports any key nobody read as unknown. Cheap to copy.
class YamlSection {
 public:
  YamlSection(YAML::Node node, std::string path, std::shared_ptr<const std::string> file);

  // Loads a file; throws ConfigError (line 0 for I/O, the parser's line for syntax errors).
  static YamlSection loadFile(const std::string& file);
  static YamlSection loadString(const std::string& text, const std::string& origin);

  bool has(const std::string& key) const;
  double getDouble(const std::string& key, double def) const;
  double getDouble(const std::string& key, double def, double min, double max) const;
  double requireDouble(const std::string& key, double min, double max) const;
  long getInt(const std::string& key, long def, long min, long max) const;
  bool getBool(const std::string& key, bool def) const;
  std::string getString(const std::string& key, const std::string& def) const;
  std::string requireString(const std::string& key) const;
  std::string getChoice(const std::string& key, const std::string& def,
                        const std::vector<std::string>& choices) const;
  std::vector<double> getDoubles(const std::string& key, std::vector<double> def,
                                 std::size_t size) const;  // size 0 = any
  std::vector<std::string> getStrings(const std::string& key) const;
  // host:port, e.g. "0.0.0.0:7700"
  std::pair<std::string, int> getEndpoint(const std::string& key, const std::string& def) const;

  // A nested map; an absent key yields an empty section (all defaults).
  YamlSection child(const std::string& key) const;
  // A sequence of maps.
  std::vector<YamlSection> list(const std::string& key) const;

  // Throws for the first key that was never read.
  void finish() const;

  [[noreturn]] void fail(const std::string& key, const std::string& what) const;
  int lineOf(const std::string& key) const;
  const std::string& file() const { return *file_; }
  const std::string& path() const { return path_; }
  std::string keyPath(const std::string& key) const;

 private:
  YAML::Node node(const std::string& key) const;

  YAML::Node node_;
  std::string path_;
  std::shared_ptr<const std::string> file_;
  std::shared_ptr<std::set<std::string>> used_;
};

}  // namespace roomcast
