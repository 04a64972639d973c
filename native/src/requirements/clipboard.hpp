// Copy and paste of a selection of keys (paper 3.6): a clip holds the selected keys of one or
// more channels with each channel's value profile, and the expression actions lying wholly
// inside the selection. Pasting pairs the clip's channels with the target's (by name through
// the rig map, or in order), maps values bilinearly (value_map.hpp) and times onto the target
// frame and duration, and makes the pasted keys a constrained change like an inserted
// expression: the posed requirements hold after it, the rest is repaired under the blocking
// policy, or it throws Error(MIEN_ERROR_CONFLICT) (the caller rolls the model back).
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "core/conflict.hpp"
#include "core/edit.hpp"
#include "core/model.hpp"
#include "core/value_map.hpp"
#include "requirements/state.hpp"

namespace mien {

struct ClipKey {
    double time = 0, value = 0;
};

struct ClipChannel {
    std::string name;
    ChannelProfile profile;
    std::vector<ClipKey> keys;  // strictly increasing times
};

// An expression action copied with the keys: its CPs as (channel, key) indices into the clip,
// in the expression's CP order.
struct ClipAction {
    std::string expression;
    double intensity = 1;
    int32_t choice = 0;
    uint64_t seed = 0;
    std::vector<std::pair<int32_t, int32_t>> keys;
};

struct Clip {
    double fps = 30;
    std::vector<ClipChannel> channels;
    std::vector<ClipAction> actions;

    // Throws Error(INVALID_ARGUMENT) naming the channel, key or action that is malformed.
    void validate() const;
    double first_time() const;
    double last_time() const;
};

// A channel's value profile: a loaded requirement file's [profile.<channel>], else its slider
// range and neutral.
ChannelProfile channel_profile(const Model& model, const RequirementsState& state, ChannelId c);

// The selected CPs (any channels, any order; each at most once) with their channels' profiles.
Clip copy_selection(const Model& model, const RequirementsState& state, const std::vector<CpId>& cps);

enum class Pairing : uint8_t {
    ByName,   // through the rig map; in order with `targets` when some name does not resolve
    InOrder,  // with `targets`, whatever the names
};

struct PasteOptions {
    double start = 0;     // frame of the clip's first key
    double duration = 0;  // frames from the first to the last key; 0 keeps the clip's
    bool overwrite_range = true;  // remove the target's keys within each pasted channel's span
    bool carry_actions = true;    // re-create the clip's expression actions on the pasted keys
    Pairing pairing = Pairing::ByName;
    std::vector<ChannelId> targets;
    // Profiles that replace the clip's (by clip channel name) or the target's (by target name;
    // otherwise channel_profile()).
    std::map<std::string, ChannelProfile> source_profiles, target_profiles;
};

struct PasteResult {
    std::vector<ChannelId> channels;        // per clip channel, the target
    std::vector<std::vector<CpId>> cps;     // per clip channel, its pasted keys
    std::vector<int64_t> actions;           // the expression actions re-created
    std::vector<std::string> dropped;       // why a clip action was not re-created
    double time_scale = 1;
};

PasteResult paste_clip(Model& model, RequirementsState& state, const Clip& clip, const PasteOptions& options,
                       BlockingPolicy policy, Conflict& conflict);

// Throws Error(INVALID_ARGUMENT) if a CP belongs to an expression action (single keys cannot
// leave one); `doing` says what was attempted.
void refuse_action_keys(const Model& model, const std::vector<CpId>& cps, const char* doing);

// First keep `set` where it is and repair around it; if that is ruled out, let `set` move too
// within the posed requirements. Throws Error(MIEN_ERROR_CONFLICT) with the first attempt's
// conflict when neither exists.
void settle_keeping_or_around(Model& model, const std::vector<CpId>& set, BlockingPolicy policy, Conflict& conflict);

}  // namespace mien
