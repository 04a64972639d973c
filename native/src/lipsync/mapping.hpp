// The lip-sync mapping file (TOML): for each mouth shape of a track's set, the viseme
// expression that shows it and the value ranges its channels must reach inside the cue, with
// the timing limits every track is held to. A character's file names a `base` (the shipped
// default) and overrides what differs. Errors name file:line:column, as requirement files do.
#pragma once

#include <map>
#include <string>
#include <utility>
#include <vector>

#include "lipsync/track.hpp"

namespace mien::lipsync {

struct ChannelRange {
    std::string channel;  // canonical (ARKit) name, resolved through the rig map
    double lo = 0, hi = 1;
};

struct ShapeMapping {
    std::string shape;
    std::string expression;  // "" for a shape shown by no action (rest)
    double intensity = 1;
    std::vector<ChannelRange> ranges;  // the first is the peak channel, where timing is measured
    bool closed = false;               // lips sealed: mouthClose <= jawOpen <= mouthClose + closed_tolerance
    std::string origin;                // the file and line that defined it
};

struct Timing {
    double min_hold = 0.120;        // seconds between mouth-shape changes
    double max_rate = 8;            // mouth-shape changes in any one second
    double tolerance = 0.045;       // seconds a peak may lie outside its cue
    double coarticulation = 0.100;  // seconds a viseme's release may overlap the next one's onset
    double closed_tolerance = 0.05; // jawOpen above mouthClose on a sealed mouth
};

struct Mapping {
    std::string origin;
    Timing timing;
    std::map<std::string, ShapeMapping> rhubarb, preston_blair;

    // The mapping of a cue's shape, or nullptr if the file maps none.
    const ShapeMapping* find(ShapeSet set, const std::string& shape) const;
};

Mapping parse_mapping(const std::string& text, const std::string& origin);
Mapping read_mapping_file(const std::string& path);

}  // namespace mien::lipsync
