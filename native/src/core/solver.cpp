#include "core/solver.hpp"

#include <algorithm>

namespace mien {

namespace {

struct ChoicePoint {
    size_t order_index;
    VarId var;
    int64_t lo, hi, pick;
    bool lower_first;
    uint8_t next = 0;  // which alternative to try next: 0 = the pick, 1 and 2 = the sides
    size_t mark;
};

}  // namespace

SolveResult find_solution(const Model& model, DomainStore& store, Propagator& propagator,
                          const SolveRequest& request) {
    SolveResult result;
    // A small search (a drag's repair) never meets the horizon: no ranks needed.
    const uint32_t reach = request.horizon;
    std::vector<uint32_t> rank;
    if (reach > 0 && request.order.size() > reach) {
        rank.assign(model.var_count(), 0);
        for (size_t i = 0; i < request.order.size(); ++i) rank[request.order[i]] = static_cast<uint32_t>(i);
    }
    struct Horizon {
        Propagator& propagator;
        ~Horizon() { propagator.set_horizon(nullptr, 0); }
    } horizon{propagator};
    auto look_ahead_from = [&](size_t index) {
        if (!rank.empty()) propagator.set_horizon(&rank, static_cast<uint32_t>(index) + reach);
    };
    const size_t start_mark = store.mark();
    std::mt19937_64 rng(request.seed);
    std::vector<ChoicePoint> stack;
    stack.reserve(request.order.size());
    int64_t failures = 0;

    // A variable propagation has fixed needs no choice, unless a horizon is on: it may then
    // have been fixed beyond the horizon, with its constraints not reduced since. So it is
    // chosen all the same (its one value), which reduces them, and a failure backtracks.
    auto next_open = [&](size_t from) {
        if (!rank.empty()) return from;
        while (from < request.order.size() && store.is_point(request.order[from])) ++from;
        return from;
    };
    // Try the choice point's remaining alternatives; true when one propagates cleanly.
    auto advance = [&](ChoicePoint& cp) {
        look_ahead_from(cp.order_index);
        while (cp.next < 3) {
            const uint8_t alt = cp.next++;
            int64_t lo = cp.lo, hi = cp.hi;
            if (alt == 0) {
                lo = hi = cp.pick;
            } else if (cp.pick == cp.lo || cp.pick == cp.hi) {
                // The pick at an edge leaves one side: its two halves, the nearer first. The
                // values come in the same order as one by one, but a half propagation rules
                // out costs one node, where a side left wide by propagation would be walked a
                // value at a time.
                const bool from_lo = cp.pick == cp.lo && cp.pick != cp.hi;
                const int64_t rest_lo = from_lo ? cp.lo + 1 : cp.lo;
                const int64_t rest_hi = from_lo ? cp.hi : cp.hi - 1;
                if (rest_lo > rest_hi) continue;
                const int64_t mid = rest_lo + (rest_hi - rest_lo) / 2;
                const bool lower = (alt == 1) == from_lo;
                if (lower) {
                    lo = rest_lo;
                    hi = mid;
                } else {
                    lo = mid + 1;
                    hi = rest_hi;
                }
                if (lo > hi) continue;
            } else {
                const bool lower = (alt == 1) == cp.lower_first;
                if (lower) hi = cp.pick - 1;
                else lo = cp.pick + 1;
                if (lo > hi) continue;
            }
            ++result.nodes;
            if (store.narrow(cp.var, lo, hi)) {
                propagator.enqueue_var(cp.var);
                ConstraintId failed = propagator.run(store);
                if (failed == kNoConstraint) return true;
                result.failed = failed;
            }
            store.undo(cp.mark);
            ++failures;
        }
        return false;
    };

    size_t cursor = 0;
    while (true) {
        if (failures > request.budget) {
            store.undo(start_mark);
            result.status = SolveStatus::GaveUp;
            return result;
        }
        const size_t index = next_open(cursor);
        if (index >= request.order.size()) {
            result.status = SolveStatus::Solved;
            return result;
        }
        const VarId v = request.order[index];
        ChoicePoint cp;
        cp.order_index = index;
        cp.var = v;
        cp.lo = store.lo(v);
        cp.hi = store.hi(v);
        cp.mark = store.mark();
        if (request.choice == Choice::Random) {
            std::uniform_int_distribution<int64_t> pick(cp.lo, cp.hi);
            cp.pick = pick(rng);
            cp.lower_first = (rng() & 1) != 0;
        } else {
            const int64_t want = index < request.preferred.size() ? request.preferred[index] : cp.lo;
            cp.pick = std::clamp(want, cp.lo, cp.hi);
            // Try next the side whose values stay closest to what was wanted.
            cp.lower_first = want <= cp.pick ? true : false;
            if (want == cp.pick) cp.lower_first = (cp.pick - cp.lo) >= (cp.hi - cp.pick);
        }
        stack.push_back(cp);
        // Find a branch that propagates, backtracking through the stack as needed.
        while (!advance(stack.back())) {
            stack.pop_back();
            if (stack.empty()) {
                store.undo(start_mark);
                result.status = SolveStatus::NoSolution;
                return result;
            }
            store.undo(stack.back().mark);
            if (failures > request.budget) break;
        }
        // Next, the same variable again if the branch taken was a side of the pick (a range).
        const ChoicePoint& top = stack.back();
        cursor = top.order_index + (store.is_point(top.var) ? 1 : 0);
    }
}

}  // namespace mien
