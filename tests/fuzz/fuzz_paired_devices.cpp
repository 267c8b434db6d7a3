// libFuzzer target: the paired-handhelds file (PairedDevices::parse, and load() on the same
// bytes written to a file of mode 0600) on hostile bytes. Every mistake must be a
// "file:line: reason" error or a clean load whose devices hold what a device may hold (a
// valid id, a token of 16 bytes or more, a printable name of at most 64 bytes, no id twice);
// load() must agree with parse(); nothing may crash, hang or escape.
#include <fcntl.h>
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <set>
#include <string>
#include <vector>

#include "roomcast/common/auth.hpp"
#include "roomcast/editor/paired_devices.hpp"

using roomcast::editor::PairedDevice;
using roomcast::editor::PairedDevices;

namespace {

void checkDevices(const std::vector<PairedDevice>& devices) {
  std::set<std::string> ids;
  for (const auto& d : devices) {
    if (!PairedDevices::checkId(d.id).empty()) std::abort();
    if (d.token.size() < roomcast::kMinSecretBytes) std::abort();
    if (d.name.size() > 64) std::abort();
    for (char c : d.name)
      if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) std::abort();
    if (!ids.insert(d.id).second) std::abort();
  }
}

std::string tempPath() {
  static const std::string path = [] {
    char tmpl[] = "/tmp/fuzz-paired-XXXXXX";
    const char* dir = ::mkdtemp(tmpl);
    if (!dir) std::abort();
    return std::string(dir) + "/paired";
  }();
  return path;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size > 1 << 14) return 0;  // a devices file is small; the parser's speed is not the point
  const std::string text(reinterpret_cast<const char*>(data), size);
  std::vector<PairedDevice> parsed;
  const std::string error = PairedDevices::parse(text, "fuzz", parsed);
  if (error.empty()) {
    checkDevices(parsed);
  } else {
    if (error.rfind("fuzz:", 0) != 0) std::abort();  // errors name the file and line
    if (!parsed.empty()) std::abort();               // untouched on error
  }
  // The same bytes from a file: load() agrees with parse().
  const std::string path = tempPath();
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0600);
  if (fd < 0) std::abort();
  if (::write(fd, text.data(), text.size()) != static_cast<ssize_t>(text.size())) std::abort();
  ::close(fd);
  PairedDevices file(path);
  const std::string load_error = file.load();
  if (load_error.empty() != error.empty()) std::abort();
  if (load_error.empty()) {
    if (file.list().size() != parsed.size()) std::abort();
    for (std::size_t i = 0; i < parsed.size(); ++i) {
      const PairedDevice* d = file.find(parsed[i].id);
      if (!d || d->token != parsed[i].token || d->name != parsed[i].name) std::abort();
    }
  }
  return 0;
}
