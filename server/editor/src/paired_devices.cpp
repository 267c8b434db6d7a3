#include "roomcast/editor/paired_devices.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <cstring>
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

std::string PairedDevices::parse(std::string_view text, const std::string& origin,
                                 std::vector<PairedDevice>& out) {
  std::vector<PairedDevice> devices;
  std::istringstream in{std::string(text)};
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    ++n;
    if (line.empty() || line[0] == '#') continue;
    const std::string where = origin + ":" + std::to_string(n) + ": ";
    std::istringstream ls(line);
    PairedDevice d;
    std::string hex;
    if (!(ls >> d.id >> hex >> d.paired_unix_s))
      return where + "expected '<id> <token hex> <unix s> <name>'";
    std::getline(ls >> std::ws, d.name);
    bool ok = false;
    d.token = fromHex(hex, ok);
    if (!ok || d.token.size() < kMinSecretBytes)
      return where + "the token is not hex of 16 bytes or more";
    if (auto err = checkId(d.id); !err.empty()) return where + err;
    for (const auto& known : devices)
      if (known.id == d.id) return where + "device '" + d.id + "' is listed twice";
    d.name = cleanName(d.name);
    devices.push_back(std::move(d));
  }
  out = std::move(devices);
  return "";
}

std::string PairedDevices::readFile(std::vector<PairedDevice>& out) const {
  struct stat st {};
  if (::stat(path_.c_str(), &st) != 0) {  // no device paired yet
    out.clear();
    return "";
  }
  if (auto problem = secretFileProblem(path_); !problem.empty()) return problem;
  std::ifstream in(path_);
  if (!in) return path_ + ": cannot read";
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  return parse(text, path_, out);
}

std::string PairedDevices::load() {
  std::vector<PairedDevice> devices;
  if (auto err = readFile(devices); !err.empty()) return err;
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

namespace {
// An exclusive flock(2) on "<file>.lock" for one read-modify-write of the devices file, so
// that the editor's pairing and `roomcast-editor --revoke` never write over each other's
// change (the file itself is replaced by rename, so its own inode cannot carry the lock).
class FileLock {
 public:
  explicit FileLock(const std::string& path) : path_(path + ".lock") {
    fd_ = ::open(path_.c_str(), O_RDWR | O_CREAT | O_NOFOLLOW | O_CLOEXEC, 0600);
    if (fd_ < 0)
      throw std::runtime_error(path_ + ": cannot open the lock: " + std::strerror(errno));
    while (::flock(fd_, LOCK_EX) != 0) {
      if (errno == EINTR) continue;
      const std::string why = std::strerror(errno);
      ::close(fd_);
      throw std::runtime_error(path_ + ": cannot lock: " + why);
    }
  }
  ~FileLock() { ::close(fd_); }  // closing releases the lock
  FileLock(const FileLock&) = delete;
  FileLock& operator=(const FileLock&) = delete;

 private:
  std::string path_;
  int fd_ = -1;
};
}  // namespace

void PairedDevices::update(const std::function<bool(std::vector<PairedDevice>&)>& change) {
  const FileLock lock(path_);
  // What is on disk wins over what this process knew: another process may have revoked or
  // paired a device since (a bad file is not written over).
  std::vector<PairedDevice> devices;
  if (auto err = readFile(devices); !err.empty()) throw std::runtime_error(err);
  const bool changed = change(devices);
  devices_ = std::move(devices);
  if (changed) save();
  noteFileState();
}

void PairedDevices::add(PairedDevice device) {
  device.name = cleanName(device.name);
  update([&](std::vector<PairedDevice>& devices) {
    auto it = std::find_if(devices.begin(), devices.end(),
                           [&](const PairedDevice& d) { return d.id == device.id; });
    if (it != devices.end())
      *it = std::move(device);
    else
      devices.push_back(std::move(device));
    return true;
  });
}

bool PairedDevices::revoke(const std::string& id) {
  bool found = false;
  update([&](std::vector<PairedDevice>& devices) {
    auto it = std::find_if(devices.begin(), devices.end(),
                           [&](const PairedDevice& d) { return d.id == id; });
    found = it != devices.end();
    if (found) devices.erase(it);
    return found;
  });
  return found;
}

void PairedDevices::save() {
  std::ostringstream out;
  out << "# roomcast paired handhelds: <id> <token hex> <paired unix s> <name>\n"
         "# Revoke with: roomcast-editor --config ROOM.yaml --revoke ID\n";
  for (const auto& d : devices_)
    out << d.id << ' ' << toHex(d.token) << ' ' << d.paired_unix_s << ' ' << d.name << '\n';
  writeSecretFile(path_, out.str());
}

}  // namespace roomcast::editor
