// solve_model (solve_model.hpp): every variable free but the kept ones, one exact search.
#include "core/solve_model.hpp"

#include <algorithm>
#include <fmt/format.h>
#include <unordered_set>

#include "core/conflict.hpp"
#include "core/error.hpp"
#include "core/exactness.hpp"
#include "mien/mien.h"

namespace mien {

std::unique_ptr<Edit> solve_model(Model& model, Choice choice, uint64_t seed, Conflict& conflict,
                                  const std::vector<VarId>& kept) {
    std::vector<std::pair<double, VarId>> keyed;
    std::vector<VarId> all;  // the free variables
    std::unordered_set<VarId> is_kept(kept.begin(), kept.end());
    for (ChannelId c = 0; c < model.channel_count(); ++c)
        for (CpId id : model.channel(c).cps) {
            const ControlPoint& p = model.cp(id);
            keyed.push_back({model.cp_time(id), p.time_var});
            keyed.push_back({model.cp_time(id), p.value_var});
        }
    std::stable_sort(keyed.begin(), keyed.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
    SolveRequest request;
    request.choice = choice;
    request.seed = seed;
    request.budget = model.options().search_budget;
    for (const auto& [t, v] : keyed) {
        if (is_kept.count(v)) continue;
        request.order.push_back(v);
        request.preferred.push_back(model.var(v).value);
        all.push_back(v);
    }
    DomainStore store(model, DomainStore::Default::Base);
    for (VarId v : kept) store.init(v, model.var(v).value, model.var(v).value);
    Propagator propagator(model);
    ConstraintId failed = propagator.run_all(store);
    ExactSearch found;
    if (failed == kNoConstraint)
        found = search_exactly(model, store, propagator, request, {}, [](VarId) { return false; });
    const SolveResult& solved = found.solved;
    if (failed != kNoConstraint || solved.status != SolveStatus::Solved) {
        conflict = Conflict{};
        if (failed == kNoConstraint && solved.status == SolveStatus::GaveUp) {
            conflict.message = fmt::format("the search gave up after {} choices without finding a solution (budget {})",
                                           solved.nodes, request.budget);
            fail(MIEN_ERROR_GAVE_UP, conflict.message);
        }
        // Kept variables go in as set ones: a requirement broken between two kept keys alone
        // is part of the conflict, and only constraints of set and free variables are looked at.
        std::vector<std::pair<VarId, int64_t>> pinned;
        for (VarId v : kept) pinned.push_back({v, model.var(v).value});
        conflict.reason = ConflictReason::NoSolution;
        conflict.requirements = minimal_conflict(model, pinned, all, kExplainBudget);
        conflict.message = fmt::format("the requirements have no solution together{}: {}",
                                       kept.empty() ? "" : " with the kept keys where they are",
                                       conflict.requirements.empty() ? std::string("(no small conflicting set found)")
                                                                     : join_requirements(model, conflict.requirements));
        fail(MIEN_ERROR_CONFLICT, conflict.message);
    }
    if (!found.exact.unmet.empty()) {
        conflict = inexact_conflict(model, found.exact.unmet.front().constraint);
        fail(MIEN_ERROR_CONFLICT, conflict.message);
    }
    return Edit::from_assignment(model, std::move(found.values), std::move(found.exact.on_grid));
}
}  // namespace mien
