#include "roomcast/editor/paired_devices.hpp"

#include <sys/stat.h>

#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "roomcast/common/auth.hpp"

namespace roomcast::editor {

PairedDevices::PairedDevices(std::string path) : path_(std::move(path)) {}

std::string PairedDevices::defaultPath() {
  const char* state = std::getenv("STATE_DIRECTORY");  // systemd StateDirectory=
  std::string dir = state && *state ? std::string(state) : std::string(".");
  // STATE_DIRECTORY may list several folders separated by ':'; the first is ours.
  dir = dir.substr(0, dir.find(':'));
  return dir + "/paired-handhelds";
}

std::string PairedDevices::checkId(const std::string& id) {
  if (id.empty() || id.size() > 64) return "a device id has 1 to 64 characters";
  for (char c : id)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_' || c == '.'))
      return "a device id may contain only letters, digits, '.', '-' and '_'";
  return "";
}

std::string PairedDevices::cleanName(const std::string& name) {
  std::string out;
  for (char c : name.substr(0, 64)) {
    const auto u = static_cast<unsigned char>(c);
    out.push_back(u < 0x20 || u == 0x7f ? '?' : c);
  }
  return out;
}

void PairedDevices::noteFileState() {
  struct stat st {};
  if (::stat(path_.c_str(), &st) != 0) {
    mtime_ns_ = 0;
    size_ = 0;
    return;
  }
  mtime_ns_ = static_cast<std::int64_t>(st.st_mtim.tv_sec) * 1'000'000'000 + st.st_mtim.tv_nsec;
  size_ = static_cast<std::int64_t>(st.st_size);
}

std::string PairedDevices::load() {
  struct stat st {};
  if (::stat(path_.c_str(), &st) != 0) {  // no device paired yet
    devices_.clear();
    noteFileState();
    return "";
  }
  if (auto problem = secretFileProblem(path_); !problem.empty()) return problem;
  std::ifstream in(path_);
  if (!in) return path_ + ": cannot read";
  std::vector<PairedDevice> devices;
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    ++n;
    if (line.empty() || line[0] == '#') continue;
    std::istringstream ls(line);
    PairedDevice d;
    std::string hex;
    if (!(ls >> d.id >> hex >> d.paired_unix_s))
      return path_ + ":" + std::to_string(n) + ": expected '<id> <token hex> <unix s> <name>'";
    std::getline(ls >> std::ws, d.name);
    bool ok = false;
    d.token = fromHex(hex, ok);
    if (!ok || d.token.size() < kMinSecretBytes)
      return path_ + ":" + std::to_string(n) + ": the token is not hex of 16 bytes or more";
    if (auto err = checkId(d.id); !err.empty()) return path_ + ":" + std::to_string(n) + ": " + err;
    devices.push_back(std::move(d));
  }
  devices_ = std::move(devices);
  noteFileState();
  return "";
}

bool PairedDevices::reloadIfChanged(std::string& error) {
  const std::int64_t old_mtime = mtime_ns_, old_size = size_;
  noteFileState();
  if (mtime_ns_ == old_mtime && size_ == old_size) return false;
  error = load();
  if (!error.empty()) {
    mtime_ns_ = old_mtime;  // try again next time, keep the devices known before
    size_ = old_size;
    noteFileState();
    return false;
  }
  return true;
}

const PairedDevice* PairedDevices::find(const std::string& id) const {
  for (const auto& d : devices_)
    if (d.id == id) return &d;
  return nullptr;
}

void PairedDevices::add(PairedDevice device) {
  device.name = cleanName(device.name);
  auto it = std::find_if(devices_.begin(), devices_.end(),
                         [&](const PairedDevice& d) { return d.id == device.id; });
  if (it != devices_.end())
    *it = std::move(device);
  else
    devices_.push_back(std::move(device));
  save();
}

bool PairedDevices::revoke(const std::string& id) {
  auto it = std::find_if(devices_.begin(), devices_.end(),
                         [&](const PairedDevice& d) { return d.id == id; });
  if (it == devices_.end()) return false;
  devices_.erase(it);
  save();
  return true;
}

void PairedDevices::save() {
  std::ostringstream out;
  out << "# roomcast paired handhelds: <id> <token hex> <paired unix s> <name>\n"
         "# Revoke with: roomcast-editor --config ROOM.yaml --revoke ID\n";
  for (const auto& d : devices_)
    out << d.id << ' ' << toHex(d.token) << ' ' << d.paired_unix_s << ' ' << d.name << '\n';
  writeSecretFile(path_, out.str());
  noteFileState();
}

}  // namespace roomcast::editor
