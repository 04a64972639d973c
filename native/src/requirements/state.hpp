// What the requirements layer keeps beside the core model: the texts it loaded (so they can
// be saved, reloaded and explained), the rig map, the expression library, the expression
// actions and local constraints made through the C ABI. Plain values, so a copy is a deep copy
// (the C ABI copies it to roll a failed call back).
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "core/model.hpp"
#include "core/value_map.hpp"
#include "requirements/constraint_text.hpp"
#include "requirements/rig_map.hpp"

namespace mien {

// A constraint string of a file with where it was written.
struct PlacedConstraint {
    ConstraintText text;
    int line = 0, column = 0;  // of the string's first character
};

// One abstract channel of an expression and its CPs' preferred (default) positions.
struct ExpressionChannel {
    std::string alias;     // CP names are alias + index from 1: R1, R2, ...
    std::string channel;   // canonical channel name, resolved through the rig map on insert
    std::vector<Quantity> times;  // relative to the start of the action
    std::vector<double> values;
    double value_min = 0, value_max = 1;
    int line = 0;                               // of the [cps.NAME] header
    int channel_line = 0, channel_column = 0;  // of the channel name (for rig-map errors)
};

struct ExpressionDef {
    std::string name, description, origin, text;
    std::vector<std::string> references;
    bool snapshot = false;
    std::vector<ExpressionChannel> channels;
    std::vector<PlacedConstraint> constraints;
    Quantity span;        // every CP lies within [start, start + span]
    std::string set = "expressions";
    Source source = Source::Repertoire;
    int line = 1;
    // Filled when loaded into a model (at its fps): the duration range in frames.
    double duration_min = 0, duration_max = 0;

    int cp_count() const;
    // Position of a CP name ("R2", or "R" when that channel has one CP) in the flattened CP
    // list (channels in order, CPs in order); -1 if there is no such CP.
    int find_cp(const std::string& ref) const;
    int channel_of(int cp) const;  // index into channels
    int index_in_channel(int cp) const;
    std::string cp_name(int cp) const;
};

// A requirement of scope "expression" from a requirement file: applied to every action of
// its expression, those present when it is loaded and those inserted later.
struct ExpressionRule {
    RequirementInfo info;
    std::string expression;
    std::vector<PlacedConstraint> constraints;
    bool posed = true;
};

struct LoadedText {
    std::string origin, text;
    std::vector<RequirementId> requirements;  // in the order the file produced them; -1 = removed
    std::vector<ExpressionRule> rules;
    // Per local requirement of the text, in file order: the CPs it was bound to (in the order
    // of its 'cps' names); empty if it was not bound (its CPs were gone when restoring).
    std::vector<std::vector<CpId>> local_cps;
    // The file's `max_gap` (frames): the longest stretch a checked take may go without keys.
    std::optional<double> max_gap;
    int max_gap_line = 0;
    // The file's [profile.<channel>] tables: a channel's value profile for copy and paste.
    struct Profile {
        ChannelId channel = -1;
        ChannelProfile profile;
        int line = 0;
    };
    std::vector<Profile> profiles;
};

// How a restored text binds its local requirements: to the CPs saved with the state (they
// may have moved away from the "channel@time" the file names), or not at all (gone: the CPs
// had been deleted; the requirement is recorded as removed). An empty `cps` resolves the
// file's "channel@time" as on a first load.
struct LocalBinding {
    bool gone = false;
    std::vector<CpId> cps;
};

struct ExpressionAction {
    int64_t id = 0;
    std::string expression;
    double start = 0;  // frames
    int32_t choice = 0;
    uint64_t seed = 0;
    double intensity = 1;
    std::vector<CpId> cps;  // in the expression's CP order
    RequirementId requirement = -1;  // the expression's own constraints
    // Requirements added for it by expression rules: (origin, rule index) -> requirement.
    struct RuleRequirement {
        std::string origin;
        size_t rule = 0;
        RequirementId requirement = -1;
    };
    std::vector<RuleRequirement> rule_requirements;
};

struct LocalConstraint {
    RequirementId requirement = -1;
    std::string name;
    int32_t kind = 0;
    std::vector<CpId> cps;
    double lo = 0, hi = 0;
};

struct RequirementsState {
    std::vector<LoadedText> texts;
    RigMap rig;
    std::map<std::string, ExpressionDef> expressions;
    std::vector<ExpressionAction> actions;
    int64_t next_action = 1;
    std::vector<LocalConstraint> locals;
    // The frame at which times written in seconds count from (`during`, "channel@2s"): a checked
    // take's first frame. Frames ("48", "48f") are frames as shown whatever the origin.
    double time_origin = 0;

    LoadedText* find_text(const std::string& origin);
    // The profile a loaded requirement file gives the channel (the file loaded last wins).
    std::optional<ChannelProfile> file_profile(ChannelId channel) const;
    ExpressionAction* find_action(int64_t id);
    // Forget a requirement that was removed from the model (in texts, actions and locals).
    void forget_requirement(RequirementId id);
};

}  // namespace mien
