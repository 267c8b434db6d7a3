#pragma once
// PairedDevices: the handhelds paired with this editor and their per-device tokens (the
// HMAC keys of their challenge-response), kept in one file (editor.devices_file, mode 0600,
// one line per device: "<id> <token hex> <paired unix s> <name>", '#' comments). Pairing adds
// a device and saves; `roomcast-editor --revoke ID` removes one from the file, and a running
// editor notices the change (reloadIfChanged) and closes that handheld's session. add() and
// revoke() hold an exclusive flock on "<file>.lock" while they re-read the file, change it
// and write it, so two processes never lose each other's change.
//
// Lifecycle: construct with the path (nothing is read), load() reads the file (absent = no
// devices yet). Not thread-safe: the PeerAuthenticator calls it under the EditorCore's mutex.

#include <cstdint>
#include <ctime>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

namespace roomcast::editor {

struct PairedDevice {
  std::string id;     // letters, digits, '.', '-', '_' (at most 64)
  std::string name;   // shown on the dashboard (printable, at most 64)
  std::string token;  // raw bytes
  std::int64_t paired_unix_s = 0;
};

class PairedDevices {
 public:
  explicit PairedDevices(std::string path);

  // "" or the reason (unreadable, insecure mode, a bad line as "file:line: ...").
  std::string load();
  // Reloads when the file's modification time or size changed since the last load/save.
  // Returns true when it reloaded; a bad file keeps the devices known before (error set).
  bool reloadIfChanged(std::string& error);
  const PairedDevice* find(const std::string& id) const;
  // Adds or replaces a device in the file as it is now (re-read under the lock: what another
  // process changed is kept and becomes this object's list) and saves it. Throws
  // std::runtime_error naming the file (unreadable or bad file, cannot lock or write).
  void add(PairedDevice device);
  // Removes a device the same way; false when it was not paired. Throws as add().
  bool revoke(const std::string& id);
  const std::vector<PairedDevice>& list() const { return devices_; }
  const std::string& path() const { return path_; }

  // Parses the file's text into `out` (untouched on error): "" or "origin:line: reason" (a
  // malformed line, a short or non-hex token, a bad or repeated id). Names are cleaned.
  static std::string parse(std::string_view text, const std::string& origin,
                           std::vector<PairedDevice>& out);
  // "" when `id` may name a device.
  static std::string checkId(const std::string& id);
  // The name with control characters replaced and cut to 64 bytes.
  static std::string cleanName(const std::string& name);
  // The file used when editor.devices_file is empty: $STATE_DIRECTORY/paired-handhelds under
  // systemd, else ./paired-handhelds.
  static std::string defaultPath();

 private:
  std::string readFile(std::vector<PairedDevice>& out) const;
  // Under the file lock: the file's devices, changed by `change` (true: write them).
  void update(const std::function<bool(std::vector<PairedDevice>&)>& change);
  void save();
  void noteFileState();

  std::string path_;
  std::vector<PairedDevice> devices_;
  std::int64_t mtime_ns_ = -1;
  std::int64_t size_ = -1;
};

}  // namespace roomcast::editor
