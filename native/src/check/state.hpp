// What the checker keeps on a model between calls: sampled curve values per channel, sent by
// mien_check_samples and consumed by the next mien_check_json (between-key checks).
#pragma once

#include <map>
#include <vector>

#include "core/requirement.hpp"

namespace mien {

struct CheckSamples {
    std::vector<double> times;   // strictly increasing
    std::vector<double> values;  // the curve's value at each time (as the host evaluated it)
};

struct CheckState {
    // Per channel; a new mien_check_samples call for a channel replaces its samples, and
    // mien_check_json clears all of them (samples describe the curve at the time they were
    // taken, so they are never reused for a later, possibly edited, animation).
    std::map<ChannelId, CheckSamples> samples;
};

}  // namespace mien
