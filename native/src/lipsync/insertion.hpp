// A track as storyboard requirements (paper 2.3: "requirements on mouth shapes at certain time
// moments") and the viseme actions that meet them. Each kept cue gets a viseme action whose
// peak is placed at the cue's target; the requirements are written as one requirement text
// (source storyboard, its own set) of local requirements on the actions' keys:
//   - the peak inside the cue widened by the tolerance, each mapped channel in its range there;
//   - a closed mouth (mouthClose <= jawOpen <= mouthClose + closed_tolerance) on closed shapes;
//   - between neighbouring changes: peaks at least the minimum hold apart, the next onset not
//     before the previous peak, and the previous release overlapping the next onset by at most
//     the coarticulation limit (neighbours overlap instead of snapping to neutral).
// Then the visemes are solved with the rest of the face held where it is. Removing the text's
// origin removes the actions and the requirements as one.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/conflict.hpp"
#include "core/model.hpp"
#include "core/solver.hpp"
#include "lipsync/mapping.hpp"
#include "lipsync/plan.hpp"
#include "lipsync/track.hpp"
#include "requirements/state.hpp"

namespace mien::lipsync {

struct InsertedViseme {
    size_t planned = 0;  // index into Plan::kept
    int64_t action = 0;
    CpId peak = -1;
};

struct Insertion {
    std::string origin, set;  // of the requirement text
    Plan plan;
    std::vector<InsertedViseme> visemes;
    std::string requirements;  // the text loaded
};

std::string origin_of(const Track& track);  // "lipsync:<track file>"
std::string set_of(const Track& track);     // "lipsync <file name>"

// Insert the visemes of a track starting at `start_frame` (the track's 0 s). An earlier
// insertion of the same track is removed first. Throws Error(MIEN_ERROR_CONFLICT) with
// `conflict` filled when the visemes cannot meet the requirements with the rest held.
Insertion insert_lipsync(Model& model, RequirementsState& state, const Track& track, const Mapping& mapping,
                         double start_frame, Choice choice, uint64_t seed, Conflict& conflict);

// Remove the actions and the requirement text of an insertion (by the text's origin). Throws
// Error(MIEN_ERROR_NOT_FOUND) when no such text is loaded.
void remove_lipsync(Model& model, RequirementsState& state, const std::string& origin);

}  // namespace mien::lipsync
