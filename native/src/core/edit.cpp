// Edit: grabbing CPs under a blocking policy, their bands, repairs of a drag, commit.
#include "core/edit.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <fmt/format.h>
#include <unordered_map>
#include <unordered_set>

#include "core/error.hpp"
#include "core/exactness.hpp"
#include "mien/mien.h"

namespace mien {

Edit::Edit(Model& model) : model_(model), store_(model, DomainStore::Default::Current), propagator_(model) {}

Edit::Edit(Model& model, std::vector<CpId> grabbed, BlockingPolicy policy, Bands bands) : Edit(model) {
    if (grabbed.empty()) fail(MIEN_ERROR_INVALID_ARGUMENT, "no control point to grab");
    std::unordered_set<CpId> unique;
    for (CpId id : grabbed) {
        if (!model.valid_cp(id)) fail(MIEN_ERROR_NOT_FOUND, fmt::format("no control point with id {}", id));
        if (!unique.insert(id).second) fail(MIEN_ERROR_INVALID_ARGUMENT, fmt::format("control point {} given twice", id));
    }
    if (!(policy.window >= 0) || std::isinf(policy.window))
        fail(MIEN_ERROR_INVALID_ARGUMENT, "the local window must be a finite number of frames, 0 or more");
    grabbed_ = std::move(grabbed);
    policy_ = policy;
    collect_free(policy);
    if (policy.flags & MIEN_BLOCK_KEEP_VIOLATIONS) leave_out_violated();
    for (VarId v : set_vars_) store_.init(v, model.base_lo(v), model.base_hi(v));
    for (VarId v : free_vars_) store_.init(v, model.base_lo(v), model.base_hi(v));
    for (VarId v : set_vars_) propagator_.enqueue_var(v);
    for (VarId v : free_vars_) propagator_.enqueue_var(v);
    ConstraintId failed = propagator_.run(store_);
    base_mark_ = store_.mark();
    bands_.resize(grabbed_.size());
    if (failed != kNoConstraint) {
        grab_ok_ = false;
        std::vector<int64_t> t, v;
        for (CpId id : grabbed_) {
            t.push_back(model.var(model.cp(id).time_var).value);
            v.push_back(model.var(model.cp(id).value_var).value);
        }
        for (size_t i = 0; i < grabbed_.size(); ++i) {
            const ControlPoint& p = model.cp(grabbed_[i]);
            bands_[i] = {Interval::point(model.grid_value(p.time_var)), Interval::point(model.grid_value(p.value_var))};
        }
        explain(t, v, true);
        return;
    }
    if (bands == Bands::Shaved) {
        shave_bands();
        base_mark_ = store_.mark();
    }
    for (size_t i = 0; i < grabbed_.size(); ++i) {
        const ControlPoint& p = model.cp(grabbed_[i]);
        bands_[i] = {store_.interval(p.time_var), store_.interval(p.value_var)};
    }
    for (VarId v : free_vars_)
        if (store_.is_point(v)) frozen_.push_back(v);
}

// Interval propagation reasons one constraint at a time, so where constraints interact (a sum
// and a ratio over the same keys) a grabbed key's domain can be wider than any repair. Its ends
// are shaved: a part [lo, x] (or [x, hi]) on which propagation fails has no repair and is cut;
// the largest such part is found by bisection, since a part inside a failing one fails too.
void Edit::shave_bands() {
    auto fails = [this](VarId v, int64_t lo, int64_t hi) {
        const size_t mark = store_.mark();
        bool failed = !store_.narrow(v, lo, hi);
        if (!failed) {
            propagator_.enqueue_var(v);
            failed = propagator_.run(store_) != kNoConstraint;
        }
        store_.undo(mark);
        return failed;
    };
    for (VarId v : set_vars_) {
        const int64_t lo = store_.lo(v), hi = store_.hi(v);
        if (lo == hi) continue;
        int64_t new_lo = lo, new_hi = hi;
        if (fails(v, lo, lo)) {  // [lo, a] fails, [lo, b] does not
            int64_t a = lo, b = hi;
            while (b - a > 1) {
                const int64_t mid = a + (b - a) / 2;
                (fails(v, lo, mid) ? a : b) = mid;
            }
            new_lo = b;
        }
        // Propagation is incomplete: both ends can fail while the whole passes. Then nothing
        // is cut; the search decides.
        if (new_lo > lo && fails(v, new_lo, hi)) continue;
        if (new_lo < hi && fails(v, hi, hi)) {  // [a, hi] fails, [b, hi] does not
            int64_t a = hi, b = new_lo;
            while (a - b > 1) {
                const int64_t mid = b + (a - b) / 2;
                (fails(v, mid, hi) ? a : b) = mid;
            }
            new_hi = b;
        }
        if (new_lo == lo && new_hi == hi) continue;
        store_.narrow(v, new_lo, new_hi);
        propagator_.enqueue_var(v);
        propagator_.run(store_);  // cannot fail: the cut parts held no solution
    }
}

void Edit::leave_out_violated() {
    for (VarId v : free_vars_)
        for (ConstraintId c : model_.constraints_of(v)) {
            const Constraint& k = model_.constraint(c);
            if (k.requirement == kBuiltinOrdering || left_out_.count(c)) continue;
            double x[4];
            bool over_set = false;
            for (int i = 0; i < k.arity; ++i) {
                over_set = over_set || is_set(k.vars[i]);
                x[i] = model_.var(k.vars[i]).exact;
            }
            if (!over_set && !k.satisfied(x, kBrokenTolerance)) left_out_.insert(c);
        }
    if (!left_out_.empty()) propagator_.set_filter([this](ConstraintId c) { return left_out_.count(c) == 0; });
}

bool Edit::is_set(VarId v) const { return std::find(set_vars_.begin(), set_vars_.end(), v) != set_vars_.end(); }

void Edit::collect_free(BlockingPolicy policy) {
    const bool local = policy.flags & MIEN_BLOCK_LOCAL;
    const bool left_to_right = policy.flags & MIEN_BLOCK_LEFT_TO_RIGHT;
    const bool keep_timing = policy.flags & MIEN_BLOCK_KEEP_TIMING;
    const bool keep_values = policy.flags & MIEN_BLOCK_KEEP_VALUES;
    std::vector<double> grabbed_times;
    for (CpId id : grabbed_) grabbed_times.push_back(model_.cp_time(id));
    const double earliest = *std::min_element(grabbed_times.begin(), grabbed_times.end());
    auto distance = [&](CpId id) {
        double t = model_.cp_time(id), best = kInf;
        for (double g : grabbed_times) best = std::min(best, std::fabs(t - g));
        return best;
    };
    auto blocked = [&](VarId v) {
        const Variable& var = model_.var(v);
        if (var.kind == VarKind::Time && keep_timing) return true;
        if (var.kind == VarKind::Value && keep_values) return true;
        if (left_to_right && model_.cp_time(var.cp) < earliest) return true;
        if (local && distance(var.cp) > policy.window + 1e-9) return true;
        return false;
    };
    std::unordered_set<VarId> seen;
    std::vector<VarId> frontier;
    for (CpId id : grabbed_) {
        const ControlPoint& p = model_.cp(id);
        for (VarId v : {p.time_var, p.value_var}) {  // set by the user, whatever the policy
            seen.insert(v);
            set_vars_.push_back(v);
            frontier.push_back(v);
        }
    }
    // Free variables: those reachable from the set ones through constraints without passing a
    // blocking variable (a blocking variable is a constant to propagation).
    while (!frontier.empty()) {
        VarId v = frontier.back();
        frontier.pop_back();
        for (ConstraintId c : model_.constraints_of(v)) {
            const ConstraintCore& k = model_.core(c);
            for (int i = 0; i < k.arity; ++i) {
                VarId w = k.vars[i];
                if (!seen.insert(w).second) continue;
                if (blocked(w)) continue;
                free_vars_.push_back(w);
                frontier.push_back(w);
            }
        }
    }
    // Importance for the best repair: far variables first, so they keep their values and the
    // change is absorbed next to the set CPs.
    std::vector<std::pair<double, VarId>> keyed;
    keyed.reserve(free_vars_.size());
    for (VarId v : free_vars_) keyed.push_back({distance(model_.var(v).cp), v});
    std::sort(keyed.begin(), keyed.end(), [](const auto& a, const auto& b) {
        if (a.first != b.first) return a.first > b.first;
        return a.second < b.second;
    });
    free_vars_.clear();
    preferred_.clear();
    for (const auto& [d, v] : keyed) {
        free_vars_.push_back(v);
        preferred_.push_back(model_.var(v).value);
        has_free_times_ = has_free_times_ || model_.var(v).kind == VarKind::Time;
    }
}

Edit::Outcome Edit::try_positions(const std::vector<int64_t>& times, const std::vector<int64_t>& values) {
    // Most repairs move values only. With every free time kept where it is, propagation of speed
    // limits and ratios is exact enough for the search to go straight to a repair, where with
    // free times it can spend its whole budget in a part of the tree that has none. Only when
    // that finds nothing do the free times take part.
    if (has_free_times_) {
        const Outcome kept_timing = search_from(times, values, true);
        if (kept_timing == Outcome::Repaired) return kept_timing;
    }
    return search_from(times, values, false);
}

Edit::Outcome Edit::search_from(const std::vector<int64_t>& times, const std::vector<int64_t>& values,
                                bool keep_free_times) {
    store_.undo(base_mark_);
    search_gave_up_ = false;
    for (size_t i = 0; i < grabbed_.size(); ++i) {
        const ControlPoint& p = model_.cp(grabbed_[i]);
        if (is_set(p.time_var)) {
            if (!store_.narrow(p.time_var, times[i], times[i])) return Outcome::NoRepair;
            propagator_.enqueue_var(p.time_var);
        }
        if (is_set(p.value_var)) {
            if (!store_.narrow(p.value_var, values[i], values[i])) return Outcome::NoRepair;
            propagator_.enqueue_var(p.value_var);
        }
    }
    if (keep_free_times)
        for (VarId v : free_vars_) {
            if (model_.var(v).kind != VarKind::Time) continue;
            const int64_t now = model_.var(v).value;
            if (!store_.narrow(v, now, now)) {
                store_.undo(base_mark_);
                return Outcome::NoRepair;
            }
            propagator_.enqueue_var(v);
        }
    if (propagator_.run(store_) != kNoConstraint) {
        store_.undo(base_mark_);
        return Outcome::NoRepair;
    }
    SolveRequest request;
    request.choice = Choice::Best;
    request.budget = keep_free_times ? std::max<int64_t>(1, model_.options().search_budget / 4)
                                     : model_.options().search_budget;
    request.order = free_vars_;
    request.preferred = preferred_;
    return adopt_search(search_exactly(model_, store_, propagator_, request, set_vars_,
                               [this](VarId v) { return is_set(v); }));
}

Edit::Outcome Edit::adopt_search(ExactSearch&& found) {
    search_gave_up_ = found.solved.status == SolveStatus::GaveUp;
    if (found.solved.status != SolveStatus::Solved) {
        store_.undo(base_mark_);
        return Outcome::NoRepair;
    }
    if (!found.exact.unmet.empty()) {
        store_.undo(base_mark_);
        conflict_ = inexact_conflict(model_, found.exact.unmet.front().constraint);
        conflict_.cps = grabbed_;
        conflict_.involves_change = true;
        return Outcome::Inexact;
    }
    result_ = std::move(found.values);
    to_grid_ = std::move(found.exact.on_grid);
    has_result_ = true;
    return Outcome::Repaired;
}

bool Edit::update(std::span<const double> times, std::span<const double> values, bool stop_at_boundary,
                  double* reached) {
    if (times.size() != grabbed_.size() || values.size() != grabbed_.size())
        fail(MIEN_ERROR_INVALID_ARGUMENT,
             fmt::format("expected {} positions (one per grabbed key), got {}", grabbed_.size(), times.size()));
    for (size_t i = 0; i < times.size(); ++i)
        if (std::isinf(times[i]) || std::isinf(values[i]))
            fail(MIEN_ERROR_INVALID_ARGUMENT, fmt::format("position {} is infinite", i));
    const Grid& tg = model_.grid(VarKind::Time);
    const Grid& vg = model_.grid(VarKind::Value);
    std::vector<int64_t> start_t, start_v, target_t, target_v;
    std::vector<int> inward_t, inward_v;  // per CP: the way into the band where it was clamped
    bool clamped = false;
    for (size_t i = 0; i < grabbed_.size(); ++i) {
        const ControlPoint& p = model_.cp(grabbed_[i]);
        const int64_t t0 = model_.var(p.time_var).value, v0 = model_.var(p.value_var).value;
        start_t.push_back(t0);
        start_v.push_back(v0);
        const int64_t want_t = std::isnan(times[i]) || !is_set(p.time_var) ? t0 : tg.nearest_index(times[i]);
        const int64_t want_v = std::isnan(values[i]) || !is_set(p.value_var) ? v0 : vg.nearest_index(values[i]);
        // The grabbed CP stops at the edge of its band (paper 3.5: it can be moved only there).
        const int64_t t = std::clamp(want_t, tg.ceil_index(bands_[i].time.lo), tg.floor_index(bands_[i].time.hi));
        const int64_t v = std::clamp(want_v, vg.ceil_index(bands_[i].value.lo), vg.floor_index(bands_[i].value.hi));
        target_t.push_back(t);
        target_v.push_back(v);
        inward_t.push_back(t < want_t ? -1 : t > want_t ? 1 : 0);
        inward_v.push_back(v < want_v ? -1 : v > want_v ? 1 : 0);
        clamped = clamped || t != want_t || v != want_v;
    }
    if (!grab_ok_) return false;
    // On failure the edit keeps its previous result (a repaired one, or none); conflict_ says
    // why: explain() where no repair exists on the grid, adopt_search() where none holds exactly.
    Outcome outcome = try_positions(target_t, target_v);
    // The band is the grid's view of the blocking variables: next to one whose exact value lies
    // between grid points, its exact edge can be a step or two inside. A CP clamped to the edge
    // goes there.
    if (outcome == Outcome::Inexact && clamped) {
        const Conflict at_edge = conflict_;
        for (int64_t step = 1; outcome != Outcome::Repaired && step <= kMaxNudge; ++step) {
            std::vector<int64_t> t = target_t, v = target_v;
            for (size_t i = 0; i < t.size(); ++i) {
                t[i] += step * inward_t[i];
                v[i] += step * inward_v[i];
            }
            outcome = try_positions(t, v);
        }
        if (outcome != Outcome::Repaired) {  // what is wrong is what the edge broke
            outcome = Outcome::Inexact;
            conflict_ = at_edge;
        }
    }
    if (outcome == Outcome::Repaired) {
        if (reached) *reached = 1.0;
        return true;
    }
    if (!stop_at_boundary) {
        if (outcome == Outcome::NoRepair) explain(target_t, target_v, false);
        return false;
    }
    // The band is per variable; jointly the target may still be infeasible. Go as far along
    // the straight line from the start as a repair exists.
    outcome = try_positions(start_t, start_v);
    if (outcome != Outcome::Repaired) {
        if (outcome == Outcome::NoRepair) explain(start_t, start_v, false);
        return false;
    }
    double lo = 0, hi = 1;
    std::vector<int64_t> best_t = start_t, best_v = start_v, t(start_t.size()), v(start_v.size());
    for (int iter = 0; iter < 16; ++iter) {
        double mid = 0.5 * (lo + hi);
        for (size_t i = 0; i < t.size(); ++i) {
            t[i] = start_t[i] + static_cast<int64_t>(std::llround(mid * static_cast<double>(target_t[i] - start_t[i])));
            v[i] = start_v[i] + static_cast<int64_t>(std::llround(mid * static_cast<double>(target_v[i] - start_v[i])));
        }
        if (try_positions(t, v) == Outcome::Repaired) {
            lo = mid;
            best_t = t;
            best_v = v;
        } else {
            hi = mid;
        }
    }
    try_positions(best_t, best_v);
    if (reached) *reached = lo;
    return true;
}
std::vector<CpChange> Edit::changes() const {
    std::vector<CpChange> out;
    if (!has_result_) return out;
    std::unordered_map<CpId, size_t> index;
    for (const auto& [v, value] : result_) {
        const Variable& var = model_.var(v);
        if (!moves(v, value)) continue;
        auto it = index.find(var.cp);
        if (it == index.end()) {
            index.emplace(var.cp, out.size());
            out.push_back({var.cp, model_.cp_time(var.cp), model_.cp_value(var.cp)});
            it = index.find(var.cp);
        }
        const double x = model_.grid_of(v).value(value);
        if (var.kind == VarKind::Time) out[it->second].time = x;
        else out[it->second].value = x;
    }
    std::sort(out.begin(), out.end(), [](const CpChange& a, const CpChange& b) { return a.cp < b.cp; });
    return out;
}

std::vector<CpStatus> Edit::statuses() const {
    std::vector<CpStatus> out;
    std::unordered_map<CpId, size_t> index;
    auto status_of = [&](VarId v) {
        if (is_set(v)) return VarStatus::Set;
        if (std::find(frozen_.begin(), frozen_.end(), v) != frozen_.end()) return VarStatus::Frozen;
        if (std::find(free_vars_.begin(), free_vars_.end(), v) != free_vars_.end()) return VarStatus::Free;
        return VarStatus::Blocking;
    };
    auto add = [&](CpId id) {
        if (index.count(id)) return;
        index.emplace(id, out.size());
        const ControlPoint& p = model_.cp(id);
        out.push_back({id, status_of(p.time_var), status_of(p.value_var)});
    };
    for (CpId id : grabbed_) add(id);
    for (VarId v : free_vars_) add(model_.var(v).cp);
    return out;
}

void Edit::commit() {
    if (!has_result_) fail(MIEN_ERROR_INVALID_ARGUMENT, "the edit has no result to commit (no successful update)");
    std::vector<ChannelId> channels;
    for (const auto& [v, value] : result_) {
        if (!moves(v, value)) continue;
        model_.assign(v, value);
        ChannelId c = model_.cp(model_.var(v).cp).channel;
        if (std::find(channels.begin(), channels.end(), c) == channels.end()) channels.push_back(c);
    }
    for (ChannelId c : channels) {
        model_.resort_channel(c);
        model_.mark_changed(c);
    }
    has_result_ = false;
}

bool Edit::moves(VarId v, int64_t value) const {
    return value != model_.var(v).value || std::binary_search(to_grid_.begin(), to_grid_.end(), v);
}

std::unique_ptr<Edit> Edit::from_assignment(Model& model, std::vector<std::pair<VarId, int64_t>> values,
                                             std::optional<std::vector<VarId>> to_grid) {
    std::unique_ptr<Edit> e(new Edit(model));
    if (!to_grid) {
        ExactResult exact = make_exact(model, values, [](VarId) { return false; });
        if (!exact.unmet.empty()) {
            e->conflict_ = inexact_conflict(model, exact.unmet.front().constraint);
            return e;
        }
        to_grid = std::move(exact.on_grid);
    }
    e->result_ = std::move(values);
    e->to_grid_ = std::move(*to_grid);
    e->has_result_ = true;
    return e;
}

void settle(Model& model, const std::vector<CpId>& set_cps, BlockingPolicy policy, Conflict& conflict) {
    if (set_cps.empty()) return;
    Edit edit(model, set_cps, policy);
    std::vector<double> t, v;
    for (CpId id : set_cps) {
        t.push_back(model.cp_time(id));
        v.push_back(model.cp_value(id));
    }
    if (!edit.update(t, v, false, nullptr)) {
        conflict = edit.conflict();
        fail(MIEN_ERROR_CONFLICT, conflict.message);
    }
    edit.commit();
}

bool Edit::repair_all_free() {
    if (!grab_ok_) return false;
    store_.undo(base_mark_);
    SolveRequest request;
    request.choice = Choice::Best;
    request.budget = model_.options().search_budget;
    request.order = free_vars_;
    request.preferred = preferred_;
    for (VarId v : set_vars_) {
        request.order.push_back(v);
        request.preferred.push_back(model_.var(v).value);
    }
    // nothing is set here: the grabbed CPs are searched for as well
    const Outcome outcome = adopt_search(search_exactly(model_, store_, propagator_, request, {}, [](VarId) { return false; }));
    if (outcome == Outcome::NoRepair) {
        std::vector<int64_t> t, v;
        for (CpId id : grabbed_) {
            t.push_back(model_.var(model_.cp(id).time_var).value);
            v.push_back(model_.var(model_.cp(id).value_var).value);
        }
        explain(t, v, true);
    }
    return outcome == Outcome::Repaired;
}

void settle_around(Model& model, const std::vector<CpId>& cps, BlockingPolicy policy, Conflict& conflict) {
    if (cps.empty()) return;
    Edit edit(model, cps, policy);
    if (!edit.repair_all_free()) {
        conflict = edit.conflict();
        fail(MIEN_ERROR_CONFLICT, conflict.message);
    }
    edit.commit();
}
}  // namespace mien
