#include "roomcast/handheld/button_input.hpp"

#include <poll.h>
#include <termios.h>
#include <unistd.h>

#include <algorithm>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include <spdlog/spdlog.h>

namespace roomcast::handheld {

static_assert(sizeof(termios) <= 128, "termios does not fit the saved buffer");

bool parseButtons(const std::string& text, std::uint32_t& mask) {
  mask = 0;
  if (text.empty()) return false;
  if (std::all_of(text.begin(), text.end(), [](char c) { return c >= '0' && c <= '9'; })) {
    mask = static_cast<std::uint32_t>(std::stoul(text)) & 7u;
    return true;
  }
  std::stringstream ss(text);
  std::string word;
  while (std::getline(ss, word, '+')) {
    if (word == "left")
      mask |= kButtonLeft;
    else if (word == "right")
      mask |= kButtonRight;
    else if (word == "middle")
      mask |= kButtonMiddle;
    else if (word != "none")
      return false;
  }
  return true;
}

ButtonScript ButtonScript::load(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read buttons script " + path);
  std::vector<std::pair<double, std::uint32_t>> entries;
  std::string line;
  for (int no = 1; std::getline(in, line); ++no) {
    line = line.substr(0, line.find('#'));
    std::stringstream ss(line);
    double t = 0;
    std::string what;
    if (!(ss >> t)) {
      if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
      throw std::runtime_error(path + ":" + std::to_string(no) + ": expected '<time_s> <buttons>'");
    }
    std::uint32_t mask = 0;
    if (!(ss >> what) || !parseButtons(what, mask) || t < 0)
      throw std::runtime_error(path + ":" + std::to_string(no) +
                               ": buttons must be left, right, middle joined by '+', none, or 0-7");
    entries.emplace_back(t, mask);
  }
  return fromEntries(std::move(entries));
}

ButtonScript ButtonScript::fromEntries(std::vector<std::pair<double, std::uint32_t>> entries) {
  ButtonScript s;
  s.entries_ = std::move(entries);
  std::stable_sort(s.entries_.begin(), s.entries_.end(),
                   [](const auto& a, const auto& b) { return a.first < b.first; });
  return s;
}

std::uint32_t ButtonScript::at(double t_s) const {
  std::uint32_t mask = 0;
  for (const auto& [t, m] : entries_) {
    if (t > t_s) break;
    mask = m;
  }
  return mask;
}

void KeyButtons::start() {
  if (thread_.joinable()) return;
  stop_ = false;
  if (isatty(STDIN_FILENO)) {
    termios t{};
    if (tcgetattr(STDIN_FILENO, &t) == 0) {
      std::memcpy(saved_termios_, &t, sizeof(t));
      t.c_lflag &= ~static_cast<tcflag_t>(ICANON | ECHO);
      t.c_cc[VMIN] = 1;
      t.c_cc[VTIME] = 0;
      restore_tty_ = tcsetattr(STDIN_FILENO, TCSANOW, &t) == 0;
    }
  }
  thread_ = std::thread([this] { loop(); });
}

void KeyButtons::stop() {
  stop_ = true;
  if (thread_.joinable()) thread_.join();
  if (restore_tty_) {
    termios t{};
    std::memcpy(&t, saved_termios_, sizeof(t));
    tcsetattr(STDIN_FILENO, TCSANOW, &t);
    restore_tty_ = false;
  }
}

void KeyButtons::loop() {
  // poll() with a timeout so stop() is noticed without closing stdin.
  while (!stop_) {
    pollfd p{STDIN_FILENO, POLLIN, 0};
    const int n = ::poll(&p, 1, 100);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) return;
    if (n == 0) continue;
    char buf[64];
    const ssize_t got = ::read(STDIN_FILENO, buf, sizeof(buf));
    if (got <= 0) {
      spdlog::debug("stdin closed: buttons stay as they are, keys no longer read");
      return;
    }
    for (ssize_t i = 0; i < got; ++i) {
      std::uint32_t bit = 0;
      switch (buf[i]) {
        case 'l':
          bit = kButtonLeft;
          break;
        case 'r':
          bit = kButtonRight;
          break;
        case 'm':
          bit = kButtonMiddle;
          break;
        case 'q':
          quit_ = true;
          break;
        default:
          break;
      }
      if (bit) {
        const std::uint32_t now = buttons_.fetch_xor(bit) ^ bit;
        spdlog::info("key '{}': buttons now {} (left {}, right {}, middle {})", buf[i], now,
                     (now & kButtonLeft) ? "down" : "up", (now & kButtonRight) ? "down" : "up",
                     (now & kButtonMiddle) ? "down" : "up");
      }
    }
  }
}

}  // namespace roomcast::handheld
