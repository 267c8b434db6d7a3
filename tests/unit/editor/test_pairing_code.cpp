// PairingCode on its own: pairing is closed until a window opens; a window lasts
// pairing_code_s and pairs one device; wrong codes lock their source out for
// pairing_lockout_s, doubled with each further one, and max_failures wrong codes close the
// window, so whatever guessers send, at most max_failures codes are compared per window.
#include <gtest/gtest.h>

#include "roomcast/editor/pairing_code.hpp"

using roomcast::editor::PairingCode;
using Verdict = PairingCode::Verdict;

namespace {

constexpr std::int64_t kT0 = 5'000'000'000;  // monotonic microseconds
constexpr std::int64_t kS = 1'000'000;

PairingCode::Params params() {
  PairingCode::Params p;
  p.code_s = 300;
  p.max_failures = 3;
  p.lockout_s = 10;
  return p;
}

std::string wrongFor(const std::string& code) {
  return code == "000000" ? "111111" : "000000";
}

}  // namespace

TEST(PairingCode, ClosedUntilAWindowOpens) {
  PairingCode pairing(params());
  EXPECT_FALSE(pairing.isOpen(kT0));
  EXPECT_EQ(pairing.shown(kT0), "");
  // Nothing is compared while closed: not even a guess is counted.
  for (const char* c : {"000000", "123456", "999999"})
    EXPECT_EQ(pairing.check("10.0.0.1", c, kT0).verdict, Verdict::Closed);
  EXPECT_EQ(pairing.wrongCodes(), 0);
  EXPECT_EQ(pairing.lockedSources(kT0), 0);
}

TEST(PairingCode, AWindowLastsItsTimeAndPairsOneDevice) {
  PairingCode pairing(params());
  const std::string code = pairing.open(kT0);
  ASSERT_EQ(code.size(), 6u);
  EXPECT_EQ(code.find_first_not_of("0123456789"), std::string::npos);
  EXPECT_TRUE(pairing.isOpen(kT0 + 299 * kS));
  EXPECT_EQ(pairing.shown(kT0 + 299 * kS), code);
  EXPECT_NEAR(pairing.expiresInS(kT0 + 100 * kS), 200.0, 1e-9);
  EXPECT_EQ(pairing.check("10.0.0.1", code, kT0 + kS).verdict, Verdict::Right);
  pairing.consume("10.0.0.1");
  EXPECT_FALSE(pairing.isOpen(kT0 + kS));  // one pairing per window
  EXPECT_EQ(pairing.check("10.0.0.2", code, kT0 + kS).verdict, Verdict::Closed);
  // The next window has a new code; when it expires, it closes.
  const std::string next = pairing.open(kT0 + 2 * kS);
  EXPECT_NE(next, code);
  EXPECT_FALSE(pairing.isOpen(kT0 + 302 * kS));
  EXPECT_EQ(pairing.expiresInS(kT0 + 302 * kS), 0.0);
  EXPECT_EQ(pairing.check("10.0.0.1", next, kT0 + 302 * kS).verdict, Verdict::Closed);
}

TEST(PairingCode, ASourceIsLockedOutLongerWithEachWrongCode) {
  auto p = params();
  p.max_failures = 20;
  PairingCode pairing(p);
  const std::string code = pairing.open(kT0);
  auto c = pairing.check("10.0.0.1", wrongFor(code), kT0);
  EXPECT_EQ(c.verdict, Verdict::Wrong);
  EXPECT_DOUBLE_EQ(c.retry_in_s, 10.0);
  // Locked out: even the right code is refused, and not compared (not counted).
  c = pairing.check("10.0.0.1", code, kT0 + 9 * kS);
  EXPECT_EQ(c.verdict, Verdict::LockedOut);
  EXPECT_NEAR(c.retry_in_s, 1.0, 1e-9);
  EXPECT_EQ(pairing.wrongCodes(), 1);
  EXPECT_EQ(pairing.lockedSources(kT0 + 9 * kS), 1);
  // Another address is not locked out by this one.
  EXPECT_EQ(pairing.check("10.0.0.2", wrongFor(code), kT0 + kS).verdict, Verdict::Wrong);
  // Exponential: 10 s, then 20 s, then 40 s.
  c = pairing.check("10.0.0.1", wrongFor(code), kT0 + 10 * kS);
  EXPECT_EQ(c.verdict, Verdict::Wrong);
  EXPECT_DOUBLE_EQ(c.retry_in_s, 20.0);
  EXPECT_EQ(pairing.check("10.0.0.1", code, kT0 + 29 * kS).verdict, Verdict::LockedOut);
  c = pairing.check("10.0.0.1", wrongFor(code), kT0 + 30 * kS);
  EXPECT_DOUBLE_EQ(c.retry_in_s, 40.0);
  // A new window does not forgive the address.
  const std::string next = pairing.open(kT0 + 31 * kS);
  EXPECT_EQ(pairing.check("10.0.0.1", next, kT0 + 32 * kS).verdict, Verdict::LockedOut);
  // Its lockout over, the right code pairs and the address is forgiven.
  EXPECT_EQ(pairing.check("10.0.0.1", next, kT0 + 70 * kS).verdict, Verdict::Right);
  pairing.consume("10.0.0.1");
  pairing.open(kT0 + 71 * kS);
  EXPECT_DOUBLE_EQ(pairing.check("10.0.0.1", "12345", kT0 + 71 * kS).retry_in_s, 10.0);
}

TEST(PairingCode, TheLockoutStopsGrowingAtADay) {
  auto p = params();
  p.max_failures = 20;
  p.lockout_s = 3600;
  PairingCode pairing(p);
  std::int64_t t = kT0;
  double last = 0;
  for (int i = 0; i < 12; ++i) {
    const std::string code = pairing.open(t);
    const auto c = pairing.check("10.0.0.1", wrongFor(code), t);
    ASSERT_EQ(c.verdict, Verdict::Wrong);
    last = c.retry_in_s;
    t += static_cast<std::int64_t>(c.retry_in_s * 1e6) + kS;
  }
  EXPECT_DOUBLE_EQ(last, PairingCode::kMaxLockoutS);
}

TEST(PairingCode, MaxFailuresWrongCodesCloseTheWindowWhateverTheSources) {
  PairingCode pairing(params());
  const std::string code = pairing.open(kT0);
  int compared = 0;
  // Ten thousand guesses from 250 addresses: only max_failures of them are compared.
  for (int i = 0; i < 10000; ++i) {
    const auto c = pairing.check("10.0.0." + std::to_string(i % 250), wrongFor(code), kT0 + i);
    if (c.verdict == Verdict::Wrong) ++compared;
    if (i == 2) {
      EXPECT_TRUE(c.closed_window);
    }
  }
  EXPECT_EQ(compared, 3);
  EXPECT_EQ(pairing.wrongCodes(), 3);
  EXPECT_FALSE(pairing.isOpen(kT0 + 10000));
  // The right code of the closed window is refused too; a new window pairs from a fresh
  // address, and its count starts again.
  EXPECT_EQ(pairing.check("10.0.1.1", code, kT0 + 10001).verdict, Verdict::Closed);
  const std::string next = pairing.open(kT0 + 2 * kS);
  EXPECT_EQ(pairing.wrongCodes(), 0);
  EXPECT_EQ(pairing.check("10.0.1.1", next, kT0 + 2 * kS).verdict, Verdict::Right);
}
