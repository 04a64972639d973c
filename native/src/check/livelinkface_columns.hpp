// A fast reader of Live Link Face takes into columns (check/take_columns.hpp), for checking
// long takes: the file is memory-mapped and read once, rows are split in place and numbers
// parsed with the full reader's own field parsers (livelinkface.hpp), so both readers give
// identical numbers. Pages already read are given back to the kernel as it goes, so a long
// take's file does not stay resident beside its columns.
//
// It reads only what the full reader accepts; for anything else (a UTF-16 byte-order mark, NUL
// bytes, a bad header or row, a file that cannot be mapped) it returns nothing, and the full
// reader reads the file to say what is wrong.
#pragma once

#include <optional>
#include <string>
#include <string_view>

#include "check/take_columns.hpp"

namespace mien {

std::optional<TakeColumns> read_livelinkface_columns(const std::string& path, double fps = 30.0);
// The same on a file's text.
std::optional<TakeColumns> parse_livelinkface_columns(std::string_view text, double fps = 30.0);

}  // namespace mien
