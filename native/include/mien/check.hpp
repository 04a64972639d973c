// Checking takes against requirement files: what mien-check does besides its command line.
//
// A take is a Live Link Face recording read natively (read_livelinkface) or a scene's shape-key
// channels filled in by the caller (a Blender export, with its curves between keys). check_take
// checks it against the requirement files of the settings and returns the report of that take,
// the JSON entry mien-check prints and writes (violation records, counts, gaps, the requirement
// list; docs/notes/mien-check.md). A .csv take is checked on columns where the requirements
// allow it, else on the engine's model; both give the same report.
//
// Errors: bad input (a take or requirement file that cannot be read or is malformed, an empty
// requirement set, keys the engine refuses, a bad lip-sync track or mapping) throws InputError,
// whose message names the file (and line) and what is wrong; running out of memory throws
// std::bad_alloc. Nothing else is thrown, whatever the input. Texts in a report may hold bytes
// that are not UTF-8 (from file names and values): escape them (mien/utf8.hpp) before they
// reach JSON or a terminal.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace mien {

struct TakeColumns;  // a .csv take held as columns (opaque here)

namespace check {

// Bad input; the message says what is wrong (mien-check reports the input with exit status 2).
class InputError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

// One shape-key channel: its slider range, neutral value and keys.
struct Channel {
    std::string name;
    double value_min = 0, value_max = 1, neutral = 0;
    std::vector<double> times, values;
    // A scene only, what the curve does between keys (mien_check_curves): the keys as
    // (frame, value) pairs, Bezier handles and the interpolation of each segment when the curve
    // has Bezier segments, and the host's samples of the segments the checker does not evaluate.
    std::vector<double> co, handle_left, handle_right, samples;
    std::vector<int32_t> interpolation;
};

struct Take {
    std::string kind;  // "csv" or "blend"
    std::string object;
    double fps = 30;
    std::vector<Channel> channels;
    std::vector<std::string> notes;
    nlohmann::ordered_json extra = nlohmann::ordered_json::object();  // per-kind facts for the report
    // A .csv take read into columns: its channels hold names only, the keys are here.
    std::shared_ptr<const TakeColumns> columns;
};

// What every take is checked against.
struct Settings {
    std::vector<std::string> requirement_files;
    std::optional<std::filesystem::path> expressions;  // the expression library (folder or file), if any
    bool expressions_needed = false;  // load it (needs_expression_library)
    bool allow_empty = false;         // an empty requirement set is not an error
    bool slider_check = true;         // report keys outside their slider range
    bool columns = true;              // check .csv takes on columns where they can be
    // A speech timing track and its mapping: the cues the animation must show.
    std::string lipsync_track, lipsync_map;
    std::optional<double> lipsync_start;  // the frame of the track's 0 s (default: the time origin)
    // Called after each phase of a check with what was done (mien-check --timings); may be
    // called from several threads when takes are checked at once.
    std::function<void(const std::string&)> progress;
};

// A Live Link Face .csv take at `fps` (every tracked row a key at its own time). `columns`:
// held as columns for the column checker where the file allows it. Throws InputError.
Take read_livelinkface(const std::string& path, double fps, bool columns);

// Whether the settings' requirement files (or lip-sync) can use the expression library, which
// costs more to load than checking a short take.
bool needs_expression_library(const Settings& settings);

// The report of one take (see above). `last`: no take is checked after it in this process, so
// its model may be left to the process's end (freeing it costs a third of a check). Safe to
// call for several takes at once on threads of their own. Throws InputError.
nlohmann::ordered_json check_take(Take& take, const Settings& settings, size_t& keys, bool last);

}  // namespace check
}  // namespace mien
