// Reader for Live Link Face takes (Epic's iPhone ARKit face capture app, CSV export).
//
// Header: Timecode,BlendShapeCount,EyeBlinkLeft,...,TongueOut,HeadYaw,...,RightEyeRoll.
// The timecode is HH:MM:SS:FF.fff counted at 60 fps (a sample every 2 timecode frames: 30 Hz).
// Rows where tracking was lost have BlendShapeCount 0 and are skipped. A row's frame is
// 1 + (t - t0) * fps with t0 the first tracked row's time, not rounded: every tracked row is a
// key at its own (possibly sub-frame) time, whatever the frame rate.
// Only blendshape columns become channels (domain [0, 1], neutral 0); the head and eye
// rotations are not shape keys and are left out. Values are stored as 32-bit floats, which is
// what ARKit measures and what Blender keeps, so a take read from CSV and the same take read
// from a .blend hold identical numbers.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

namespace mien {

struct LiveLinkTake {
    std::string origin;                     // file name (or text label) for messages
    std::vector<std::string> channels;      // blendshape column names, in file order
    std::vector<double> frames;             // one per kept row, strictly increasing
    std::vector<std::vector<double>> values;  // [channel][row]
    size_t rows = 0;          // data rows in the file
    size_t untracked = 0;     // rows skipped because tracking was lost
    std::vector<size_t> lines;  // file line of each kept row (1 = header)
};

inline constexpr double kLiveLinkTimecodeFps = 60.0;

// Throws mien::Error: MIEN_ERROR_IO if the file cannot be read, MIEN_ERROR_PARSE with
// "file:line: what is wrong" if it is not a Live Link Face take (UTF-16 or binary files, column
// names that are not UTF-8 included). Messages may quote bytes of the file that are not UTF-8;
// escape them (check/utf8.hpp) before they reach a report.
LiveLinkTake read_livelinkface_csv(const std::string& path, double fps = 30.0);
LiveLinkTake parse_livelinkface_csv(std::string_view text, const std::string& origin, double fps = 30.0);

// The header line: its number of columns, the blendshape columns' names and field indices.
// Throws MIEN_ERROR_PARSE ("origin:1: what is wrong") as the reader does.
struct LiveLinkHeader {
    size_t columns = 0;
    std::vector<std::string> channels;
    std::vector<size_t> blend_columns;  // field index of each channel
};
LiveLinkHeader parse_livelinkface_header(std::string_view line, const std::string& origin);

// The reader's fields, shared with the column reader (livelinkface_columns.hpp) so that both read
// identical numbers: a timecode HH:MM:SS:FF[.fff] at 60 fps in seconds; a BlendShapeCount (a
// whole number of at most 9 digits); a value (finite, an optional '+', blanks around it).
bool parse_livelinkface_timecode(std::string_view field, double& seconds);
bool parse_livelinkface_count(std::string_view field, long& out);
bool parse_livelinkface_number(std::string_view field, double& out);
// A field without the blanks around it (and a carriage return at its end).
std::string_view trim_livelinkface_field(std::string_view field);

// True for the non-blendshape columns (head and eye rotations).
bool livelinkface_is_rotation_column(std::string_view name);

}  // namespace mien
