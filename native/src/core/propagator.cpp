#include "core/propagator.hpp"

#include <algorithm>
#include <cmath>

namespace mien {

namespace {

// Sets a flag for the rest of a scope, whichever way the scope is left.
struct FlagScope {
    bool& flag;
    explicit FlagScope(bool& f) : flag(f) { flag = true; }
    ~FlagScope() { flag = false; }
    FlagScope(const FlagScope&) = delete;
    FlagScope& operator=(const FlagScope&) = delete;
};

}  // namespace

Propagator::Propagator(const Model& model) : model_(model), marks_(ScratchPool<Marks>::acquire()) { next_stamp(); }

Propagator::~Propagator() { ScratchPool<Marks>::release(std::move(marks_)); }

void Propagator::next_stamp() {
    if (++marks_->stamp == 0) {
        std::fill(marks_->queued.begin(), marks_->queued.end(), 0);
        marks_->stamp = 1;
    }
    stamp_ = marks_->stamp;
}

void Propagator::enqueue(ConstraintId c) {
    auto& queued = marks_->queued;
    if (c >= queued.size()) queued.resize(std::max<size_t>(model_.constraint_count(), c + 1), 0);
    if (queued[c] == stamp_) return;
    queued[c] = stamp_;
    queue_.push_back(c);
}

void Propagator::enqueue_var(VarId v) {
    for (ConstraintId c : model_.constraints_of(v)) enqueue(c);
}

bool Propagator::apply(ConstraintId id, DomainStore& store, bool cascade) {
    const ConstraintCore& c = model_.core(id);
    if (!c.alive() || !active(id)) return true;
    ++stats_.reductions;
    bool rounded = false;
    const bool ok = !c.on_grid() ? apply_real(id, c, store, cascade, rounded)
                    : c.arity == 1 ? apply_grid_range(id, c, store, cascade)
                                   : apply_grid_difference(id, c, store, cascade);
    // A reduction whose result was rounded to the grid must run again: 0 says so to the sweep.
    if (ok && in_sweep_) marks_->reduced_at[id] = rounded ? 0 : marks_->clock;
    return ok;
}

void Propagator::narrowed(VarId v, ConstraintId by, bool cascade) {
    ++stats_.narrowed;
    if (in_sweep_) {
        if (++marks_->clock == 0) {
            std::fill(marks_->narrowed_at.begin(), marks_->narrowed_at.end(), 0);
            std::fill(marks_->reduced_at.begin(), marks_->reduced_at.end(), 0);
            marks_->clock = 1;
        }
        marks_->narrowed_at[v] = marks_->clock;
    }
    if (cascade && !beyond_horizon(v))
        for (ConstraintId other : model_.constraints_of(v))
            if (other != by && !pending_in_sweep(other) && !(unary_settled_ && model_.core(other).unary_on_grid()))
                enqueue(other);
}

bool Propagator::apply_grid_range(ConstraintId id, const ConstraintCore& c, DomainStore& store, bool cascade) {
    const auto lo = static_cast<int64_t>(c.lo), hi = static_cast<int64_t>(c.hi);
    const VarId v = c.vars[0];
    const DomainStore::Bounds cur = store.bounds(v);
    if (lo <= cur.lo && hi >= cur.hi) return true;
    if (!store.narrow(v, lo, hi)) return false;  // also when no grid point lies in [lo, hi]
    narrowed(v, id, cascade);
    return true;
}

bool Propagator::apply_grid_difference(ConstraintId id, const ConstraintCore& c, DomainStore& store, bool cascade) {
    // x0 - x1 in [a, b] on indices: x0 in x1 + [a, b], x1 in x0 - [a, b]. The bounds are far
    // inside int64 (Grid::kMaxIndex), so the sums cannot overflow. The two variables differ.
    const auto a = static_cast<int64_t>(c.lo), b = static_cast<int64_t>(c.hi);
    if (a > b) return false;  // no difference of grid points lies in [a, b]
    const VarId v0 = c.vars[0], v1 = c.vars[1];
    const DomainStore::Bounds x0 = store.bounds(v0), x1 = store.bounds(v1);
    const int64_t lo0 = std::max(x0.lo, x1.lo + a), hi0 = std::min(x0.hi, x1.hi + b);
    const int64_t lo1 = std::max(x1.lo, x0.lo - b), hi1 = std::min(x1.hi, x0.hi - a);
    if (lo0 > x0.lo || hi0 < x0.hi) {
        if (!store.narrow(v0, lo0, hi0)) return false;
        narrowed(v0, id, cascade);
    }
    if (lo1 > x1.lo || hi1 < x1.hi) {
        if (!store.narrow(v1, lo1, hi1)) return false;
        narrowed(v1, id, cascade);
    }
    return true;
}

bool Propagator::apply_real(ConstraintId id, const ConstraintCore& c, DomainStore& store, bool cascade,
                            bool& rounded) {
    // With the arity known at compile time the per-slot loops unroll (a speed limit between
    // keys has four slots, and is most of a face's reduction work).
    switch (c.arity) {
        case 1: return apply_real_n<1>(id, c, store, cascade, rounded);
        case 2: return apply_real_n<2>(id, c, store, cascade, rounded);
        case 3: return apply_real_n<3>(id, c, store, cascade, rounded);
        default: return apply_real_n<4>(id, c, store, cascade, rounded);
    }
}

template <int Arity>
bool Propagator::apply_real_n(ConstraintId id, const ConstraintCore& c, DomainStore& store, bool cascade,
                              bool& rounded) {
    int64_t cur_lo[4], cur_hi[4], new_lo[4], new_hi[4];
    Interval x[4];
    const Grid* grid[4];
    for (int i = 0; i < Arity; ++i) {
        const DomainStore::Bounds b = store.bounds(c.vars[i]);
        cur_lo[i] = b.lo;
        cur_hi[i] = b.hi;
        grid[i] = &model_.grid((c.time_slots >> i) & 1 ? VarKind::Time : VarKind::Value);
        x[i] = {grid[i]->value(cur_lo[i]), grid[i]->value(cur_hi[i])};
    }
    const double gap = model_.options().time_step;
    Interval range;  // the constraint function's own domain: not needed here
    const bool reduced = c.kind == ConstraintKind::General ? reduce_constraint(model_.constraint(id), x, range, gap)
                                                           : reduce_basic(c, x, nullptr, gap);
    if (!reduced) return false;
    for (int i = 0; i < Arity; ++i) {
        const Grid& g = *grid[i];
        new_lo[i] = g.ceil_index(x[i].lo);
        new_hi[i] = g.floor_index(x[i].hi);
        // Rounding a bound inward to the grid can make the constraint reduce further (it is
        // not idempotent on the grid), so it then looks at itself again.
        const double tol = 1e-9 * g.step;
        if ((new_lo[i] > cur_lo[i] && std::fabs(g.value(new_lo[i]) - x[i].lo) > tol) ||
            (new_hi[i] < cur_hi[i] && std::fabs(g.value(new_hi[i]) - x[i].hi) > tol))
            rounded = true;
    }
    for (int i = 0; i < Arity; ++i) {
        if (new_lo[i] <= cur_lo[i] && new_hi[i] >= cur_hi[i]) continue;
        const VarId v = c.vars[i];
        if (!store.narrow(v, new_lo[i], new_hi[i])) return false;
        narrowed(v, id, cascade);
        // A variable that occurs twice (a shared CP in a duration ratio) was narrowed already.
        for (int j = i + 1; j < Arity; ++j)
            if (c.vars[j] == v) {
                cur_lo[j] = store.lo(v);
                cur_hi[j] = store.hi(v);
            }
    }
    if (rounded && cascade) enqueue(id);
    return true;
}

bool Propagator::unchanged_since_reduced(const ConstraintCore& c, ConstraintId id) const {
    const uint32_t reduced = marks_->reduced_at[id];
    if (reduced == 0) return false;
    for (int i = 0; i < c.arity; ++i)
        if (marks_->narrowed_at[c.vars[i]] > reduced) return false;
    return true;
}

ConstraintId Propagator::run(DomainStore& store) {
    ConstraintId failed = kNoConstraint;
    // Last in, first out: a change runs down a chain of constraints at once.
    while (!queue_.empty()) {
        const ConstraintId id = queue_.back();
        queue_.pop_back();
        marks_->queued[id] = 0;  // may be queued again from here on
        if (!apply(id, store, true)) {
            failed = id;
            break;
        }
    }
    // Clear the work list: bumping the stamp invalidates every queued mark at once.
    queue_.clear();
    next_stamp();
    return failed;
}

ConstraintId Propagator::sweep(DomainStore& store, bool forward) {
    auto& swept = marks_->swept;
    if (swept.size() < model_.constraint_count()) swept.resize(model_.constraint_count(), 0);
    if (++marks_->sweep_stamp == 0) {
        std::fill(swept.begin(), swept.end(), 0);
        marks_->sweep_stamp = 1;
    }
    const uint32_t stamp = marks_->sweep_stamp;
    if (marks_->narrowed_at.size() < model_.var_count()) marks_->narrowed_at.resize(model_.var_count(), 0);
    if (marks_->reduced_at.size() < model_.constraint_count()) marks_->reduced_at.resize(model_.constraint_count(), 0);
    const FlagScope sweeping(in_sweep_);
    const int32_t channels = model_.channel_count();
    for (int32_t k = 0; k < channels; ++k) {
        const auto& cps = model_.channel(forward ? k : channels - 1 - k).cps;
        const size_t n = cps.size();
        for (size_t j = 0; j < n; ++j) {
            const ControlPoint& p = model_.cp(cps[forward ? j : n - 1 - j]);
            for (VarId v : {p.time_var, p.value_var})
                for (ConstraintId c : model_.constraints_of(v)) {
                    if (swept[c] == stamp) continue;
                    swept[c] = stamp;
                    // Going back, a constraint none of whose variables moved since the
                    // forward sweep reduced it is still at its fixpoint.
                    if (!forward) {
                        const ConstraintCore& core = model_.core(c);
                        if (core.unary_on_grid() || unchanged_since_reduced(core, c)) continue;
                    }
                    if (!apply(c, store, !forward)) return c;
                }
        }
    }
    return kNoConstraint;
}

ConstraintId Propagator::run_all(DomainStore& store) {
    // The forward sweep applies every unary grid range once; narrowing a domain further can
    // never take it outside such a range again, so from then on they are not queued.
    const FlagScope settled(unary_settled_);
    // The forward sweep only moves bounds; the backward sweep also queues the constraints of
    // every variable it narrows, so that the final run reaches the fixpoint: every constraint
    // has been reduced once after the forward sweep, and again after any later change.
    for (bool forward : {true, false}) {
        ConstraintId failed = sweep(store, forward);
        if (failed != kNoConstraint) {
            queue_.clear();
            next_stamp();
            return failed;
        }
    }
    return run(store);
}

}  // namespace mien
