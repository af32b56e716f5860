#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "core/base64.hpp"

using namespace texforge;

TEST(Base64, RoundTripsEveryLengthAndByte) {
  std::string bytes;
  for (int i = 0; i < 300; ++i) {
    bytes.push_back(char(i * 37 & 255));
    std::vector<uint8_t> back;
    const std::string text = encode_base64(bytes);
    ASSERT_EQ(text.size() % 4, 0u);
    ASSERT_TRUE(decode_base64(text, back)) << i;
    ASSERT_EQ(std::string(back.begin(), back.end()), bytes) << i;
  }
}

TEST(Base64, DecodesWithoutPaddingAndRefusesWhatIsNotBase64) {
  std::vector<uint8_t> out;
  ASSERT_TRUE(decode_base64("Zm8", out));
  EXPECT_EQ(std::string(out.begin(), out.end()), "fo");
  EXPECT_FALSE(decode_base64("Zm9v!", out));     // outside the alphabet
  EXPECT_FALSE(decode_base64("Zm=9v", out));     // padding inside
  EXPECT_FALSE(decode_base64("Z", out));         // one character cannot encode a byte
  EXPECT_FALSE(decode_base64("Zm9v Zm9v", out)); // no whitespace
  ASSERT_TRUE(decode_base64("", out));
  EXPECT_TRUE(out.empty());
}
