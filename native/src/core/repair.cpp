#include "core/repair.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <fmt/format.h>
#include <functional>
#include <optional>
#include <unordered_map>
#include <unordered_set>

#include "core/error.hpp"
#include "mien/mien.h"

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

namespace {

// Budget for the small searches that test subsets of requirements.
constexpr int64_t kExplainBudget = 2000;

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

// How far (grid steps) a free variable may move off the search's point to meet a constraint
// exactly next to a variable whose exact value lies between grid points, and how often the
// search may run again with such a variable kept off its point.
constexpr int64_t kMaxNudge = 4;
constexpr int kExactRounds = 8;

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
ExactResult make_exact(const Model& model, std::vector<std::pair<VarId, int64_t>>& values,
                       const std::function<bool(VarId)>& is_set) {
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
    auto step_to = [&](const Constraint& k, const auto& meets) -> std::optional<std::pair<VarId, int64_t>> {
        for (int64_t step = 1; step <= kMaxNudge; ++step)
            for (int i = 0; i < k.arity; ++i) {
                const VarId v = k.vars[i];
                auto it = result.find(v);
                if (it == result.end() || is_set(v)) continue;
                int64_t& index = values[it->second.slot].second;
                const int64_t was = index;
                for (int64_t to : {was + step, was - step}) {
                    if (to < model.var(v).base_lo || to > model.var(v).base_hi) continue;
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
        const Constraint& k = model.constraint(c);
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
        if (const auto moved = step_to(model.constraint(c), [&](VarId) { return holds(c); })) {
            const auto [v, was] = *moved;
            int64_t& index = values[result.at(v).slot].second;
            const Variable& var = model.var(v);
            unmet.way_out = index > was ? Restriction{v, index, var.base_hi} : Restriction{v, var.base_lo, index};
            index = was;
        }
        out.unmet.push_back(unmet);
    }
    return out;
}

// find_solution, then make_exact. Where a constraint still breaks next to an exact value
// outside the result, the free variable that can meet it is kept on that side of its point and
// the search runs again, a few rounds at most. `fixed`: points of the store that belong to the
// result (the user's set variables). On failure the store is as it was given.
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
        out.exact = make_exact(model, out.values, is_set);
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

// No result holds exactly: the conflict names the constraint's requirement and the protected
// value next to it.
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

}  // namespace

Edit::Edit(Model& model) : model_(model), store_(model, DomainStore::Default::Current), propagator_(model) {}

Edit::Edit(Model& model, std::vector<CpId> grabbed, BlockingPolicy policy) : Edit(model) {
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
    for (VarId v : set_vars_) store_.init(v, model.var(v).base_lo, model.var(v).base_hi);
    for (VarId v : free_vars_) store_.init(v, model.var(v).base_lo, model.var(v).base_hi);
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
    for (size_t i = 0; i < grabbed_.size(); ++i) {
        const ControlPoint& p = model.cp(grabbed_[i]);
        bands_[i] = {store_.interval(p.time_var), store_.interval(p.value_var)};
    }
    for (VarId v : free_vars_)
        if (store_.is_point(v)) frozen_.push_back(v);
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
            const Constraint& k = model_.constraint(c);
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
    }
}

Edit::Outcome Edit::try_positions(const std::vector<int64_t>& times, const std::vector<int64_t>& values) {
    store_.undo(base_mark_);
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
    if (propagator_.run(store_) != kNoConstraint) {
        store_.undo(base_mark_);
        return Outcome::NoRepair;
    }
    SolveRequest request;
    request.choice = Choice::Best;
    request.budget = model_.options().search_budget;
    request.order = free_vars_;
    request.preferred = preferred_;
    return take(search_exactly(model_, store_, propagator_, request, set_vars_,
                               [this](VarId v) { return is_set(v); }));
}

Edit::Outcome Edit::take(ExactSearch&& found) {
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
    // why: explain() where no repair exists on the grid, take() where none holds exactly.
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
    const Outcome outcome = take(search_exactly(model_, store_, propagator_, request, {}, [](VarId) { return false; }));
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

std::vector<std::pair<double, Interval>> insertion_region(Model& model, ChannelId channel, double t0, double t1) {
    if (!model.valid_channel(channel)) fail(MIEN_ERROR_NOT_FOUND, fmt::format("no channel with index {}", channel));
    if (!std::isfinite(t0) || !std::isfinite(t1) || t0 > t1)
        fail(MIEN_ERROR_INVALID_ARGUMENT, fmt::format("insertion range [{}, {}] is not a finite interval", t0, t1));
    const Grid& tg = model.grid(VarKind::Time);
    const int64_t first = tg.ceil_index(t0), last = tg.floor_index(t1);
    if (last - first > 100000) fail(MIEN_ERROR_INVALID_ARGUMENT, "insertion range spans more than 100000 grid points");
    std::vector<std::pair<double, Interval>> out;
    const auto& cps = model.channel(channel).cps;
    std::unordered_set<int64_t> occupied;
    for (CpId id : cps) occupied.insert(model.var(model.cp(id).time_var).value);
    const double neutral = model.channel(channel).neutral;
    for (int64_t t = first; t <= last; ++t) {
        if (occupied.count(t)) continue;
        Model trial = model;  // templates expand on the trial CP as they would on a real one
        const CpId first_new = trial.cp_id_limit();
        const CpId id = trial.insert_cp(channel, tg.value(t), neutral);
        // Every other CP is blocking; the new CP and any partners the insertion added (symmetry)
        // keep their time and take any value the constraints allow.
        DomainStore store(trial, DomainStore::Default::Current);
        Propagator propagator(trial);
        for (CpId q = first_new; q < trial.cp_id_limit(); ++q) {
            if (!trial.valid_cp(q)) continue;
            const VarId v = trial.cp(q).value_var;
            store.init(v, trial.var(v).base_lo, trial.var(v).base_hi);
            propagator.enqueue_var(v);
            propagator.enqueue_var(trial.cp(q).time_var);
        }
        const bool ok = propagator.run(store) == kNoConstraint;
        out.push_back({tg.value(t), ok ? store.interval(trial.cp(id).value_var) : Interval::empty_set()});
    }
    return out;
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
