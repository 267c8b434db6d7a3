// PairingCode on its own: a code lasts pairing_code_s and pairs one device; wrong codes in a
// row pause pairing for pairing_lockout_s (nothing shown or accepted), then a fresh code
// works and the count starts again.
#include <gtest/gtest.h>

#include "roomcast/editor/pairing_code.hpp"

using roomcast::editor::PairingCode;

namespace {

constexpr std::int64_t kT0 = 5'000'000'000;  // monotonic microseconds
constexpr std::int64_t kS = 1'000'000;

PairingCode::Params params() {
  PairingCode::Params p;
  p.code_s = 300;
  p.max_failures = 3;
  p.lockout_s = 60;
  return p;
}

std::string wrongFor(const std::string& code) {
  return code == "000000" ? "111111" : "000000";
}

}  // namespace

TEST(PairingCode, ACodeLastsItsTimeAndPairsOneDevice) {
  PairingCode pairing(params());
  const std::string code = pairing.current(kT0);
  ASSERT_EQ(code.size(), 6u);
  EXPECT_EQ(pairing.current(kT0 + 299 * kS), code);
  EXPECT_NEAR(pairing.expiresInS(kT0 + 100 * kS), 200.0, 1e-9);
  EXPECT_FALSE(pairing.check("12345", kT0));  // not six digits
  EXPECT_TRUE(pairing.check(code, kT0 + kS));
  pairing.consume();
  EXPECT_EQ(pairing.shown(kT0 + kS), "");
  const std::string next = pairing.current(kT0 + kS);
  ASSERT_EQ(next.size(), 6u);
  EXPECT_NE(next, code);
  // Expired: a new code, and the old one is refused.
  const std::string later = pairing.current(kT0 + 302 * kS);
  EXPECT_NE(later, next);
  EXPECT_FALSE(pairing.check(next, kT0 + 302 * kS));
}

TEST(PairingCode, WrongCodesInARowPausePairingThenAFreshCodeWorks) {
  PairingCode pairing(params());
  const std::string code = pairing.current(kT0);
  EXPECT_FALSE(pairing.check(wrongFor(code), kT0));
  EXPECT_FALSE(pairing.check(wrongFor(code), kT0));
  EXPECT_FALSE(pairing.paused(kT0));
  EXPECT_EQ(pairing.current(kT0), code);  // two wrong codes keep the code
  EXPECT_FALSE(pairing.check(wrongFor(code), kT0 + kS));
  EXPECT_TRUE(pairing.paused(kT0 + kS));
  EXPECT_EQ(pairing.current(kT0 + 2 * kS), "");
  EXPECT_NEAR(pairing.pausedForS(kT0 + 2 * kS), 59.0, 1e-9);
  EXPECT_EQ(pairing.expiresInS(kT0 + 2 * kS), 0.0);
  EXPECT_TRUE(pairing.paused(kT0 + 60 * kS));
  // The pause is over: a fresh code, and the count of wrong codes starts again.
  const std::string fresh = pairing.current(kT0 + 61 * kS);
  ASSERT_EQ(fresh.size(), 6u);
  EXPECT_FALSE(pairing.paused(kT0 + 61 * kS));
  EXPECT_FALSE(pairing.check(wrongFor(fresh), kT0 + 62 * kS));
  EXPECT_FALSE(pairing.paused(kT0 + 62 * kS));
  EXPECT_TRUE(pairing.check(fresh, kT0 + 63 * kS));
}

TEST(PairingCode, ARightCodeDoesNotForgiveTheWrongOnesBeforeIt) {
  // Only a pairing (consume) or the end of a pause resets the count: a right code that is
  // then not used (the device file could not be written) leaves it as it was.
  PairingCode pairing(params());
  const std::string code = pairing.current(kT0);
  EXPECT_FALSE(pairing.check(wrongFor(code), kT0));
  EXPECT_FALSE(pairing.check(wrongFor(code), kT0));
  EXPECT_TRUE(pairing.check(code, kT0));
  EXPECT_FALSE(pairing.check(wrongFor(code), kT0));
  EXPECT_TRUE(pairing.paused(kT0));
  // After a pairing the count starts again.
  PairingCode other(params());
  const std::string c2 = other.current(kT0);
  EXPECT_FALSE(other.check(wrongFor(c2), kT0));
  EXPECT_FALSE(other.check(wrongFor(c2), kT0));
  EXPECT_TRUE(other.check(c2, kT0));
  other.consume();
  const std::string c3 = other.current(kT0);
  EXPECT_FALSE(other.check(wrongFor(c3), kT0));
  EXPECT_FALSE(other.check(wrongFor(c3), kT0));
  EXPECT_FALSE(other.paused(kT0));
}
