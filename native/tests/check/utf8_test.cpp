// Text for reports: validity of UTF-8 and the \xNN escape of bytes that are not.
#include <gtest/gtest.h>

#include <string>

#include "check/utf8.hpp"

namespace mien {
namespace {

TEST(Utf8, ValidTextIsKept) {
    for (const std::string s : {"", "JawOpen", "Mund\xC3\xB6" "ffnen", "\xE2\x82\xAC", "\xF0\x9F\x98\x80", "a\tb"}) {
        EXPECT_TRUE(is_valid_utf8(s)) << s;
        EXPECT_EQ(escape_invalid_utf8(s), s);
    }
}

TEST(Utf8, InvalidBytesAreEscaped) {
    // Latin-1 e-acute, a stray continuation byte, an overlong '/', a surrogate, above U+10FFFF,
    // a sequence cut short at the end, a UTF-16 byte-order mark.
    EXPECT_EQ(escape_invalid_utf8("caf\xE9"), "caf\\xE9");
    EXPECT_EQ(escape_invalid_utf8("a\x80z"), "a\\x80z");
    EXPECT_EQ(escape_invalid_utf8("\xC0\xAF"), "\\xC0\\xAF");
    EXPECT_EQ(escape_invalid_utf8("\xED\xA0\x80"), "\\xED\\xA0\\x80");
    EXPECT_EQ(escape_invalid_utf8("\xF4\x90\x80\x80"), "\\xF4\\x90\\x80\\x80");
    EXPECT_EQ(escape_invalid_utf8("ok\xE2\x82"), "ok\\xE2\\x82");
    EXPECT_EQ(escape_invalid_utf8("\xFF\xFE" "T"), "\\xFF\\xFET");
    EXPECT_EQ(first_invalid_utf8("ab\xC3\xA9\xE9"), 4u);
    for (const std::string s : {"caf\xE9", "\xFF", "\xC3", "x\xF0\x9F\x98"}) {
        EXPECT_FALSE(is_valid_utf8(s));
        EXPECT_TRUE(is_valid_utf8(escape_invalid_utf8(s)));
    }
}

TEST(Utf8, EveryByteStringEscapesToValidText) {
    // All two-byte strings: the escape is always valid UTF-8 and keeps valid input unchanged.
    for (int a = 0; a < 256; ++a)
        for (int b = 0; b < 256; ++b) {
            const std::string s{static_cast<char>(a), static_cast<char>(b)};
            const std::string e = escape_invalid_utf8(s);
            ASSERT_TRUE(is_valid_utf8(e)) << a << " " << b;
            if (is_valid_utf8(s)) ASSERT_EQ(e, s);
        }
}

}  // namespace
}  // namespace mien
