// Requirements (paper 2.3): where they come from (source), what they cover (scope), and the
// templates that turn them into constraints over the CPs that exist now. A template is
// re-expanded when CPs are added or removed, so constraints follow the keys (Figure 5).
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "core/constraint.hpp"

namespace mien {

using CpId = int64_t;
using ChannelId = int32_t;

enum class Source : uint8_t { Physical, Repertoire, Storyboard, Animator };
enum class Scope : uint8_t { General, Channel, Coupled, Expression, Local };

const char* to_string(Source source);
const char* to_string(Scope scope);
bool parse_source(const std::string& text, Source& out);  // "physical", "repertoire", ...

enum class VarKind : uint8_t { Time, Value };

// One variable of a tuple of CPs: the time or the value of the tuple's cp-th CP.
struct Slot {
    uint8_t cp = 0;
    VarKind kind = VarKind::Value;
};

// A constraint with its variables given as slots of a CP tuple.
struct ConstraintPattern {
    ConstraintKind kind = ConstraintKind::Range;
    uint8_t arity = 0;
    std::array<Slot, 4> slots{};
    Interval allowed;
    ExprPtr expr;  // General only
};

// The constraint `pattern` makes on one tuple of CPs of `requirement`; var_of(slot) is the
// variable the slot names in that tuple (the model's, or a local problem's).
template <class VarOfSlot>
Constraint instantiate(const ConstraintPattern& pattern, RequirementId requirement, VarOfSlot&& var_of) {
    Constraint c;
    c.kind = pattern.kind;
    c.arity = pattern.arity;
    c.allowed = pattern.allowed;
    c.expr = pattern.expr;
    c.requirement = requirement;
    for (int i = 0; i < pattern.arity; ++i) c.vars[i] = var_of(pattern.slots[i]);
    return c;
}

enum class TupleKind : uint8_t {
    EachCp,       // every CP of the channels: tuple (P)
    Consecutive,  // every pair of neighbouring CPs of a channel: tuple (P_j, P_j+1)
    Paired,       // CPs of two channels paired by index: tuple (A_j, B_j)
    Fixed,        // the given CPs: tuple (cps...)
};

struct Template {
    TupleKind tuples = TupleKind::EachCp;
    // EachCp / Consecutive: the channels covered (empty = every channel, also ones added later).
    // Paired: exactly two channels, A then B.
    std::vector<ChannelId> channels;
    // Only CPs whose time lies in this range when the template is expanded.
    Interval time_range = Interval::all();
    // Paired: insert CPs so both channels have a CP at each other's CP times (Example 2).
    bool align = false;
    std::vector<CpId> cps;  // Fixed
    std::vector<ConstraintPattern> patterns;
};

struct RequirementInfo {
    std::string name;
    std::string set;     // the named set it belongs to; posed and withdrawn together
    Source source = Source::Animator;
    Scope scope = Scope::Local;
    std::string origin;  // file or text it came from
    int line = 0;
    int column = 0;
    std::string description;  // one line, for explanations
};

}  // namespace mien
