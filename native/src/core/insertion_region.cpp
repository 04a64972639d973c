// insertion_region (insertion_region.hpp): per time grid point, the constraints a real
// insertion would give the new CPs, reduced on a small problem of their own.
#include "core/insertion_region.hpp"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <initializer_list>
#include <optional>
#include <span>
#include <tuple>

#include "core/error.hpp"
#include "mien/mien.h"

namespace mien {

namespace {

// A CP of a tuple: one of the model's, or one the insertion adds (index into the inserted).
struct TupleCp {
    CpId model_cp = -1;
    int inserted = -1;
};

// A CP the insertion adds at time index t, and where it goes in its channel.
struct InsertedCp {
    ChannelId channel;
    size_t position;  // in the channel's CP list: the CPs before it are earlier
    CpId previous = -1, next = -1;
};

// Narrow [lo, hi] to [new_lo, new_hi]; false if nothing is left.
bool narrow(int64_t& lo, int64_t& hi, int64_t new_lo, int64_t new_hi) {
    lo = std::max(lo, new_lo);
    hi = std::min(hi, new_hi);
    return lo <= hi;
}

// The small problem at one time grid point: the new CPs' variables (times fixed at t, values
// free in the channel's domain) and their neighbours' (fixed at their current grid values),
// with the constraints the insertion would create over them. Bounds are grid indices.
class LocalProblem {
public:
    explicit LocalProblem(const Model& model) : model_(model) {}

    void clear() {
        vars_.clear();
        model_vars_.clear();
        inserted_time_.clear();
        inserted_value_.clear();
        constraints_.clear();
    }

    // The inserted CP's variables: its time (point t) and value (its channel's domain).
    void add_inserted(ChannelId channel, int64_t t) {
        inserted_time_.push_back(add_var(VarKind::Time, t, t));
        const Channel& ch = model_.channel(channel);
        const Grid& vg = model_.grid(VarKind::Value);
        inserted_value_.push_back(add_var(VarKind::Value, vg.ceil_index(ch.value_min), vg.floor_index(ch.value_max)));
    }

    void add(const ConstraintPattern& p, std::span<const TupleCp> tuple, RequirementId requirement) {
        add_constraint(instantiate(p, requirement, [&](Slot slot) { return var_of(tuple[slot.cp], slot.kind); }));
    }

    // The built-in ordering: later's time at least the gap after earlier's.
    void add_ordering(TupleCp later, TupleCp earlier) {
        const ModelOptions& o = model_.options();
        Constraint c;
        c.kind = ConstraintKind::Difference;
        c.arity = 2;
        c.vars[0] = var_of(later, VarKind::Time);
        c.vars[1] = var_of(earlier, VarKind::Time);
        c.allowed = {o.min_gap > 0 ? o.min_gap : o.time_step, kInf};
        add_constraint(std::move(c));
    }

    struct Outcome {
        Interval value;  // of the first inserted CP
        bool exact;
    };
    Outcome reduce();

private:
    struct Var {
        VarKind kind;
        int64_t lo, hi;
    };
    struct LocalConstraint {
        Constraint constraint;  // vars: indices into vars_
        ConstraintCore core;
    };
    static bool same_bounds(const Var& a, const Var& b) { return a.lo == b.lo && a.hi == b.hi; }

    VarId add_var(VarKind kind, int64_t lo, int64_t hi) {
        vars_.push_back({kind, lo, hi});
        return static_cast<VarId>(vars_.size() - 1);
    }
    VarId var_of(TupleCp cp, VarKind kind) {
        if (cp.inserted >= 0)
            return kind == VarKind::Time ? inserted_time_[static_cast<size_t>(cp.inserted)]
                                         : inserted_value_[static_cast<size_t>(cp.inserted)];
        const ControlPoint& p = model_.cp(cp.model_cp);
        const VarId v = kind == VarKind::Time ? p.time_var : p.value_var;
        for (const auto& [model_var, local] : model_vars_)
            if (model_var == v) return local;
        const int64_t value = model_.var(v).value;  // blocking: at its current grid value
        const VarId local = add_var(kind, value, value);
        model_vars_.push_back({v, local});
        return local;
    }
    void add_constraint(Constraint c) {
        const ConstraintCore core = ConstraintCore::on_grids(
            c, [&](VarId v) { return vars_[v].kind == VarKind::Time; },
            [&](VarId v) -> const Grid& { return model_.grid(vars_[v].kind); });
        constraints_.push_back({std::move(c), core});
    }

    // What a reduction did, as the propagator's work list sees it.
    struct Effect {
        bool narrowed = false;  // some domain shrank
        bool rounded = false;   // a bound was rounded inward to the grid: reduce it again
    };
    // One reduction on `bounds`, as the propagator does it (on grid indices, or on values
    // rounded inward to the grid). False if a domain became empty.
    bool apply(const LocalConstraint& k, std::vector<Var>& bounds, Effect* effect = nullptr) const;
    // The propagator's run replayed: exact, for one inserted CP (see reduce()).
    Outcome replay();
    Outcome fixpoint();
    Outcome outcome(bool exact) const;
    bool involves(const LocalConstraint& k, VarId v) const {
        return std::find(k.core.vars.begin(), k.core.vars.begin() + k.core.arity, v) != k.core.vars.begin() + k.core.arity;
    }

    const Model& model_;
    std::vector<Var> vars_;
    std::vector<std::pair<VarId, VarId>> model_vars_;  // model variable -> local
    std::vector<VarId> inserted_time_, inserted_value_;
    std::vector<LocalConstraint> constraints_;  // in the order the insertion would add them
    std::vector<Var> box_, scratch_;            // reduce()'s, kept for their capacity
    std::vector<size_t> queue_;                 // replay()'s work list
    std::vector<bool> queued_;
};

bool LocalProblem::apply(const LocalConstraint& k, std::vector<Var>& bounds, Effect* effect) const {
    const ConstraintCore& c = k.core;
    Effect seen;
    auto narrow_var = [&](Var& v, int64_t lo, int64_t hi) {
        if (lo <= v.lo && hi >= v.hi) return true;
        seen.narrowed = true;
        return narrow(v.lo, v.hi, lo, hi);
    };
    bool ok = true;
    if (c.on_grid() && c.arity == 1) {
        ok = narrow_var(bounds[c.vars[0]], static_cast<int64_t>(c.lo), static_cast<int64_t>(c.hi));
    } else if (c.on_grid()) {
        const auto a = static_cast<int64_t>(c.lo), b = static_cast<int64_t>(c.hi);
        Var& x0 = bounds[c.vars[0]];
        Var& x1 = bounds[c.vars[1]];
        const int64_t lo0 = std::max(x0.lo, x1.lo + a), hi0 = std::min(x0.hi, x1.hi + b);
        const int64_t lo1 = std::max(x1.lo, x0.lo - b), hi1 = std::min(x1.hi, x0.hi - a);
        ok = a <= b && narrow_var(x0, lo0, hi0) && narrow_var(x1, lo1, hi1);
    } else {
        Interval x[4];
        for (int i = 0; i < c.arity; ++i) {
            const Var& v = bounds[c.vars[i]];
            const Grid& g = model_.grid(v.kind);
            x[i] = {g.value(v.lo), g.value(v.hi)};
        }
        const double gap = model_.options().time_step;
        Interval range;
        ok = c.kind == ConstraintKind::General ? reduce_constraint(k.constraint, x, range, gap)
                                               : reduce_basic(c, x, nullptr, gap);
        int64_t lo[4], hi[4];
        for (int i = 0; ok && i < c.arity; ++i) {
            const Var& v = bounds[c.vars[i]];
            const Grid& g = model_.grid(v.kind);
            lo[i] = g.ceil_index(x[i].lo);
            hi[i] = g.floor_index(x[i].hi);
            const double tol = 1e-9 * g.step;
            if ((lo[i] > v.lo && std::fabs(g.value(lo[i]) - x[i].lo) > tol) ||
                (hi[i] < v.hi && std::fabs(g.value(hi[i]) - x[i].hi) > tol))
                seen.rounded = true;
        }
        for (int i = 0; ok && i < c.arity; ++i) ok = narrow_var(bounds[c.vars[i]], lo[i], hi[i]);
    }
    if (effect) *effect = seen;
    return ok;
}

LocalProblem::Outcome LocalProblem::reduce() { return inserted_value_.size() == 1 ? replay() : fixpoint(); }

LocalProblem::Outcome LocalProblem::outcome(bool exact) const {
    const Var& v = box_[inserted_value_.front()];
    const Grid& vg = model_.grid(VarKind::Value);
    return {{vg.value(v.lo), vg.value(v.hi)}, exact};
}

// With one inserted CP only its value can narrow (its time and every other variable are
// points), and the constraints of the model with the CP inserted that the propagator reaches
// are the ones built here, in the order the insertion adds them to the CP's variables. So the
// propagator's run is replayed step for step: the work list starts with the constraints of the
// value, then those of the time, and is taken last in, first out; a narrowed value queues its
// other constraints, a reduction rounded to the grid itself. The result is propagation's,
// expressions included, whatever the order dependence of their reductions.
LocalProblem::Outcome LocalProblem::replay() {
    box_ = vars_;
    const VarId value = inserted_value_.front(), time = inserted_time_.front();
    queue_.clear();
    queued_.assign(constraints_.size(), false);
    auto enqueue = [&](size_t k) {
        if (queued_[k]) return;
        queued_[k] = true;
        queue_.push_back(k);
    };
    for (VarId v : {value, time})
        for (size_t k = 0; k < constraints_.size(); ++k)
            if (involves(constraints_[k], v)) enqueue(k);
    while (!queue_.empty()) {
        const size_t k = queue_.back();
        queue_.pop_back();
        queued_[k] = false;
        Effect effect;
        if (!apply(constraints_[k], box_, &effect)) return {Interval::empty_set(), true};
        if (effect.narrowed)
            for (size_t j = 0; j < constraints_.size(); ++j)
                if (j != k && involves(constraints_[j], value)) enqueue(j);
        if (effect.rounded) enqueue(k);
    }
    return outcome(true);
}

// With a partner, both values narrow and the order of the propagator's work list is that of a
// nested insertion; instead: every reduction to a common fixpoint, in rounds.
LocalProblem::Outcome LocalProblem::fixpoint() {
    const Outcome none{Interval::empty_set(), true};  // empty is exact: propagation narrows no less
    auto general = [](const LocalConstraint& k) { return k.core.kind == ConstraintKind::General; };
    // Propagation applies each expression at least once, to a box inside this first one, and
    // expressions are monotone: each one's result on the first box contains propagation's.
    box_ = vars_;
    for (const LocalConstraint& k : constraints_) {
        if (!general(k)) continue;
        scratch_ = vars_;
        if (!apply(k, scratch_)) return none;
        for (size_t i = 0; i < box_.size(); ++i)
            if (!narrow(box_[i].lo, box_[i].hi, scratch_[i].lo, scratch_[i].hi)) return none;
    }
    // The basic kinds to their greatest fixpoint inside that box, which contains propagation's
    // result (a fixpoint of each of them).
    bool converged = false;
    for (int round = 0; round < kMaxInsertionRounds && !converged; ++round) {
        scratch_ = box_;
        for (const LocalConstraint& k : constraints_)
            if (!general(k) && !apply(k, box_)) return none;
        converged = std::equal(box_.begin(), box_.end(), scratch_.begin(), same_bounds);
    }
    // A fixpoint of every reduction, expressions included, lies inside propagation's result.
    bool exact = converged;
    for (const LocalConstraint& k : constraints_) {
        if (!exact) break;
        if (!general(k)) continue;
        scratch_ = box_;
        exact = apply(k, scratch_) && std::equal(scratch_.begin(), scratch_.end(), box_.begin(), same_bounds);
    }
    return outcome(exact);
}

// The requirements an insertion into `channel` re-expands, and the partner channels it inserts
// into; computed once per query.
struct Plan {
    struct Partner {
        ChannelId channel;
        Interval time_range;
    };
    std::vector<Partner> partners;
    bool misaligned = false;              // an aligning pair whose channels differ in time now
    std::vector<RequirementId> expanded;  // posed, not fixed, covering the channel or a partner
};

bool covers(const Template& t, ChannelId c) {
    if (t.channels.empty()) return t.tuples != TupleKind::Paired;
    return std::find(t.channels.begin(), t.channels.end(), c) != t.channels.end();
}

// Do two channels have CPs at the same grid times within a time range (exact times in it)?
bool aligned(const Model& m, ChannelId a, ChannelId b, Interval range) {
    const auto [first_a, last_a] = m.cps_in_time_range(a, range.lo, range.hi);
    const auto [first_b, last_b] = m.cps_in_time_range(b, range.lo, range.hi);
    if (last_a - first_a != last_b - first_b) return false;
    const auto& cps_a = m.channel(a).cps;
    const auto& cps_b = m.channel(b).cps;
    for (int32_t i = 0; i < last_a - first_a; ++i)
        if (m.var(m.cp(cps_a[static_cast<size_t>(first_a + i)]).time_var).value !=
            m.var(m.cp(cps_b[static_cast<size_t>(first_b + i)]).time_var).value)
            return false;
    return true;
}

Plan make_plan(const Model& m, ChannelId channel) {
    Plan plan;
    std::vector<ChannelId> touched{channel};
    for (const RequirementId id : m.live_requirements()) {
        const Requirement& r = m.requirement(id);
        const Template& t = r.tmpl;
        if (!r.posed || t.tuples != TupleKind::Paired || !t.align || !m.auto_align() || !covers(t, channel)) continue;
        const ChannelId other = t.channels[0] == channel ? t.channels[1] : t.channels[0];
        if (other == channel) continue;
        if (!aligned(m, channel, other, t.time_range)) plan.misaligned = true;
        plan.partners.push_back({other, t.time_range});
        touched.push_back(other);
    }
    for (const RequirementId id : m.live_requirements()) {
        if (!m.requirement(id).posed) continue;
        const Template& t = m.requirement(id).tmpl;
        if (t.tuples == TupleKind::Fixed) continue;  // fixed tuples do not follow insertions
        if (std::any_of(touched.begin(), touched.end(), [&](ChannelId c) { return covers(t, c); }))
            plan.expanded.push_back(id);
    }
    return plan;
}

// Builds and reduces the small problem at each time grid point.
class RegionBuilder {
public:
    RegionBuilder(const Model& model, ChannelId channel) : m_(model), channel_(channel), plan_(make_plan(model, channel)),
                                                           problem_(model) {}

    bool occupied(int64_t t) {
        const auto& cps = m_.channel(channel_).cps;
        const size_t at = position_of(channel_, t);
        return at < cps.size() && m_.var(m_.cp(cps[at]).time_var).value == t;
    }

    InsertionPoint at(int64_t t) {
        const double time = m_.grid(VarKind::Time).value(t);
        if (plan_.misaligned) {
            const Channel& ch = m_.channel(channel_);
            const Grid& vg = m_.grid(VarKind::Value);
            return {time, {vg.value(vg.ceil_index(ch.value_min)), vg.value(vg.floor_index(ch.value_max))}, false};
        }
        collect_inserted(t, time);
        for (size_t i = 0; i < inserted_.size(); ++i) {
            const InsertedCp& x = inserted_[i];
            const TupleCp self{-1, static_cast<int>(i)};
            if (x.previous >= 0) problem_.add_ordering(self, {x.previous, -1});
            if (x.next >= 0) problem_.add_ordering({x.next, -1}, self);
        }
        for (RequirementId id : plan_.expanded) expand(id, time, t);
        const LocalProblem::Outcome outcome = problem_.reduce();
        return {time, outcome.value, outcome.exact};
    }

private:
    void collect_inserted(int64_t t, double time) {
        problem_.clear();
        inserted_.clear();
        add_inserted(channel_, t);
        for (const Plan::Partner& p : plan_.partners) {
            if (!p.time_range.contains(time)) continue;
            if (inserted_index(p.channel) >= 0) continue;
            add_inserted(p.channel, t);
        }
    }
    void add_inserted(ChannelId c, int64_t t) {
        const auto& cps = m_.channel(c).cps;
        InsertedCp x{c, position_of(c, t)};
        if (x.position > 0) x.previous = cps[x.position - 1];
        if (x.position < cps.size()) x.next = cps[x.position];
        inserted_.push_back(x);
        problem_.add_inserted(c, t);
    }
    int inserted_index(ChannelId c) const {
        for (size_t i = 0; i < inserted_.size(); ++i)
            if (inserted_[i].channel == c) return static_cast<int>(i);
        return -1;
    }
    void add_patterns(RequirementId id, std::initializer_list<TupleCp> tuple) {
        const std::span<const TupleCp> cps(tuple.begin(), tuple.size());
        for (const ConstraintPattern& p : m_.requirement(id).tmpl.patterns) problem_.add(p, cps, id);
    }

    void expand(RequirementId id, double time, int64_t t) {
        const Template& tmpl = m_.requirement(id).tmpl;
        const Interval range = tmpl.time_range;
        if (tmpl.tuples == TupleKind::Paired) {
            expand_paired(id, time, t);
            return;
        }
        for (size_t i = 0; i < inserted_.size(); ++i) {
            const InsertedCp& x = inserted_[i];
            if (!covers(tmpl, x.channel) || !range.contains(time)) continue;
            const TupleCp self{-1, static_cast<int>(i)};
            if (tmpl.tuples == TupleKind::EachCp) {
                add_patterns(id, {self});
                continue;
            }
            if (x.previous >= 0 && range.contains(m_.cp_time(x.previous))) add_patterns(id, {{x.previous, -1}, self});
            if (x.next >= 0 && range.contains(m_.cp_time(x.next))) add_patterns(id, {self, {x.next, -1}});
        }
    }

    // One side of a paired requirement after the insertion: its CPs in the time range.
    struct Side {
        ChannelId channel;
        int32_t first, last;  // the model's CPs in range: [first, last) of the channel's list
        int inserted = -1;    // the inserted CP of this channel, if it is in range
        int32_t new_index = 0;  // its index among the CPs in range
        int32_t count() const { return last - first + (inserted >= 0 ? 1 : 0); }
    };
    Side side_of(RequirementId id, ChannelId c, double time) {
        const Template& tmpl = m_.requirement(id).tmpl;
        Side s{c, 0, 0};
        std::tie(s.first, s.last) = in_range(id, c);
        const int i = inserted_index(c);
        if (i >= 0 && tmpl.time_range.contains(time)) {
            s.inserted = i;
            const auto position = static_cast<int32_t>(inserted_[static_cast<size_t>(i)].position);
            s.new_index = std::clamp(position, s.first, s.last) - s.first;
        }
        return s;
    }
    // The k-th CP in range of a side.
    TupleCp element(const Side& s, int32_t k) const {
        const auto& cps = m_.channel(s.channel).cps;
        if (s.inserted >= 0) {
            if (k == s.new_index) return {-1, s.inserted};
            if (k > s.new_index) --k;
        }
        return {cps[static_cast<size_t>(s.first + k)], -1};
    }
    // The CP in range of a side at time index t (the inserted one, or a model CP), if any.
    std::optional<TupleCp> at_time(const Side& s, int64_t t) {
        if (s.inserted >= 0) return TupleCp{-1, s.inserted};
        const auto& cps = m_.channel(s.channel).cps;
        const size_t at = position_of(s.channel, t);
        if (at < static_cast<size_t>(s.first) || at >= static_cast<size_t>(s.last)) return std::nullopt;
        if (m_.var(m_.cp(cps[at]).time_var).value != t) return std::nullopt;
        return TupleCp{cps[at], -1};
    }

    // Model::expand_channel's pairing: by index when both sides have as many CPs in range, else
    // the CPs that share a time. Only tuples with an inserted CP are new.
    void expand_paired(RequirementId id, double time, int64_t t) {
        const Template& tmpl = m_.requirement(id).tmpl;
        const Side a = side_of(id, tmpl.channels[0], time), b = side_of(id, tmpl.channels[1], time);
        if (a.inserted < 0 && b.inserted < 0) return;
        if (a.count() == b.count()) {
            if (a.inserted >= 0) add_patterns(id, {element(a, a.new_index), element(b, a.new_index)});
            if (b.inserted >= 0 && !(a.inserted >= 0 && a.new_index == b.new_index))
                add_patterns(id, {element(a, b.new_index), element(b, b.new_index)});
            return;
        }
        if (a.inserted >= 0) {
            if (const auto other = at_time(b, t)) add_patterns(id, {{-1, a.inserted}, *other});
        }
        if (b.inserted >= 0 && a.inserted < 0) {
            if (const auto other = at_time(a, t)) add_patterns(id, {*other, {-1, b.inserted}});
        }
    }

    // Where a CP at time index t goes in a channel's list (the first CP not before it). The
    // region is asked for in increasing t, so after one binary search per channel a cursor
    // moves forward: a query costs what it covers, whatever the length of the take.
    size_t position_of(ChannelId c, int64_t t) {
        const auto& cps = m_.channel(c).cps;
        auto time = [&](size_t i) { return m_.var(m_.cp(cps[i]).time_var).value; };
        auto it = std::find_if(cursors_.begin(), cursors_.end(), [&](const Cursor& k) { return k.channel == c; });
        if (it == cursors_.end() || (it->position > 0 && time(it->position - 1) >= t)) {
            const auto found = std::lower_bound(cps.begin(), cps.end(), t,
                                                [&](CpId x, int64_t tt) { return m_.var(m_.cp(x).time_var).value < tt; });
            const auto position = static_cast<size_t>(found - cps.begin());
            if (it == cursors_.end()) cursors_.push_back({c, position});
            else it->position = position;
            return position;
        }
        while (it->position < cps.size() && time(it->position) < t) ++it->position;
        return it->position;
    }
    // The model's CPs of a channel in a requirement's time range, which no insertion changes.
    std::pair<int32_t, int32_t> in_range(RequirementId id, ChannelId c) {
        for (const RangeOfCps& r : ranges_)
            if (r.requirement == id && r.channel == c) return {r.first, r.last};
        const Interval range = m_.requirement(id).tmpl.time_range;
        const auto [first, last] = m_.cps_in_time_range(c, range.lo, range.hi);
        ranges_.push_back({id, c, first, last});
        return {first, last};
    }

    struct Cursor {
        ChannelId channel;
        size_t position;
    };
    struct RangeOfCps {
        RequirementId requirement;
        ChannelId channel;
        int32_t first, last;
    };
    const Model& m_;
    ChannelId channel_;
    Plan plan_;
    LocalProblem problem_;
    std::vector<InsertedCp> inserted_;
    std::vector<Cursor> cursors_;
    std::vector<RangeOfCps> ranges_;
};

}  // namespace

std::vector<InsertionPoint> insertion_region(const Model& model, ChannelId channel, double t0, double t1) {
    if (!model.valid_channel(channel)) fail(MIEN_ERROR_NOT_FOUND, fmt::format("no channel with index {}", channel));
    if (!std::isfinite(t0) || !std::isfinite(t1) || t0 > t1)
        fail(MIEN_ERROR_INVALID_ARGUMENT, fmt::format("insertion range [{}, {}] is not a finite interval", t0, t1));
    const Grid& tg = model.grid(VarKind::Time);
    const int64_t first = tg.ceil_index(t0), last = tg.floor_index(t1);
    if (last - first > 100000) fail(MIEN_ERROR_INVALID_ARGUMENT, "insertion range spans more than 100000 grid points");
    const ModelOptions& o = model.options();
    RegionBuilder builder(model, channel);
    std::vector<InsertionPoint> out;
    out.reserve(static_cast<size_t>(std::max<int64_t>(0, last - first + 1)));
    for (int64_t t = first; t <= last; ++t) {
        if (builder.occupied(t)) continue;
        if (tg.value(t) < o.time_min || tg.value(t) > o.time_max)
            fail(MIEN_ERROR_INVALID_ARGUMENT, fmt::format("channel '{}': frame {} is outside the time domain",
                                                          model.channel(channel).name, tg.value(t)));
        out.push_back(builder.at(t));
    }
    return out;
}

}  // namespace mien
