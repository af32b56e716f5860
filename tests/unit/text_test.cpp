#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <random>
#include <string>

#include "io/text.hpp"

namespace texforge::io::detail {
namespace {

// parse_float must give exactly strtof's float for every decimal it accepts.
void expect_like_strtof(const std::string& text) {
  float got = -1.f;
  const char* end = parse_float(text.data(), text.data() + text.size(), got);
  ASSERT_NE(end, nullptr) << text;
  const float want = std::strtof(text.c_str(), nullptr);
  if (std::isnan(want)) {
    EXPECT_TRUE(std::isnan(got)) << text;
  } else {
    uint32_t a, b;
    std::memcpy(&a, &got, 4);
    std::memcpy(&b, &want, 4);
    EXPECT_EQ(a, b) << text << ": " << got << " vs " << want;
  }
}

TEST(Text, ParseFloatMatchesStrtof) {
  for (const char* s : {"0", "-0", "+1.5", "3.4028235e38", "1e39", "1e-50", "1.17549435e-38", "0.1", "-0.0001234",
                        "123456789012345678901234567890", "0.30000001192092896", "16777217", "1E5", "2.5e-3", "inf",
                        "-inf", "nan", "0.000000000000000000000000000000000000000000001"})
    expect_like_strtof(s);
  std::mt19937_64 rng(11);
  char buf[64];
  for (int i = 0; i < 20000; ++i) {
    const double mant = std::ldexp(double(rng() >> 11), -53) * 10.0;
    const int exp = int(rng() % 20) - 10;
    const int digits = 1 + int(rng() % 12);
    std::snprintf(buf, sizeof buf, "%.*e", digits, (rng() & 1 ? -mant : mant) * std::pow(10.0, exp));
    expect_like_strtof(buf);
    std::snprintf(buf, sizeof buf, "%.*f", digits, mant * std::pow(10.0, exp % 4));
    expect_like_strtof(buf);
  }
}

TEST(Text, ParseFloatStopsAtTheNumberAndRejectsNonNumbers) {
  const std::string s = "1.5x";
  float v = 0;
  const char* end = parse_float(s.data(), s.data() + s.size(), v);
  ASSERT_NE(end, nullptr);
  EXPECT_EQ(*end, 'x');
  EXPECT_EQ(v, 1.5f);
  for (const std::string bad : {"", "x", "-", ".", "e5"}) {
    float w = 0;
    EXPECT_EQ(parse_float(bad.data(), bad.data() + bad.size(), w), nullptr) << bad;
  }
}

TEST(Text, TakeNumberSkipsBlanksAndAdvances) {
  std::string_view line = "  +2.25\t-7 12 rest";
  float f = 0;
  int64_t i = 0;
  uint32_t u = 0;
  ASSERT_TRUE(take_number(line, f));
  EXPECT_EQ(f, 2.25f);
  ASSERT_TRUE(take_number(line, i));
  EXPECT_EQ(i, -7);
  ASSERT_TRUE(take_number(line, u));
  EXPECT_EQ(u, 12u);
  EXPECT_FALSE(take_number(line, f));
  EXPECT_EQ(take_token(line), "rest");
  EXPECT_TRUE(at_end(line));
}

TEST(Text, PrintableEscapesAndCuts) {
  EXPECT_EQ(printable(std::string("ab\n\x01\xff", 5)), "ab\\x0a\\x01\\xff");
  EXPECT_EQ(printable(std::string(40, 'a'), 4), "aaaa...");
}

}  // namespace
}  // namespace texforge::io::detail
