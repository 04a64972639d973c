// Which cues of a track become mouth-shape changes: consecutive cues of one shape are one
// change, rest cues are shown by no action, and a cue that would change the mouth sooner than
// the minimum hold after the previous change, or more often than the maximum rate, is dropped
// (that is the flicker animators ask their trackers to remove). Each kept cue gets a target
// frame for its viseme's peak: the cue's middle, later if the hold requires, never outside the
// cue widened by the tolerance.
#pragma once

#include <string>
#include <vector>

#include "lipsync/mapping.hpp"
#include "lipsync/track.hpp"

namespace mien::lipsync {

struct PlannedCue {
    size_t cue = 0;               // index into the track's cues (the first of merged ones)
    const ShapeMapping* mapping = nullptr;
    double start = 0, end = 0;    // frames, the cue (merged) as placed
    double window_lo = 0, window_hi = 0;  // frames: where the peak may lie (cue +- tolerance)
    double target = 0;            // frames, on the time grid
};

struct DroppedCue {
    size_t cue = 0;
    std::string reason;
};

struct Plan {
    std::vector<PlannedCue> kept;   // mouth-shape changes shown by a viseme
    std::vector<PlannedCue> rests;  // rest cues (checked, no action)
    std::vector<DroppedCue> dropped;
    double hold_frames = 0;         // the minimum hold on the grid (rounded up)
};

// `start_frame`: the frame the track's 0 s falls on. `time_step`: the model's time grid.
// Throws Error(MIEN_ERROR_NOT_FOUND) naming the cue's line when the mapping has no entry for a
// shape of the track.
Plan plan_cues(const Track& track, const Mapping& mapping, double fps, double start_frame, double time_step);

}  // namespace mien::lipsync
