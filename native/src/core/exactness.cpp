// make_exact and search_exactly (exactness.hpp).
#include "core/exactness.hpp"

#include <algorithm>
#include <unordered_map>

namespace mien {

ExactResult make_exact(const Model& model, std::vector<std::pair<VarId, int64_t>>& values,
                       const std::function<bool(VarId)>& is_set,
                       const std::function<bool(ConstraintId)>& considered) {
    struct Chosen {
        size_t slot;   // in values
        bool on_grid;  // takes the grid value (moved, or put there), else stays exact
    };
    std::unordered_map<VarId, Chosen> result;
    result.reserve(values.size());
    for (size_t i = 0; i < values.size(); ++i) {
        const auto& [v, index] = values[i];
        result.emplace(v, Chosen{i, index != model.var(v).value});
    }
    auto final_value = [&](VarId v) {
        auto it = result.find(v);
        if (it != result.end() && it->second.on_grid) return model.grid_of(v).value(values[it->second.slot].second);
        return model.var(v).exact;
    };
    auto holds = [&](ConstraintId c) {
        if (considered && !considered(c)) return true;
        const Constraint& k = model.constraint(c);
        double x[4];
        for (int i = 0; i < k.arity; ++i) x[i] = final_value(k.vars[i]);
        return k.satisfied(x);
    };
    auto holds_around = [&](VarId v) {
        for (ConstraintId c : model.constraints_of(v))
            if (!holds(c)) return false;
        return true;
    };
    // A free variable of k (all on their grid points by now) moved a few steps from its point,
    // nearest first, to where meets(v) holds; values holds it there. The variable and the point
    // it left, or none (and nothing moved).
    auto step_to = [&](const ConstraintCore& k, const auto& meets) -> std::optional<std::pair<VarId, int64_t>> {
        for (int64_t step = 1; step <= kMaxNudge; ++step)
            for (int i = 0; i < k.arity; ++i) {
                const VarId v = k.vars[i];
                auto it = result.find(v);
                if (it == result.end() || is_set(v)) continue;
                int64_t& index = values[it->second.slot].second;
                const int64_t was = index;
                for (int64_t to : {was + step, was - step}) {
                    if (to < model.base_lo(v) || to > model.base_hi(v)) continue;
                    index = to;
                    if (meets(v)) return std::pair{v, was};
                }
                index = was;
            }
        return std::nullopt;
    };
    ExactResult out;
    std::vector<ConstraintId> broken;
    std::vector<ConstraintId> work;  // the constraints of the result's variables (others hold)
    for (const auto& [v, index] : values)
        for (ConstraintId c : model.constraints_of(v)) work.push_back(c);
    while (!work.empty()) {
        const ConstraintId c = work.back();
        work.pop_back();
        if (holds(c)) continue;
        const ConstraintCore& k = model.core(c);
        bool snapped = false;
        for (int i = 0; i < k.arity; ++i) {
            auto it = result.find(k.vars[i]);
            if (it == result.end() || it->second.on_grid) continue;
            it->second.on_grid = snapped = true;
            out.on_grid.push_back(k.vars[i]);
            for (ConstraintId other : model.constraints_of(k.vars[i])) work.push_back(other);
        }
        if (snapped) continue;
        // a nudge: every constraint of the moved variable holds where it goes
        if (const auto moved = step_to(k, holds_around))
            out.on_grid.push_back(moved->first);  // even if back where it was: it takes the point checked
        else
            broken.push_back(c);
    }
    std::sort(out.on_grid.begin(), out.on_grid.end());
    out.on_grid.erase(std::unique(out.on_grid.begin(), out.on_grid.end()), out.on_grid.end());
    std::sort(broken.begin(), broken.end());
    broken.erase(std::unique(broken.begin(), broken.end()), broken.end());
    for (ConstraintId c : broken) {
        if (holds(c)) continue;  // mended later, by a nudge of a neighbour
        // Where this constraint alone would hold: the variable goes back, the next search decides.
        ExactResult::Unmet unmet{c, std::nullopt};
        if (const auto moved = step_to(model.core(c), [&](VarId) { return holds(c); })) {
            const auto [v, was] = *moved;
            int64_t& index = values[result.at(v).slot].second;
            unmet.way_out = index > was ? Restriction{v, index, model.base_hi(v)} : Restriction{v, model.base_lo(v), index};
            index = was;
        }
        out.unmet.push_back(unmet);
    }
    return out;
}
ExactSearch search_exactly(const Model& model, DomainStore& store, Propagator& propagator, const SolveRequest& request,
                           const std::vector<VarId>& fixed, const std::function<bool(VarId)>& is_set) {
    const size_t mark = store.mark();
    ExactSearch out;
    std::vector<Restriction> restrictions;  // of every round so far
    for (int round = 0;; ++round) {
        const SolveResult solved = find_solution(model, store, propagator, request);
        if (solved.status != SolveStatus::Solved) {
            // after a restriction: the last result's unmet constraints are what is wrong
            if (round == 0) out.solved = solved;
            break;
        }
        out.solved = solved;
        out.values.clear();
        for (VarId v : fixed) out.values.push_back({v, store.lo(v)});
        for (VarId v : request.order) out.values.push_back({v, store.lo(v)});
        out.exact = make_exact(model, out.values, is_set,
                               [&propagator](ConstraintId c) { return propagator.active(c); });
        if (out.exact.unmet.empty() || round + 1 == kExactRounds) break;
        const auto stuck = [](const ExactResult::Unmet& u) { return !u.way_out; };
        if (std::any_of(out.exact.unmet.begin(), out.exact.unmet.end(), stuck)) break;
        for (const ExactResult::Unmet& u : out.exact.unmet) restrictions.push_back(*u.way_out);
        // search again from the solution's starting point, the restrictions added
        store.undo(mark);
        bool narrowed = true;
        for (const Restriction& r : restrictions) {
            narrowed = narrowed && store.narrow(r.var, r.lo, r.hi);
            propagator.enqueue_var(r.var);
        }
        if (!narrowed || propagator.run(store) != kNoConstraint) {
            store.undo(mark);
            break;  // out still holds the last (inexact) result and its unmet constraints
        }
    }
    if (out.solved.status != SolveStatus::Solved || !out.exact.unmet.empty()) store.undo(mark);
    return out;
}

}  // namespace mien
