#include "check/livelinkface.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <charconv>
#include <cstdint>
#include <cmath>
#include <cstring>
#include <fstream>
#include <sstream>
#include <unordered_set>

#include "check/utf8.hpp"
#include "core/error.hpp"

namespace mien {

namespace {

constexpr std::array<std::string_view, 9> kRotationColumns = {
    "HeadYaw", "HeadPitch", "HeadRoll", "LeftEyeYaw", "LeftEyePitch", "LeftEyeRoll",
    "RightEyeYaw", "RightEyePitch", "RightEyeRoll"};

[[noreturn]] void parse_error(const std::string& origin, size_t line, const std::string& what) {
    fail(MIEN_ERROR_PARSE, fmt::format("{}:{}: {}", origin, line, what));
}

// Split one line at commas (no quoting: Live Link Face never quotes).
void split(std::string_view line, std::vector<std::string_view>& out) {
    out.clear();
    size_t start = 0;
    while (true) {
        size_t comma = line.find(',', start);
        if (comma == std::string_view::npos) {
            out.push_back(line.substr(start));
            return;
        }
        out.push_back(line.substr(start, comma - start));
        start = comma + 1;
    }
}

std::string_view trim(std::string_view s) { return trim_livelinkface_field(s); }

}  // namespace

std::string_view trim_livelinkface_field(std::string_view s) {
    while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
    while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r')) s.remove_suffix(1);
    return s;
}

namespace {

// Decimals as Live Link Face writes them ("0.1234567", "-0.05"), parsed without the general
// algorithm: at most 15 digits, no exponent, so that the digits are an integer w < 2^53 and
// the value is w / 10^k with 10^k exact (k <= 22). One IEEE division of two exact doubles is
// correctly rounded, the value std::from_chars gives (Clinger's fast path). False, with `out`
// untouched, for anything else.
bool parse_plain_decimal(std::string_view s, double& out) {
    static constexpr double kPowers[] = {1e0,  1e1,  1e2,  1e3,  1e4,  1e5,  1e6,  1e7,  1e8,  1e9,  1e10, 1e11,
                                         1e12, 1e13, 1e14, 1e15, 1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22};
    size_t i = 0;
    const bool negative = !s.empty() && s[0] == '-';
    if (negative) ++i;
    uint64_t w = 0;
    int digits = 0, before = 0, after = -1;  // after: digits after the point, -1 without one
    for (; i < s.size(); ++i) {
        const char c = s[i];
        if (c >= '0' && c <= '9') {
            w = w * 10 + static_cast<uint64_t>(c - '0');
            if (++digits > 15) return false;
            if (after >= 0) ++after;
            else ++before;
        } else if (c == '.' && after < 0) {
            after = 0;
        } else {
            return false;
        }
    }
    if (before == 0 || after == 0) return false;  // ".5", "5.", "-": the general parser decides
    const double value = static_cast<double>(w) / kPowers[after < 0 ? 0 : after];
    out = negative ? -value : value;
    return true;
}

}  // namespace

bool parse_livelinkface_number(std::string_view s, double& out) {
    s = trim_livelinkface_field(s);
    if (s.empty()) return false;
    if (s.front() == '+') s.remove_prefix(1);
    if (parse_plain_decimal(s, out)) return true;
    auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), out);
    return ec == std::errc() && ptr == s.data() + s.size() && std::isfinite(out);
}

bool parse_livelinkface_count(std::string_view s, long& out) {
    if (s.empty() || s.size() > 9) return false;
    auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), out);
    return ec == std::errc() && ptr == s.data() + s.size() && out >= 0;
}

bool parse_livelinkface_timecode(std::string_view s, double& seconds) {
    s = trim_livelinkface_field(s);
    std::array<std::string_view, 4> parts;
    for (int i = 0; i < 3; ++i) {
        size_t colon = s.find(':');
        if (colon == std::string_view::npos) return false;
        parts[static_cast<size_t>(i)] = s.substr(0, colon);
        s.remove_prefix(colon + 1);
    }
    parts[3] = s;
    long h = 0, m = 0, sec = 0;
    if (!parse_livelinkface_count(parts[0], h) || !parse_livelinkface_count(parts[1], m) ||
        !parse_livelinkface_count(parts[2], sec))
        return false;
    if (m >= 60 || sec >= 60) return false;
    double ff = 0;
    std::string_view f = parts[3];
    if (f.empty() || f.front() == '-' || f.front() == '+') return false;
    auto [ptr, ec] = std::from_chars(f.data(), f.data() + f.size(), ff);
    if (ec != std::errc() || ptr != f.data() + f.size() || !(ff >= 0) || !(ff < kLiveLinkTimecodeFps)) return false;
    seconds = static_cast<double>(h) * 3600.0 + static_cast<double>(m) * 60.0 + static_cast<double>(sec) +
              ff / kLiveLinkTimecodeFps;
    return true;
}

bool livelinkface_is_rotation_column(std::string_view name) {
    for (std::string_view r : kRotationColumns)
        if (r == name) return true;
    return false;
}

LiveLinkHeader parse_livelinkface_header(std::string_view line, const std::string& origin) {
    LiveLinkHeader header;
    std::vector<std::string_view> fields;
    split(line, fields);
    if (fields.size() < 3 || trim(fields[0]) != "Timecode" || trim(fields[1]) != "BlendShapeCount")
        parse_error(origin, 1,
                    fmt::format("not a Live Link Face take: the header must start with "
                                "'Timecode,BlendShapeCount,' and name the blendshapes, found '{}'",
                                line.substr(0, 60)));
    header.columns = fields.size();
    std::unordered_set<std::string_view> seen;
    for (size_t i = 2; i < header.columns; ++i) {
        std::string_view name = trim(fields[i]);
        if (name.empty()) parse_error(origin, 1, fmt::format("column {} has no name", i + 1));
        if (size_t bad = first_invalid_utf8(name); bad != std::string_view::npos)
            parse_error(origin, 1, fmt::format("the name of column {}, '{}', is not UTF-8 (byte {} is 0x{:02X}; bytes that "
                                               "are not UTF-8 are shown as \\xNN)",
                                               i + 1, escape_invalid_utf8(name), bad + 1,
                                               static_cast<unsigned char>(name[bad])));
        if (!seen.insert(name).second) parse_error(origin, 1, fmt::format("column '{}' appears twice", name));
        if (livelinkface_is_rotation_column(name)) continue;
        header.blend_columns.push_back(i);
        header.channels.emplace_back(name);
    }
    if (header.channels.empty()) parse_error(origin, 1, "the header names no blendshape column");
    return header;
}

LiveLinkTake parse_livelinkface_csv(std::string_view text, const std::string& origin, double fps) {
    if (!(fps > 0) || !std::isfinite(fps)) fail(MIEN_ERROR_INVALID_ARGUMENT, fmt::format("{}: fps must be a positive number", origin));
    if (text.size() >= 3 && std::memcmp(text.data(), "\xEF\xBB\xBF", 3) == 0) text.remove_prefix(3);
    if (text.size() >= 2 && (std::memcmp(text.data(), "\xFF\xFE", 2) == 0 || std::memcmp(text.data(), "\xFE\xFF", 2) == 0))
        parse_error(origin, 1, "the file is UTF-16 text (it starts with a UTF-16 byte-order mark); Live Link Face "
                               "takes are UTF-8: save it as UTF-8");
    if (size_t nul = text.find('\0'); nul != std::string_view::npos) {
        const size_t line = 1 + static_cast<size_t>(std::count(text.begin(), text.begin() + static_cast<std::ptrdiff_t>(nul), '\n'));
        parse_error(origin, line, fmt::format("a NUL byte at offset {}: not a text file (or UTF-16 text without a "
                                              "byte-order mark); Live Link Face takes are UTF-8 text", nul));
    }

    LiveLinkTake take;
    take.origin = origin;
    std::vector<std::string_view> fields;
    size_t line_no = 0;
    size_t pos = 0;
    auto next_line = [&](std::string_view& line) -> bool {
        if (pos >= text.size()) return false;
        size_t nl = text.find('\n', pos);
        if (nl == std::string_view::npos) nl = text.size();
        line = text.substr(pos, nl - pos);
        if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
        pos = nl + 1;
        ++line_no;
        return true;
    };

    std::string_view line;
    if (!next_line(line) || trim(line).empty())
        parse_error(origin, 1, "empty file: expected the Live Link Face header 'Timecode,BlendShapeCount,...'");
    const LiveLinkHeader header = parse_livelinkface_header(line, origin);
    const size_t columns = header.columns;
    const std::vector<size_t>& blend_columns = header.blend_columns;
    take.channels = header.channels;
    take.values.resize(take.channels.size());

    double t0 = 0, previous_t = 0;
    bool have_first = false;
    std::string previous_tc;
    std::vector<double> row(take.channels.size());
    while (next_line(line)) {
        if (trim(line).empty()) continue;  // blank lines (a trailing newline) carry nothing
        ++take.rows;
        split(line, fields);
        if (fields.size() < 2)
            parse_error(origin, line_no, fmt::format("expected {} comma-separated fields, found 1", columns));
        double t = 0;
        if (!parse_livelinkface_timecode(fields[0], t))
            parse_error(origin, line_no,
                        fmt::format("bad timecode '{}' (expected HH:MM:SS:FF.fff at 60 fps)", trim(fields[0])));
        long count = 0;
        if (!parse_livelinkface_count(trim(fields[1]), count))
            parse_error(origin, line_no, fmt::format("bad BlendShapeCount '{}' (expected a whole number)", trim(fields[1])));
        if (count == 0) {
            ++take.untracked;  // tracking lost: no values
            continue;
        }
        if (fields.size() != columns)
            parse_error(origin, line_no, fmt::format("expected {} comma-separated fields as in the header, found {}",
                                                     columns, fields.size()));
        if (have_first) {
            // Past midnight the timecode starts again from 00:00:00.
            if (t < previous_t - 43200.0) t += 86400.0 * std::ceil((previous_t - t) / 86400.0);
            if (!(t > previous_t))
                parse_error(origin, line_no,
                            fmt::format("timecode {} is not later than the previous tracked row's {}", trim(fields[0]),
                                        previous_tc));
        }
        // The sample's own time, in frames: nothing is rounded onto a frame, so no sample is lost
        // at any frame rate (the micro-frame rounding only removes the noise of the arithmetic).
        double frame = have_first ? 1.0 + std::round((t - t0) * fps * 1e6) / 1e6 : 1.0;
        for (size_t k = 0; k < blend_columns.size(); ++k) {
            double v = 0;
            std::string_view field = fields[blend_columns[k]];
            if (!parse_livelinkface_number(field, v))
                parse_error(origin, line_no,
                            fmt::format("column {} ({}): '{}' is not a number", blend_columns[k] + 1, take.channels[k],
                                        trim(field)));
            float f = static_cast<float>(v);
            if (!std::isfinite(f))
                parse_error(origin, line_no,
                            fmt::format("column {} ({}): '{}' is out of range", blend_columns[k] + 1, take.channels[k],
                                        trim(field)));
            row[k] = static_cast<double>(f);
        }
        // Only at an absurdly low frame rate can two timecodes meet on one micro-frame.
        if (!take.frames.empty() && !(frame > take.frames.back()))
            parse_error(origin, line_no,
                        fmt::format("timecode {} falls on the previous tracked row's time at {} fps", trim(fields[0]), fps));
        previous_t = t;
        previous_tc = std::string(trim(fields[0]));
        if (!have_first) {
            have_first = true;
            t0 = t;
        }
        take.frames.push_back(frame);
        take.lines.push_back(line_no);
        for (size_t k = 0; k < blend_columns.size(); ++k) take.values[k].push_back(row[k]);
    }
    if (take.frames.empty())
        parse_error(origin, line_no == 0 ? 1 : line_no,
                    take.rows == 0 ? "the take has a header but no rows" : "the take has no tracked row (BlendShapeCount is 0 everywhere)");
    return take;
}

LiveLinkTake read_livelinkface_csv(const std::string& path, double fps) {
    std::ifstream in(path, std::ios::binary);
    if (!in) fail(MIEN_ERROR_IO, fmt::format("{}: cannot open file: {}", path, std::strerror(errno)));
    std::ostringstream buffer;
    buffer << in.rdbuf();
    if (in.bad()) fail(MIEN_ERROR_IO, fmt::format("{}: cannot read file", path));
    std::string text = buffer.str();
    return parse_livelinkface_csv(text, path, fps);
}

}  // namespace mien
