// Exactness next to values between grid points: the search reasons on grid points, but a
// blocking variable keeps its exact value; these turn a grid solution into one whose
// constraints hold with the exact values, or say which constraint cannot.
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <utility>
#include <vector>

#include "core/domain_store.hpp"
#include "core/model.hpp"
#include "core/propagator.hpp"
#include "core/solver.hpp"

namespace mien {

// A variable's domain for the search's next round: [index + steps, base_hi] or
// [base_lo, index - steps], the side of its point where a constraint can hold exactly.
struct Restriction {
    VarId var;
    int64_t lo, hi;
};

// What make_exact (below) found.
struct ExactResult {
    struct Unmet {
        ConstraintId constraint;             // still breaks with the exact values
        std::optional<Restriction> way_out;  // a free variable of it kept where it can hold
    };
    std::vector<VarId> on_grid;  // sorted: unchanged by the result, yet onto their grid point
    std::vector<Unmet> unmet;
};

// What search_exactly (below) found.
struct ExactSearch {
    SolveResult solved;
    std::vector<std::pair<VarId, int64_t>> values;  // solved: `fixed`, then request.order
    ExactResult exact;                              // exact.unmet empty: the result holds exactly
};

// How far (grid steps) a free variable may move off the search's point to meet a constraint
// exactly next to a variable whose exact value lies between grid points, and how often the
// search may run again with such a variable kept off its point.
inline constexpr int64_t kMaxNudge = 4;
inline constexpr int kExactRounds = 8;

// The search reasons on grid points, but a variable whose grid index the result leaves as it
// was keeps its exact value, up to half a grid step from its point (a capture's values are not
// on the value grid). Next to a neighbour the result put on a bound, that can break the bound
// by as much. Two remedies, in this order:
// - a variable of the result goes onto its grid point (a change below half a step); that may
//   break another of its constraints, and so on, which ends since each goes there once;
// - where the exact one lies outside the result (blocking, kept: it must not move at all), a
//   free variable of the broken constraint moves a few grid steps, to where every one of its
//   constraints holds exactly. Set variables (the user's values) are not moved that way.
// What neither mends is `unmet`, each with the side of its point a free variable would have to
// be kept on for it to hold (search_exactly then searches again). `values` gets the moves.
// `considered` (all when empty): the constraints the result must meet (an edit may leave some out).
ExactResult make_exact(const Model& model, std::vector<std::pair<VarId, int64_t>>& values,
                       const std::function<bool(VarId)>& is_set,
                       const std::function<bool(ConstraintId)>& considered = {});

// find_solution, then make_exact. Where a constraint still breaks next to an exact value
// outside the result, the free variable that can meet it is kept on that side of its point and
// the search runs again, a few rounds at most. `fixed`: points of the store that belong to the
// result (the user's set variables). On failure the store is as it was given. The result meets
// the constraints the propagator considers (Propagator::active).
ExactSearch search_exactly(const Model& model, DomainStore& store, Propagator& propagator, const SolveRequest& request,
                           const std::vector<VarId>& fixed, const std::function<bool(VarId)>& is_set);

}  // namespace mien
