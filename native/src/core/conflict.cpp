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
    const ConstraintCore& k = model.core(c);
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
    conflict.reason = ConflictReason::Inexact;
    conflict.requirements = {k.requirement};
    conflict.message = fmt::format("no repair on the grid meets {} exactly next to {}",
                                   join_requirements(model, conflict.requirements), next_to);
    return conflict;
}

const char* to_string(ConflictReason reason) {
    switch (reason) {
        case ConflictReason::NoRepair: return "no_repair";
        case ConflictReason::SearchBudget: return "search_budget";
        case ConflictReason::Inexact: return "inexact";
        case ConflictReason::AlreadyViolated: return "already_violated";
        case ConflictReason::NoSolution: return "no_solution";
    }
    return "no_repair";
}

std::vector<CpId> keys_bound_by(const Model& model, RequirementId requirement, const std::vector<CpId>& cps) {
    std::vector<CpId> out;
    for (CpId id : cps) {
        const ControlPoint& p = model.cp(id);
        bool bound = false;
        for (VarId v : {p.time_var, p.value_var})
            for (ConstraintId c : model.constraints_of(v))
                bound = bound || model.core(c).requirement == requirement;
        if (bound) out.push_back(id);
    }
    return out;
}

namespace {

// What the blocking policy keeps still, as a person would say it, and what to release.
struct PolicyWords {
    std::string kept;                 // "" when nothing is blocked
    std::vector<std::string> advice;  // what to try, most helpful first
};

// "a", "a or b", "a, b or c" (with conjunction " or ").
std::string join_words(const std::vector<std::string>& items, const char* conjunction) {
    std::string out;
    for (size_t i = 0; i < items.size(); ++i) out += (i == 0 ? "" : i + 1 == items.size() ? conjunction : ", ") + items[i];
    return out;
}

std::string join_advice(const std::vector<std::string>& items) { return join_words(items, " or "); }

PolicyWords describe_policy(const BlockingPolicy& policy) {
    PolicyWords w;
    std::vector<std::string> kept;
    if (policy.flags & MIEN_BLOCK_LOCAL) {
        kept.push_back(fmt::format("keys more than {:g} frames away", policy.window));
        w.advice.push_back(fmt::format("a wider local window (now {:g} frames)", policy.window));
    }
    if (policy.flags & MIEN_BLOCK_LEFT_TO_RIGHT) {
        kept.push_back("keys before it");
        w.advice.push_back("switching off Left to Right");
    }
    if (policy.flags & MIEN_BLOCK_KEEP_TIMING) {
        kept.push_back("every key's timing");
        w.advice.push_back("switching off Keep Timing");
    }
    if (policy.flags & MIEN_BLOCK_KEEP_VALUES) {
        kept.push_back("every other key's value");
        w.advice.push_back("switching off Keep Values");
    }
    w.kept = join_words(kept, " and ");
    return w;
}

}  // namespace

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
    conflict_.requirements = minimal_conflict(model_, set_values, free, kExplainBudget,
                                              [this](ConstraintId c) { return propagator_.active(c); });
    conflict_.involves_change = !at_grab;

    std::vector<CpId> problem_cps = grabbed_;
    for (VarId v : free) problem_cps.push_back(model_.var(v).cp);
    std::sort(problem_cps.begin(), problem_cps.end());
    problem_cps.erase(std::unique(problem_cps.begin(), problem_cps.end()), problem_cps.end());
    for (RequirementId r : conflict_.requirements) conflict_.bound_cps.push_back(keys_bound_by(model_, r, problem_cps));

    std::string what;
    for (size_t i = 0; i < grabbed_.size() && i < 3; ++i) {
        if (!what.empty()) what += ", ";
        what += describe_cp(model_, grabbed_[i]);
    }
    if (grabbed_.size() > 3) what += fmt::format(" and {} more", grabbed_.size() - 3);
    const PolicyWords policy = describe_policy(policy_);
    std::vector<std::string> advice = policy.advice;
    std::vector<std::string> sets;
    for (RequirementId r : conflict_.requirements)
        if (model_.valid_requirement(r)) {
            const std::string& set = model_.requirement(r).info.set;
            if (!set.empty() && std::find(sets.begin(), sets.end(), set) == sets.end()) sets.push_back(set);
        }
    for (size_t i = 0; i < sets.size() && i < 2; ++i) advice.push_back(fmt::format("withdrawing the set '{}'", sets[i]));
    const std::string reqs = join_requirements(model_, conflict_.requirements);

    if (at_grab) {
        conflict_.reason = ConflictReason::AlreadyViolated;
        if (!(policy_.flags & MIEN_BLOCK_KEEP_VIOLATIONS))
            advice.insert(advice.begin(), "repairing only what the edit breaks (Keep Violations)");
        conflict_.message = fmt::format(
            "{} cannot be moved: {} already break {}. Try: Check and Repair the take{}{}.", what,
            policy.kept.empty() ? std::string("the keys around it") : "the keys that must stay (" + policy.kept + ")",
            reqs.empty() ? std::string("the requirements") : reqs, advice.empty() ? "" : ", or ", join_advice(advice));
        return;
    }
    if (search_gave_up_ || conflict_.requirements.empty()) {
        // No conflicting set: the requirements may have a repair that the search did not reach.
        conflict_.reason = ConflictReason::SearchBudget;
        std::vector<std::string> tries = {"a smaller move"};
        tries.insert(tries.end(), advice.begin(), advice.end());
        conflict_.message = fmt::format(
            "no repair found for moving {} within the search budget ({} steps); one may exist{}. Try: {}.", what,
            model_.options().search_budget, reqs.empty() ? std::string() : " (the requirements involved: " + reqs + ")",
            join_advice(tries));
        return;
    }
    conflict_.reason = ConflictReason::NoRepair;
    if (advice.empty()) advice.push_back("another position");
    conflict_.message = fmt::format("{} cannot go there: {} cannot all hold{}. Try: {}.", what, reqs,
                                    policy.kept.empty() ? std::string(", whatever the other keys do")
                                                        : " while " + policy.kept + " stay as they are",
                                    join_advice(advice));
}

std::vector<RequirementId> minimal_conflict(const Model& model, const std::vector<std::pair<VarId, int64_t>>& set_values,
                                            const std::vector<VarId>& free_vars, int64_t budget,
                                            const std::function<bool(ConstraintId)>& considered) {
    std::unordered_set<RequirementId> involved_set;
    auto collect = [&](VarId v) {
        for (ConstraintId c : model.constraints_of(v)) {
            if (considered && !considered(c)) continue;
            RequirementId r = model.core(c).requirement;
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
            if (considered && !considered(c)) return false;
            RequirementId r = model.core(c).requirement;
            return r == kBuiltinOrdering || on.count(r) > 0;
        });
        for (VarId v : free_vars) store.init(v, model.base_lo(v), model.base_hi(v));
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
    if (!solvable({})) return {kBuiltinOrdering};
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
