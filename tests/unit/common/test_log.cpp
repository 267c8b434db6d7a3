// printable(): what a peer controls, made safe for one log line (common/log.hpp).
#include <gtest/gtest.h>

#include "roomcast/common/log.hpp"
#include "roomcast/common/protocol.hpp"

using roomcast::printable;

TEST(Printable, PlainTextAndUtf8ShowAsTheyAre) {
  EXPECT_EQ(printable("cam1"), "cam1");
  EXPECT_EQ(printable("Salle 2 caméra à gauche"), "Salle 2 caméra à gauche");
  EXPECT_EQ(printable("教室"), "教室");
  EXPECT_EQ(printable(""), "");
}

TEST(Printable, ControlCharactersAndNewlinesAreEscaped) {
  // A forged second log line and a terminal escape stay on this line, visibly.
  const std::string s =
      printable("cam1\n2026-12-22T10:00:00.000 INFO  [roomcast-editor] ok\x1b[2J");
  EXPECT_EQ(s.find('\n'), std::string::npos);
  EXPECT_EQ(s.find('\x1b'), std::string::npos);
  EXPECT_EQ(s.substr(0, 6), "cam1\\n");
  EXPECT_NE(s.find("\\x1b[2J"), std::string::npos);
  EXPECT_EQ(printable("a\tb\rc\x7f"), "a\\tb\\rc\\x7f");
  EXPECT_EQ(printable(std::string("a\0b", 3)), "a\\x00b");
  EXPECT_EQ(printable("back\\slash"), "back\\\\slash");  // so "\n" in the text is not a newline
}

TEST(Printable, InvalidUtf8AndInvisibleControlsAreEscaped) {
  EXPECT_EQ(printable("\xff\xfe"), "\\xff\\xfe");
  EXPECT_EQ(printable("\xc0\xaf"), "\\xc0\\xaf");           // overlong '/'
  EXPECT_EQ(printable("\xed\xa0\x80"), "\\xed\\xa0\\x80");  // a surrogate
  EXPECT_EQ(printable("ab\xe2\x82"), "ab\\xe2\\x82");       // cut short
  EXPECT_EQ(printable("x\u202ey"), "x\\u{202e}y");          // right-to-left override
  EXPECT_EQ(printable("x\u2028y"), "x\\u{2028}y");          // line separator
  EXPECT_EQ(printable("x\xc2\x85y"), "x\\u{0085}y");        // C1 next line
}

TEST(Printable, LongStringsAreCutAtACharacterAndTheRestCounted) {
  EXPECT_EQ(printable(std::string(5000, 'a'), 8), "aaaaaaaa...(+4992 bytes)");
  EXPECT_EQ(printable(std::string(roomcast::kLogPeerStringBytes, 'b')),
            std::string(roomcast::kLogPeerStringBytes, 'b'));
  // A multi-byte character straddling the cap is shown whole, never split.
  const std::string s = printable("abcé" + std::string(10, 'z'), 4);
  EXPECT_EQ(s.substr(0, 5), "abcé");
}

TEST(ProtocolVersion, ProblemsNameBothVersions) {
  EXPECT_EQ(roomcast::protocolVersionProblem(roomcast::kProtocolVersion, "worker", "editor"), "");
  const std::string older = roomcast::protocolVersionProblem(1, "worker", "editor");
  EXPECT_NE(older.find("the worker speaks protocol version 1"), std::string::npos) << older;
  EXPECT_NE(older.find("this editor speaks 2"), std::string::npos) << older;
  const std::string none = roomcast::protocolVersionProblem(0, "editor", "handheld");
  EXPECT_NE(none.find("the editor sends no protocol version"), std::string::npos) << none;
  EXPECT_NE(none.find("this handheld speaks 2"), std::string::npos) << none;
}
