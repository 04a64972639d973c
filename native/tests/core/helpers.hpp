// Small builders shared by the core tests.
#pragma once

#include <vector>

#include "core/model.hpp"
#include "core/repair.hpp"

namespace mien::testing {

inline ConstraintPattern pattern(ConstraintKind kind, std::vector<Slot> slots, Interval allowed) {
    ConstraintPattern p;
    p.kind = kind;
    p.arity = static_cast<uint8_t>(slots.size());
    for (size_t i = 0; i < slots.size(); ++i) p.slots[i] = slots[i];
    p.allowed = allowed;
    return p;
}

inline Slot T(uint8_t cp) { return {cp, VarKind::Time}; }
inline Slot V(uint8_t cp) { return {cp, VarKind::Value}; }

// A test requirement's name, set and scope.
inline RequirementInfo test_info(const std::string& name, Scope scope) {
    RequirementInfo info;
    info.name = name;
    info.set = "test";
    info.scope = scope;
    return info;
}

// A requirement over explicit CPs (local scope), one constraint.
inline RequirementId fixed(Model& m, const std::string& name, std::vector<CpId> cps, ConstraintKind kind,
                           std::vector<Slot> slots, Interval allowed) {
    const RequirementInfo info = test_info(name, Scope::Local);
    Template t;
    t.tuples = TupleKind::Fixed;
    t.cps = std::move(cps);
    t.patterns.push_back(pattern(kind, std::move(slots), allowed));
    return m.add_requirement(info, t);
}

inline RequirementId each_channel(Model& m, const std::string& name, TupleKind tuples, std::vector<ChannelId> channels,
                                  ConstraintKind kind, std::vector<Slot> slots, Interval allowed) {
    const RequirementInfo info = test_info(name, channels.empty() ? Scope::General : Scope::Channel);
    Template t;
    t.tuples = tuples;
    t.channels = std::move(channels);
    t.patterns.push_back(pattern(kind, std::move(slots), allowed));
    return m.add_requirement(info, t);
}

// A coupled requirement pairing the CPs of channels a and b (paper Example 2), one constraint
// per pattern and pair; `align` inserts partners so that both have a CP at each other's times.
inline RequirementId coupled(Model& m, const std::string& name, ChannelId a, ChannelId b,
                             std::vector<ConstraintPattern> patterns, bool align = false,
                             Interval range = Interval::all()) {
    const RequirementInfo info = test_info(name, Scope::Coupled);
    Template t;
    t.tuples = TupleKind::Paired;
    t.channels = {a, b};
    t.time_range = range;
    t.align = align;
    t.patterns = std::move(patterns);
    return m.add_requirement(info, t);
}

// Does every alive constraint hold at the model's current (grid) values?
inline bool all_satisfied(const Model& m) {
    for (ConstraintId c = 0; c < m.constraint_count(); ++c) {
        const Constraint& k = m.constraint(c);
        if (!k.alive) continue;
        double x[4];
        for (int i = 0; i < k.arity; ++i) x[i] = m.var(k.vars[i]).exact;
        if (!k.satisfied(x, 1e-9)) return false;
    }
    return true;
}

}  // namespace mien::testing
