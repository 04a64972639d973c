// Text that reaches a report (messages, file names, column names) must be valid UTF-8: JSON
// cannot carry anything else, and a terminal shows stray bytes as garbage. Bytes that do not
// form UTF-8 are written as the four characters \xNN, so nothing is lost and the reader can
// tell them apart from the text around them.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>

namespace mien {

// Length of the valid UTF-8 sequence starting at s[i] (1 to 4), or 0 when the byte there does
// not start one (stray continuation byte, overlong form, surrogate, above U+10FFFF, cut short).
size_t utf8_sequence_length(std::string_view s, size_t i);

bool is_valid_utf8(std::string_view s);

// The offset of the first byte that is not part of valid UTF-8, or npos.
size_t first_invalid_utf8(std::string_view s);

// `s` with every byte that is not part of valid UTF-8 replaced by "\xNN" (upper-case hex).
std::string escape_invalid_utf8(std::string_view s);

}  // namespace mien
