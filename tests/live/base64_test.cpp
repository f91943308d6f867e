// base64 against the test vectors of RFC 4648 section 10, plus all byte values and refused inputs.
#include <gtest/gtest.h>

#include <random>
#include <string>

#include "tilam/live/foxglove_protocol.h"

namespace tilam::live {
namespace {

TEST(Base64, EncodesRfc4648Vectors) {
  EXPECT_EQ(base64Encode(""), "");
  EXPECT_EQ(base64Encode("f"), "Zg==");
  EXPECT_EQ(base64Encode("fo"), "Zm8=");
  EXPECT_EQ(base64Encode("foo"), "Zm9v");
  EXPECT_EQ(base64Encode("foob"), "Zm9vYg==");
  EXPECT_EQ(base64Encode("fooba"), "Zm9vYmE=");
  EXPECT_EQ(base64Encode("foobar"), "Zm9vYmFy");
}

TEST(Base64, DecodesRfc4648Vectors) {
  for (const auto& [plain, encoded] : std::vector<std::pair<std::string, std::string>>{{"", ""},
                                                                                       {"f", "Zg=="},
                                                                                       {"fo", "Zm8="},
                                                                                       {"foo", "Zm9v"},
                                                                                       {"foob", "Zm9vYg=="},
                                                                                       {"fooba", "Zm9vYmE="},
                                                                                       {"foobar", "Zm9vYmFy"}}) {
    const auto decoded = base64Decode(encoded);
    ASSERT_TRUE(decoded) << encoded << ": " << decoded.message();
    EXPECT_EQ(*decoded, plain);
  }
}

TEST(Base64, RoundTripsRandomBytesOfEveryLength) {
  std::mt19937 rng(7);
  for (std::size_t n = 0; n < 300; ++n) {
    std::string bytes(n, '\0');
    for (char& c : bytes) c = char(rng() & 0xFF);
    const auto decoded = base64Decode(base64Encode(bytes));
    ASSERT_TRUE(decoded) << n;
    EXPECT_EQ(*decoded, bytes) << n;
  }
}

TEST(Base64, UsesTheStandardAlphabetForHighBytes) { EXPECT_EQ(base64Encode("\xfb\xff\xfe"), "+//+"); }

TEST(Base64, RefusesBadInputNamingTheOffset) {
  EXPECT_EQ(base64Decode("Zm9").message(), "base64: length 3 is not a multiple of 4");
  EXPECT_EQ(base64Decode("Zm9v!A==").message(), "base64: offset 4: byte 0x21 is not a base64 character here");
  EXPECT_EQ(base64Decode("Z=9v").message(), "base64: offset 1: byte 0x3d is not a base64 character here");
  EXPECT_EQ(base64Decode("Zg==Zg==").message(), "base64: offset 2: byte 0x3d is not a base64 character here");
  EXPECT_EQ(base64Decode("Zm9-").message(), "base64: offset 3: byte 0x2d is not a base64 character here");
}

}  // namespace
}  // namespace tilam::live
