#pragma once
// Mouse buttons of the handheld. Bits as on the wire (MotionVector.buttons): 1 left, 2 right,
// 4 middle. Two inputs:
// - KeyButtons: single keys on stdin ('l', 'r', 'm' toggle a button, 'q' asks to quit). On a
//   terminal, stdin is put in non-canonical no-echo mode while running and restored at stop.
//   A reader thread owns stdin; buttons() may be read from any thread.
// - ButtonScript: a file of "<time_s> <buttons>" lines ("0.5 left", "1.2 left+right",
//   "2 none", "3 4"; '#' starts a comment): the buttons held from that stream time on.
#include <atomic>
#include <cstdint>
#include <string>
#include <thread>
#include <utility>
#include <vector>

namespace roomcast::handheld {

inline constexpr std::uint32_t kButtonLeft = 1, kButtonRight = 2, kButtonMiddle = 4;

// "left+right", "none", "3" -> mask; false when a word is unknown.
bool parseButtons(const std::string& text, std::uint32_t& mask);

class ButtonScript {
 public:
  // Throws std::runtime_error naming file:line on a malformed line (an edge: program start).
  static ButtonScript load(const std::string& path);
  static ButtonScript fromEntries(std::vector<std::pair<double, std::uint32_t>> entries);
  std::uint32_t at(double t_s) const;
  bool empty() const { return entries_.empty(); }

 private:
  std::vector<std::pair<double, std::uint32_t>> entries_;  // sorted by time
};

class KeyButtons {
 public:
  KeyButtons() = default;
  ~KeyButtons() { stop(); }
  KeyButtons(const KeyButtons&) = delete;
  KeyButtons& operator=(const KeyButtons&) = delete;

  void start();  // spawns the reader thread on stdin (fd 0)
  void stop();   // joins it and restores the terminal; safe to call twice
  std::uint32_t buttons() const { return buttons_.load(); }
  bool quitRequested() const { return quit_.load(); }

 private:
  void loop();

  std::atomic<std::uint32_t> buttons_{0};
  std::atomic<bool> quit_{false};
  std::atomic<bool> stop_{false};
  std::thread thread_;
  bool restore_tty_ = false;
  unsigned char saved_termios_[128] = {};  // struct termios, kept opaque in the header
};

}  // namespace roomcast::handheld
