#include "core/scale.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <memory>
#include <set>

#include <fmt/format.h>

#include "core/error.hpp"

namespace mien {

namespace {

constexpr int kBisections = 10;

struct Target {
    std::vector<double> times, values;
};

Target targets(const Model& model, const std::vector<CpId>& cps, const ScaleSpec& s) {
    Target out;
    for (CpId id : cps) {
        const double pivot = s.value_around_neutral ? model.channel(model.cp(id).channel).neutral : s.value_pivot;
        out.times.push_back(s.time_pivot + (model.cp_time(id) - s.time_pivot) * s.time_factor);
        out.values.push_back(pivot + (model.cp_value(id) - pivot) * s.value_factor);
    }
    return out;
}

// Is a key at its target, up to the grid it is put on?
bool on_target(const Model& model, double time, double value, double target_time, double target_value) {
    const double ts = model.grid(VarKind::Time).step, vs = model.grid(VarKind::Value).step;
    return std::fabs(time - target_time) <= 0.5 * ts + 1e-9 && std::fabs(value - target_value) <= 0.5 * vs + 1e-12;
}

void check_selection(const Model& model, const std::vector<CpId>& cps, const ScaleSpec& s) {
    if (cps.empty()) fail(MIEN_ERROR_INVALID_ARGUMENT, "nothing is selected to scale");
    std::set<CpId> seen;
    for (CpId id : cps) {
        if (!model.valid_cp(id)) fail(MIEN_ERROR_NOT_FOUND, fmt::format("no control point with id {}", id));
        if (!seen.insert(id).second) fail(MIEN_ERROR_INVALID_ARGUMENT, fmt::format("CP {} is given twice", id));
    }
    for (double x : {s.time_factor, s.time_pivot, s.value_factor, s.value_pivot})
        if (!std::isfinite(x)) fail(MIEN_ERROR_INVALID_ARGUMENT, "scale factors and pivots must be finite");
    if (!(s.time_factor > 0)) fail(MIEN_ERROR_INVALID_ARGUMENT, "the time factor must be above 0 (keys keep their order)");
}

// The uniform scale: one edit grabbing every selected key; each probe repairs from the state
// before it.
class UniformScale {
public:
    UniformScale(Model& model, const std::vector<CpId>& cps, BlockingPolicy policy)
        : model_(model), cps_(cps), edit_(model, cps, policy) {}
    bool grab_ok() const { return edit_.grab_ok(); }
    // An update moves a key that is set beyond its band to the band's edge: that is not the
    // scale asked for, so it counts as no repair.
    bool probe(const ScaleSpec& s) {
        const Target t = targets(model_, cps_, s);
        if (!edit_.update(t.times, t.values, false, nullptr)) return false;
        std::map<CpId, CpChange> moved;
        for (const CpChange& c : edit_.changes()) moved.emplace(c.cp, c);
        for (size_t i = 0; i < cps_.size(); ++i) {
            auto it = moved.find(cps_[i]);
            const double time = it == moved.end() ? model_.cp_time(cps_[i]) : it->second.time;
            const double value = it == moved.end() ? model_.cp_value(cps_[i]) : it->second.value;
            if (!on_target(model_, time, value, t.times[i], t.values[i])) {
                off_target_ = Conflict{};
                off_target_.cps = cps_;
                off_target_.involves_change = true;
                off_target_.message = fmt::format(
                    "the key at frame {:g} of '{}' cannot go to frame {:g}, value {:g}: its requirements allow it no "
                    "further than frame {:g}, value {:g}",
                    model_.cp_time(cps_[i]), model_.channel(model_.cp(cps_[i]).channel).name, t.times[i], t.values[i],
                    time, value);
                return false;
            }
        }
        off_target_.message.clear();
        return true;
    }
    void commit() { edit_.commit(); }
    const Conflict& conflict() const { return off_target_.message.empty() ? edit_.conflict() : off_target_; }

private:
    Model& model_;
    const std::vector<CpId>& cps_;
    Edit edit_;
    Conflict off_target_;  // the last probe's, when its repair left a key short of its target
};

// The fit scale: the keys are put at their scaled places (inner ones kept between the
// unselected keys around them and inside their channel's range), then each channel's first and
// last selected keys are held and everything else is repaired, inside a change of its own.
bool fit_scale(Model& model, const std::vector<CpId>& cps, const ScaleSpec& s, BlockingPolicy policy,
               Conflict& conflict) {
    const Target t = targets(model, cps, s);
    const std::set<CpId> selected(cps.begin(), cps.end());
    const Grid& tg = model.grid(VarKind::Time);
    const Grid& vg = model.grid(VarKind::Value);
    std::vector<CpId> anchors;
    std::set<ChannelId> channels;
    double lo = INFINITY, hi = -INFINITY;
    for (size_t i = 0; i < cps.size(); ++i) {
        const ControlPoint& cp = model.cp(cps[i]);
        const Channel& ch = model.channel(cp.channel);
        channels.insert(cp.channel);
        const auto& list = ch.cps;
        const int32_t at = model.index_in_channel(cps[i]);
        auto first_selected = std::find_if(list.begin(), list.end(), [&](CpId q) { return selected.count(q) > 0; });
        auto last_selected = std::find_if(list.rbegin(), list.rend(), [&](CpId q) { return selected.count(q) > 0; });
        if (*first_selected == cps[i] || *last_selected == cps[i]) anchors.push_back(cps[i]);
        double before = -INFINITY, after = INFINITY;  // the unselected neighbours
        for (int32_t j = at - 1; j >= 0 && before == -INFINITY; --j)
            if (!selected.count(list[static_cast<size_t>(j)])) before = model.cp_time(list[static_cast<size_t>(j)]) + tg.step;
        for (size_t j = static_cast<size_t>(at) + 1; j < list.size() && after == INFINITY; ++j)
            if (!selected.count(list[j])) after = model.cp_time(list[j]) - tg.step;
        const double time = std::clamp(t.times[i], std::min(before, after), std::max(before, after));
        lo = std::min(lo, time);
        hi = std::max(hi, time);
        model.assign(cp.time_var, tg.nearest_index(time));
        model.assign(cp.value_var, vg.nearest_index(std::clamp(t.values[i], ch.value_min, ch.value_max)));
    }
    for (ChannelId c : channels) {
        model.resort_channel(c);
        model.mark_changed(c);
    }
    // No selected key is too far from a held one to be repaired.
    policy.window = std::max(policy.window, hi - lo);
    std::vector<std::pair<double, double>> placed;
    for (CpId id : anchors) placed.emplace_back(model.cp_time(id), model.cp_value(id));
    try {
        settle(model, anchors, policy, conflict);
    } catch (const Error& e) {
        if (e.status() != MIEN_ERROR_CONFLICT) throw;
        return false;
    }
    for (size_t i = 0; i < anchors.size(); ++i)
        if (!on_target(model, model.cp_time(anchors[i]), model.cp_value(anchors[i]), placed[i].first, placed[i].second))
            return false;
    return true;
}

bool fit_probe(Model& model, const std::vector<CpId>& cps, const ScaleSpec& s, BlockingPolicy policy, bool keep,
               Conflict& conflict) {
    model.begin_change();
    bool ok = false;
    try {
        ok = fit_scale(model, cps, s, policy, conflict);
    } catch (...) {
        model.roll_back_change();
        throw;
    }
    if (ok && keep) model.keep_change();
    else model.roll_back_change();
    return ok;
}

// The largest fraction in [0, 1] at which probe() holds, given that it holds at 0: the first
// boundary met on the way, bracketed from 1/256 doubling, then bisected to 1/1024 of the
// bracket (so a bound near the start is found as finely as one far from it).
template <typename Probe>
double furthest(Probe&& probe) {
    double good = 0, bad = 1.0 / 256;
    while (probe(bad)) {
        if (bad >= 1) return 1;
        good = bad;
        bad = std::min(1.0, bad * 2);
    }
    for (int i = 0; i < kBisections; ++i) {
        const double mid = 0.5 * (good + bad);
        (probe(mid) ? good : bad) = mid;
    }
    return good;
}

}  // namespace

ScaleSpec partial(const ScaleSpec& spec, double fraction) {
    ScaleSpec s = spec;
    s.time_factor = 1 + (spec.time_factor - 1) * fraction;
    s.value_factor = 1 + (spec.value_factor - 1) * fraction;
    return s;
}

double scale_selection(Model& model, const std::vector<CpId>& cps, const ScaleSpec& spec, BlockingPolicy policy,
                       bool stop_at_boundary, Conflict& conflict) {
    check_selection(model, cps, spec);
    if (!spec.fit) {
        UniformScale scale(model, cps, policy);
        auto refuse = [&] {
            conflict = scale.conflict();
            fail(MIEN_ERROR_CONFLICT, conflict.message);
        };
        if (!scale.grab_ok()) refuse();
        if (scale.probe(spec)) {
            scale.commit();
            return 1.0;
        }
        Conflict at_target = scale.conflict();
        if (!stop_at_boundary || !scale.probe(partial(spec, 0))) {
            conflict = at_target;
            fail(MIEN_ERROR_CONFLICT, conflict.message);
        }
        const double reached = furthest([&](double f) { return scale.probe(partial(spec, f)); });
        if (!scale.probe(partial(spec, reached))) refuse();
        scale.commit();
        return reached;
    }
    if (fit_probe(model, cps, spec, policy, true, conflict)) return 1.0;
    Conflict at_target = conflict;
    Conflict ignored;
    if (!stop_at_boundary || !fit_probe(model, cps, partial(spec, 0), policy, false, ignored)) {
        conflict = at_target;
        fail(MIEN_ERROR_CONFLICT, conflict.message);
    }
    const double reached =
        furthest([&](double f) { return fit_probe(model, cps, partial(spec, f), policy, false, ignored); });
    if (!fit_probe(model, cps, partial(spec, reached), policy, true, conflict)) fail(MIEN_ERROR_CONFLICT, conflict.message);
    conflict = Conflict{};
    return reached;
}

FactorRange scale_range(Model& model, const std::vector<CpId>& cps, const ScaleSpec& spec, BlockingPolicy policy,
                        double limit) {
    check_selection(model, cps, spec);
    if (!std::isfinite(limit) || limit <= 1) fail(MIEN_ERROR_INVALID_ARGUMENT, "the factor limit must be above 1");
    std::unique_ptr<UniformScale> uniform;
    if (!spec.fit) {
        uniform = std::make_unique<UniformScale>(model, cps, policy);
        if (!uniform->grab_ok()) return {};
    }
    Conflict ignored;
    auto holds = [&](const ScaleSpec& s) {
        return uniform ? uniform->probe(s) : fit_probe(model, cps, s, policy, false, ignored);
    };
    ScaleSpec base = spec;
    base.time_factor = base.value_factor = 1;
    FactorRange r;
    if (!holds(base)) return r;
    // Each bound is found on the line from 1 to the limit; time factors on a log scale.
    auto bound = [&](bool time, double end) {
        const double f = furthest([&](double x) {
            ScaleSpec s = base;
            if (time) s.time_factor = std::pow(end, x);
            else s.value_factor = 1 + (end - 1) * x;
            return holds(s);
        });
        return time ? std::pow(end, f) : 1 + (end - 1) * f;
    };
    r.time_lo = bound(true, 1 / limit);
    r.time_hi = bound(true, limit);
    r.value_lo = bound(false, 0);
    r.value_hi = bound(false, limit);
    return r;
}

}  // namespace mien
