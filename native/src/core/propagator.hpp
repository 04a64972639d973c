// Reduce_Domains (paper 3.2): chaotic iteration with a work list. Only constraints over
// variables whose domain changed are reconsidered, so work follows what a change touches.
#pragma once

#include <cstdint>
#include <functional>
#include <span>
#include <vector>

#include "core/domain_store.hpp"
#include "core/model.hpp"
#include "core/scratch.hpp"

namespace mien {

struct PropagationStats {
    uint64_t reductions = 0;
    uint64_t narrowed = 0;
};

class Propagator {
public:
    explicit Propagator(const Model& model);
    ~Propagator();
    Propagator(const Propagator&) = delete;
    Propagator& operator=(const Propagator&) = delete;

    // Only constraints for which the filter returns true take part (all when unset).
    // Used to test subsets of requirements when explaining conflicts.
    void set_filter(std::function<bool(ConstraintId)> filter) { filter_ = std::move(filter); }

    // During a search: a variable whose rank (its place in the search order; ranks indexed by
    // variable) lies beyond `limit` is still narrowed, but its constraints are not queued. A
    // search in time order would otherwise carry every choice down the rest of each channel
    // (the ordering moves every later lower bound), making it quadratic in the take's length.
    // Sound and complete all the same: domains only stay wider, and every constraint is
    // reduced again when its last variable is chosen. Null switches it off.
    void set_horizon(const std::vector<uint32_t>* rank, uint32_t limit) {
        horizon_rank_ = rank;
        horizon_limit_ = limit;
    }

    // Enqueue constraints, then every constraint of the given variables.
    void enqueue(ConstraintId c);
    void enqueue_var(VarId v);
    // Run to a fixpoint. Returns the constraint that emptied a domain, or kNoConstraint.
    // Blocking variables are point domains, so a reduction that would move one fails.
    // The work list is cleared either way.
    ConstraintId run(DomainStore& store);

    // Every alive constraint from scratch. A work list alone moves a bound along a chain (a
    // channel's ordering, a speed limit between neighbours) one step per wave, which makes a
    // from-scratch propagation quadratic in the animation's length. So first one sweep forward
    // and one backward through every channel in time order reduce each constraint once
    // (Gauss-Seidel style: lower bounds settle going forward, upper bounds going back); then
    // the work list runs to the fixpoint, so the sweeps only affect speed, never the result.
    ConstraintId run_all(DomainStore& store);

    const PropagationStats& stats() const { return stats_; }
    bool active(ConstraintId c) const { return !filter_ || filter_(c); }

private:
    const Model& model_;
    std::function<bool(ConstraintId)> filter_;
public:
    struct Marks {
        std::vector<uint32_t> queued;  // stamp per constraint: queued when equal to the stamp
        uint32_t stamp = 0;
        std::vector<uint32_t> swept;  // stamp per constraint: reduced in the current sweep
        uint32_t sweep_stamp = 0;
        // Change clock of the sweeps: when each variable was last narrowed, and when each
        // constraint was last reduced (0: it must be reduced again, its grid rounding was
        // inexact). Monotonic across runs, so values left from an earlier run are all older.
        // 32 bits keep these arrays small (the sweeps stream them); when the clock wraps both
        // are cleared, which only makes the sweeps reduce more, never less.
        uint32_t clock = 0;
        std::vector<uint32_t> narrowed_at;  // per variable
        std::vector<uint32_t> reduced_at;   // per constraint
        size_t capacity() const { return queued.capacity() + narrowed_at.capacity(); }
    };

private:
    void next_stamp();
    // Reduce one constraint and narrow its variables; enqueue the constraints of narrowed
    // variables when `cascade`. Returns false if a domain became empty.
    bool apply(ConstraintId id, DomainStore& store, bool cascade);
    // The kinds of apply(): on grid indices (ranges, differences on one grid) and on real
    // values (the rest), which reports whether rounding to the grid changed a result.
    bool apply_grid_range(ConstraintId id, const ConstraintCore& c, DomainStore& store, bool cascade);
    bool apply_grid_difference(ConstraintId id, const ConstraintCore& c, DomainStore& store, bool cascade);
    bool apply_real(ConstraintId id, const ConstraintCore& c, DomainStore& store, bool cascade, bool& rounded);
    template <int Arity>
    bool apply_real_n(ConstraintId id, const ConstraintCore& c, DomainStore& store, bool cascade, bool& rounded);
    // Bookkeeping after `by` narrowed v: the sweeps' clock and, when cascading, the work list.
    void narrowed(VarId v, ConstraintId by, bool cascade);
    ConstraintId sweep(DomainStore& store, bool forward);
    // During a sweep, a constraint the sweep has not reached yet will be reduced when it gets
    // there, with the domains as they are then: queueing it too would only reduce it twice.
    bool unchanged_since_reduced(const ConstraintCore& c, ConstraintId id) const;
    bool pending_in_sweep(ConstraintId c) const {
        return in_sweep_ && c < marks_->swept.size() && marks_->swept[c] != marks_->sweep_stamp;
    }

    std::vector<ConstraintId> queue_;
    std::unique_ptr<Marks> marks_;
    uint32_t stamp_ = 0;
    bool in_sweep_ = false;
    bool unary_settled_ = false;  // inside run_all, whose forward sweep reaches every constraint
    const std::vector<uint32_t>* horizon_rank_ = nullptr;
    uint32_t horizon_limit_ = 0;
    bool beyond_horizon(VarId v) const {
        return horizon_rank_ && v < horizon_rank_->size() && (*horizon_rank_)[v] > horizon_limit_;
    }
    PropagationStats stats_;
};

}  // namespace mien
