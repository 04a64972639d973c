#include "lipsync/text_lines.hpp"

#include <charconv>
#include <cmath>
#include <locale>
#include <sstream>

#include <fmt/format.h>

#include "check/utf8.hpp"
#include "core/error.hpp"

namespace mien::lipsync {

namespace {
constexpr std::string_view kBom = "\xEF\xBB\xBF";
}

std::string_view without_bom(const std::string& text) {
    std::string_view v(text);
    if (v.substr(0, kBom.size()) == kBom) v.remove_prefix(kBom.size());
    return v;
}

void position_of(std::string_view text, size_t offset, int& line, int& column) {
    line = 1;
    column = 1;
    for (size_t i = 0; i < offset && i < text.size(); ++i) {
        if (text[i] == '\n' || (text[i] == '\r' && (i + 1 >= text.size() || text[i + 1] != '\n'))) {
            ++line;
            column = 1;
        } else if (text[i] != '\r' && (static_cast<unsigned char>(text[i]) & 0xC0) != 0x80) {
            ++column;  // columns count characters, not bytes
        }
    }
}

void parse_error(const std::string& origin, int line, int column, const std::string& message) {
    fail(MIEN_ERROR_PARSE, fmt::format("{}:{}:{}: {}", origin.empty() ? "<text>" : origin, line, column, message));
}

std::vector<TextLine> split_lines(const std::string& text, const std::string& origin) {
    const std::string_view v = without_bom(text);
    const size_t bad = first_invalid_utf8(v);
    if (bad != std::string_view::npos) {
        int line, column;
        position_of(v, bad, line, column);
        parse_error(origin, line, column, "the file is not UTF-8 text");
    }
    if (const size_t nul = v.find('\0'); nul != std::string_view::npos) {
        int line, column;
        position_of(v, nul, line, column);
        parse_error(origin, line, column, "the file holds a NUL byte: not a text file");
    }
    std::vector<TextLine> lines;
    size_t begin = 0;
    int number = 1;
    while (begin < v.size()) {
        size_t end = v.find_first_of("\r\n", begin);
        if (end == std::string_view::npos) end = v.size();
        lines.push_back({v.substr(begin, end - begin), number++});
        if (end < v.size() && v[end] == '\r' && end + 1 < v.size() && v[end + 1] == '\n') ++end;
        begin = end + 1;
    }
    return lines;
}

std::string_view trim(std::string_view s) {
    while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
    while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
    return s;
}

bool parse_number(std::string_view s, double& out) {
    if (s.empty() || s.size() > 64) return false;
    if (s.find_first_not_of("0123456789+-.eE") != std::string_view::npos) return false;  // no hex, nan, inf
    // A stream in the classic locale: "." is the decimal point whatever the host process (a
    // Blender with a translated interface) set as its C locale.
    std::istringstream in{std::string(s)};
    in.imbue(std::locale::classic());
    in >> out;
    return in && in.peek() == std::char_traits<char>::eof() && std::isfinite(out);
}

bool parse_int(std::string_view s, long& out) {
    if (s.empty()) return false;
    const auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), out);
    return ec == std::errc() && ptr == s.data() + s.size();
}

void finish_track(Track& track) {
    std::vector<Cue> kept;
    for (const Cue& c : track.cues) {
        if (!(c.end > c.start)) {
            track.notes.push_back(fmt::format("{}:{}: a cue of '{}' with no length ({:.3f} s) is skipped", track.origin,
                                              c.line, c.shape, c.start));
            continue;
        }
        if (!kept.empty() && c.start < kept.back().end - 1e-9)
            parse_error(track.origin, c.line, 1,
                        fmt::format("the cue of '{}' starts at {:.3f} s, before the cue of line {} ends ({:.3f} s)",
                                    c.shape, c.start, kept.back().line, kept.back().end));
        kept.push_back(c);
    }
    track.cues = std::move(kept);
    if (track.cues.empty()) parse_error(track.origin, 1, 1, "the track has no cue of any length");
    track.duration = std::max(track.duration, track.cues.back().end);
}

}  // namespace mien::lipsync
