// A speech timing track: the mouth shapes of a spoken line and when each is shown, as read
// from a lip-sync tool's output (Rhubarb Lip Sync, Papagayo, Moho switch files).
#pragma once

#include <string>
#include <vector>

namespace mien::lipsync {

// The mouth-shape names a track uses. Rhubarb names its shapes A-H and X (Preston Blair's
// mouths named alphabetically); Papagayo and Moho use Preston Blair's names (AI, O, E, U, etc,
// L, WQ, MBP, FV, rest).
enum class ShapeSet { Rhubarb, PrestonBlair };

const char* to_string(ShapeSet set);
bool is_shape_of(ShapeSet set, const std::string& shape);
bool is_rest(const std::string& shape);  // X, rest: the idle closed mouth of pauses

struct Cue {
    double start = 0, end = 0;  // seconds from the track's start; end > start
    std::string shape;
    int line = 0;  // of the file, for messages
};

struct Track {
    std::string origin;  // the file's name, as messages name it
    std::string format;  // rhubarb-tsv, rhubarb-json, rhubarb-xml, papagayo-pgo, papagayo-pg2, moho-dat
    ShapeSet shapes = ShapeSet::Rhubarb;
    std::string sound;   // the sound file the track names, as written ("" if none)
    double duration = 0; // seconds: the end of the last cue
    double fps = 0;      // the frame rate of a frame-based format, 0 for one in seconds
    std::vector<Cue> cues;  // in time order, contiguous or with gaps, never overlapping
    std::vector<std::string> notes;  // what the reader had to decide (lost cues, overlaps)
};

}  // namespace mien::lipsync
