#include "roomcast/common/yaml_reader.hpp"

#include <cmath>
#include <fstream>
#include <sstream>

namespace roomcast {

ConfigError::ConfigError(const std::string& file, int line, const std::string& key,
                         const std::string& what)
    : std::runtime_error(file + ":" + std::to_string(line) + ": " +
                         (key.empty() ? std::string() : key + ": ") + what),
      file_(file),
      line_(line),
      key_(key),
      problem_(what) {}

YamlSection::YamlSection(YAML::Node node, std::string path, std::shared_ptr<const std::string> file)
    : node_(std::move(node)),
      path_(std::move(path)),
      file_(std::move(file)),
      used_(std::make_shared<std::set<std::string>>()) {}

YamlSection YamlSection::loadFile(const std::string& file) {
  std::ifstream in(file);
  if (!in) throw ConfigError(file, 0, "", "cannot open file");
  std::stringstream ss;
  ss << in.rdbuf();
  return loadString(ss.str(), file);
}

YamlSection YamlSection::loadString(const std::string& text, const std::string& origin) {
  auto file = std::make_shared<const std::string>(origin);
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw ConfigError(origin, e.mark.line + 1, "", "YAML syntax error: " + e.msg);
  }
  if (root.IsNull()) root = YAML::Node(YAML::NodeType::Map);
  if (!root.IsMap())
    throw ConfigError(origin, root.Mark().line + 1, "", "expected a map at top level");
  return YamlSection(root, "", file);
}

std::string YamlSection::keyPath(const std::string& key) const {
  return path_.empty() ? key : path_ + "." + key;
}

int YamlSection::lineOf(const std::string& key) const {
  if (!node_.IsMap()) return node_.Mark().line + 1;
  for (auto it = node_.begin(); it != node_.end(); ++it) {
    if (it->first.IsScalar() && it->first.Scalar() == key) return it->first.Mark().line + 1;
  }
  return node_.Mark().line + 1;
}

void YamlSection::fail(const std::string& key, const std::string& what) const {
  throw ConfigError(*file_, lineOf(key), keyPath(key), what);
}

YAML::Node YamlSection::node(const std::string& key) const {
  used_->insert(key);
  if (!node_.IsMap()) return YAML::Node();
  return node_[key];
}

bool YamlSection::has(const std::string& key) const {
  return node_.IsMap() && node_[key].IsDefined() && !node_[key].IsNull();
}

namespace {
std::string scalarText(const YAML::Node& n) {
  if (n.IsScalar()) return n.Scalar();
  if (n.IsSequence()) return "a list";
  if (n.IsMap()) return "a map";
  return "nothing";
}
}  // namespace

double YamlSection::getDouble(const std::string& key, double def) const {
  YAML::Node n = node(key);
  if (!n.IsDefined() || n.IsNull()) return def;
  double v = 0;
  if (!n.IsScalar() || !YAML::convert<double>::decode(n, v) || !std::isfinite(v))
    fail(key, "expected a number, got '" + scalarText(n) + "'");
  return v;
}

double YamlSection::getDouble(const std::string& key, double def, double min, double max) const {
  const double v = getDouble(key, def);
  if (v < min || v > max) {
    std::ostringstream os;
    os << "value " << v << " out of range [" << min << ", " << max << "]";
    fail(key, os.str());
  }
  return v;
}

double YamlSection::requireDouble(const std::string& key, double min, double max) const {
  if (!has(key)) fail(key, "required key is missing");
  return getDouble(key, 0, min, max);
}

long YamlSection::getInt(const std::string& key, long def, long min, long max) const {
  YAML::Node n = node(key);
  long v = def;
  if (n.IsDefined() && !n.IsNull()) {
    if (!n.IsScalar() || !YAML::convert<long>::decode(n, v))
      fail(key, "expected an integer, got '" + scalarText(n) + "'");
  }
  if (v < min || v > max)
    fail(key, "value " + std::to_string(v) + " out of range [" + std::to_string(min) + ", " +
                  std::to_string(max) + "]");
  return v;
}

bool YamlSection::getBool(const std::string& key, bool def) const {
  YAML::Node n = node(key);
  if (!n.IsDefined() || n.IsNull()) return def;
  bool v = false;
  if (!n.IsScalar() || !YAML::convert<bool>::decode(n, v))
    fail(key, "expected true or false, got '" + scalarText(n) + "'");
  return v;
}

std::string YamlSection::getString(const std::string& key, const std::string& def) const {
  YAML::Node n = node(key);
  if (!n.IsDefined() || n.IsNull()) return def;
  if (!n.IsScalar()) fail(key, "expected a string, got " + scalarText(n));
  return n.Scalar();
}

std::string YamlSection::requireString(const std::string& key) const {
  if (!has(key)) fail(key, "required key is missing");
  std::string s = getString(key, "");
  if (s.empty()) fail(key, "must not be empty");
  return s;
}

std::string YamlSection::getChoice(const std::string& key, const std::string& def,
                                   const std::vector<std::string>& choices) const {
  std::string v = getString(key, def);
  for (const auto& c : choices)
    if (c == v) return v;
  std::string list;
  for (const auto& c : choices) list += (list.empty() ? "" : ", ") + c;
  fail(key, "'" + v + "' is not one of: " + list);
}

std::vector<double> YamlSection::getDoubles(const std::string& key, std::vector<double> def,
                                            std::size_t size) const {
  YAML::Node n = node(key);
  if (!n.IsDefined() || n.IsNull()) return def;
  if (!n.IsSequence()) fail(key, "expected a list of numbers, got '" + scalarText(n) + "'");
  std::vector<double> out;
  for (const auto& e : n) {
    double v = 0;
    if (!e.IsScalar() || !YAML::convert<double>::decode(e, v) || !std::isfinite(v))
      fail(key, "expected a list of numbers, got element '" + scalarText(e) + "'");
    out.push_back(v);
  }
  if (size && out.size() != size)
    fail(key, "expected " + std::to_string(size) + " numbers, got " + std::to_string(out.size()));
  return out;
}

std::vector<std::string> YamlSection::getStrings(const std::string& key) const {
  YAML::Node n = node(key);
  std::vector<std::string> out;
  if (!n.IsDefined() || n.IsNull()) return out;
  if (!n.IsSequence()) fail(key, "expected a list of strings");
  for (const auto& e : n) {
    if (!e.IsScalar()) fail(key, "expected a list of strings");
    out.push_back(e.Scalar());
  }
  return out;
}

std::pair<std::string, int> YamlSection::getEndpoint(const std::string& key,
                                                     const std::string& def) const {
  const std::string v = getString(key, def);
  const auto colon = v.rfind(':');
  if (colon == std::string::npos || colon == 0) fail(key, "expected HOST:PORT, got '" + v + "'");
  int port = -1;
  try {
    std::size_t used = 0;
    port = std::stoi(v.substr(colon + 1), &used);
    if (used != v.size() - colon - 1) port = -1;
  } catch (...) {
    port = -1;
  }
  if (port < 0 || port > 65535) fail(key, "bad port in '" + v + "'");
  std::string host = v.substr(0, colon);
  if (host.size() > 2 && host.front() == '[' && host.back() == ']')
    host = host.substr(1, host.size() - 2);
  return {host, port};
}

YamlSection YamlSection::child(const std::string& key) const {
  YAML::Node n = node(key);
  if (!n.IsDefined() || n.IsNull())
    return YamlSection(YAML::Node(YAML::NodeType::Map), keyPath(key), file_);
  if (!n.IsMap()) fail(key, "expected a map of settings, got '" + scalarText(n) + "'");
  return YamlSection(n, keyPath(key), file_);
}

std::vector<YamlSection> YamlSection::list(const std::string& key) const {
  YAML::Node n = node(key);
  std::vector<YamlSection> out;
  if (!n.IsDefined() || n.IsNull()) return out;
  if (!n.IsSequence()) fail(key, "expected a list");
  std::size_t i = 0;
  for (const auto& e : n) {
    const std::string p = keyPath(key) + "[" + std::to_string(i++) + "]";
    if (!e.IsMap()) throw ConfigError(*file_, e.Mark().line + 1, p, "expected a map");
    out.emplace_back(e, p, file_);
  }
  return out;
}

void YamlSection::finish() const {
  if (!node_.IsMap()) return;
  for (auto it = node_.begin(); it != node_.end(); ++it) {
    // A list or map used as a key ("{[1, 2]: x}") has no name to report: say where it is.
    if (!it->first.IsScalar())
      throw ConfigError(*file_, it->first.Mark().line + 1, path_.empty() ? "(top level)" : path_,
                        "a key must be a plain name, not a list or map");
    const std::string k = it->first.as<std::string>();
    if (!used_->count(k))
      throw ConfigError(*file_, it->first.Mark().line + 1, keyPath(k), "unknown key");
  }
}

}  // namespace roomcast
