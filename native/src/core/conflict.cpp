// Explanations: the minimal conflicting subset of requirements (deletion filtering), the
// messages that name keys and requirements, and an edit's explanation of a refused change.
#include "core/conflict.hpp"

#include <algorithm>
#include <fmt/format.h>
#include <unordered_set>

#include "core/domain_store.hpp"
#include "core/edit.hpp"
#include "core/propagator.hpp"
#include "core/solver.hpp"
#include "mien/mien.h"

namespace mien {

std::string describe_cp(const Model& m, CpId id) {
    return fmt::format("'{}' key at frame {:g}", m.channel(m.cp(id).channel).name, m.cp_time(id));
}

std::string join_requirements(const Model& m, const std::vector<RequirementId>& ids) {
    std::string out;
    for (RequirementId r : ids) {
        if (!out.empty()) out += "; ";
        out += m.requirement_label(r);
    }
    return out;
}

Conflict inexact_conflict(const Model& model, ConstraintId c) {
    const Constraint& k = model.constraint(c);
    std::string next_to = "a protected key";
    for (int i = 0; i < k.arity; ++i) {
        const Variable& x = model.var(k.vars[i]);
        if (x.exact != model.grid_value(k.vars[i])) {
            next_to = fmt::format("{}, whose protected {} {:.7g} lies between grid points", describe_cp(model, x.cp),
                                  x.kind == VarKind::Time ? "time" : "value", x.exact);
            break;
        }
    }
    Conflict conflict;
    conflict.requirements = {k.requirement};
    conflict.message = fmt::format("no repair on the grid meets {} exactly next to {}",
                                   join_requirements(model, conflict.requirements), next_to);
    return conflict;
}

void Edit::explain(const std::vector<int64_t>& times, const std::vector<int64_t>& values, bool at_grab) {
    conflict_ = Conflict{};
    conflict_.cps = grabbed_;
    std::vector<std::pair<VarId, int64_t>> set_values;
    if (!at_grab) {
        for (size_t i = 0; i < grabbed_.size(); ++i) {
            const ControlPoint& p = model_.cp(grabbed_[i]);
            if (is_set(p.time_var)) set_values.push_back({p.time_var, times[i]});
            if (is_set(p.value_var)) set_values.push_back({p.value_var, values[i]});
        }
    }
    std::vector<VarId> free = free_vars_;
    if (at_grab) free.insert(free.end(), set_vars_.begin(), set_vars_.end());
    conflict_.requirements = minimal_conflict(model_, set_values, free, kExplainBudget);
    conflict_.involves_change = !at_grab;
    std::string what;
    for (size_t i = 0; i < grabbed_.size() && i < 3; ++i) {
        if (!what.empty()) what += ", ";
        what += describe_cp(model_, grabbed_[i]);
    }
    if (grabbed_.size() > 3) what += fmt::format(" and {} more", grabbed_.size() - 3);
    std::string policy;
    if (policy_.flags & MIEN_BLOCK_LOCAL) policy += fmt::format(" local window {:g} frames;", policy_.window);
    if (policy_.flags & MIEN_BLOCK_LEFT_TO_RIGHT) policy += " left to right;";
    if (policy_.flags & MIEN_BLOCK_KEEP_TIMING) policy += " keep timing;";
    if (policy_.flags & MIEN_BLOCK_KEEP_VALUES) policy += " keep values;";
    if (!policy.empty()) policy.pop_back();
    const std::string reqs = conflict_.requirements.empty() ? std::string("the blocking policy leaves no room")
                                                            : join_requirements(model_, conflict_.requirements);
    if (at_grab)
        conflict_.message = fmt::format("the animation around {} already violates: {} (blocking:{})", what, reqs, policy);
    else
        conflict_.message = fmt::format("no acceptable repair for moving {}: it conflicts with {} (blocking:{})", what,
                                        reqs, policy.empty() ? " none" : policy);
}
std::vector<RequirementId> minimal_conflict(const Model& model, const std::vector<std::pair<VarId, int64_t>>& set_values,
                                            const std::vector<VarId>& free_vars, int64_t budget) {
    std::unordered_set<RequirementId> involved_set;
    auto collect = [&](VarId v) {
        for (ConstraintId c : model.constraints_of(v)) {
            RequirementId r = model.constraint(c).requirement;
            if (r != kBuiltinOrdering) involved_set.insert(r);
        }
    };
    for (const auto& [v, value] : set_values) collect(v);
    for (VarId v : free_vars) collect(v);
    std::vector<RequirementId> candidates(involved_set.begin(), involved_set.end());
    std::sort(candidates.begin(), candidates.end());

    auto solvable = [&](const std::vector<RequirementId>& active) {
        std::unordered_set<RequirementId> on(active.begin(), active.end());
        DomainStore store(model, DomainStore::Default::Current);
        Propagator propagator(model);
        propagator.set_filter([&](ConstraintId c) {
            RequirementId r = model.constraint(c).requirement;
            return r == kBuiltinOrdering || on.count(r) > 0;
        });
        for (VarId v : free_vars) store.init(v, model.var(v).base_lo, model.var(v).base_hi);
        for (const auto& [v, value] : set_values) store.init(v, value, value);
        for (VarId v : free_vars) propagator.enqueue_var(v);
        for (const auto& [v, value] : set_values) propagator.enqueue_var(v);
        if (propagator.run(store) != kNoConstraint) return false;
        SolveRequest request;
        request.choice = Choice::Best;
        request.budget = budget;
        request.order = free_vars;
        for (VarId v : free_vars) request.preferred.push_back(model.var(v).value);
        SolveResult r = find_solution(model, store, propagator, request);
        return r.status != SolveStatus::NoSolution;  // giving up counts as "maybe solvable"
    };
    if (solvable(candidates)) return {};
    // Deletion filtering: drop each requirement whose absence keeps the problem unsolvable.
    std::vector<RequirementId> core = candidates;
    for (RequirementId r : candidates) {
        std::vector<RequirementId> without;
        for (RequirementId x : core)
            if (x != r) without.push_back(x);
        if (!solvable(without)) core = std::move(without);
    }
    return core;
}

}  // namespace mien
