// Splitting a track's text into lines, and the error every reader throws.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "lipsync/track.hpp"

namespace mien::lipsync {

struct TextLine {
    std::string_view text;  // without the line break (\n, \r\n or \r) and without a leading BOM
    int number = 0;         // from 1
};

// The text must outlive the lines. Throws a parse error for NUL bytes or invalid UTF-8.
std::vector<TextLine> split_lines(const std::string& text, const std::string& origin);
// The text without a leading UTF-8 byte-order mark.
std::string_view without_bom(const std::string& text);
// Line and column (from 1) of a byte offset.
void position_of(std::string_view text, size_t offset, int& line, int& column);

std::string_view trim(std::string_view s);
// A finite decimal number written as the whole of `s` (no units, no trailing text).
bool parse_number(std::string_view s, double& out);
bool parse_int(std::string_view s, long& out);

[[noreturn]] void parse_error(const std::string& origin, int line, int column, const std::string& message);

// Checks shared by the readers: cue times finite, ordered and within the track; zero-length
// cues dropped with a note.
void finish_track(Track& track);

}  // namespace mien::lipsync
