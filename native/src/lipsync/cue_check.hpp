// Checking an animation against a track: is each kept cue's mouth shape reached inside the cue
// (widened by the tolerance), every mapped channel in its range at one moment, the lips sealed
// on closed shapes, and no sooner than the minimum hold after the previous change was reached?
// Pauses (rest cues at least `min_pause` long) must show the rest shape. The animation is read
// at its keys, straight between them: a Blender curve with auto-clamped handles has its
// extremes at the keys, and a capture has a key per sample.
#pragma once

#include <string>
#include <vector>

#include "core/model.hpp"
#include "lipsync/mapping.hpp"
#include "lipsync/plan.hpp"
#include "lipsync/track.hpp"
#include "requirements/state.hpp"

namespace mien::lipsync {

// Rest cues shorter than this are not checked: the mouth passes through them.
inline constexpr double kMinPause = 0.25;  // seconds

struct CueCheck {
    size_t cue = 0;       // index into the track's cues
    bool rest = false;
    bool met = false;
    double at = 0;        // frames: where the shape is first reached (met only)
    std::string reason;   // why not (missed only)
};

struct TrackCheck {
    Plan plan;
    std::vector<CueCheck> cues;  // the kept cues, then the checked pauses, each in time order
    size_t missed = 0;
};

TrackCheck check_track(const Model& model, const RequirementsState& state, const Track& track, const Mapping& mapping,
                       double start_frame);

}  // namespace mien::lipsync
