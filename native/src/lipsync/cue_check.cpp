#include "lipsync/cue_check.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <optional>

#include <fmt/format.h>

namespace mien::lipsync {

namespace {

constexpr double kEps = 1e-9;

// A channel read straight between its keys (held before the first and after the last).
struct Polyline {
    std::vector<double> t, v;
    double at(double x) const {
        if (t.empty()) return 0;
        if (x <= t.front()) return v.front();
        if (x >= t.back()) return v.back();
        const size_t i = static_cast<size_t>(std::upper_bound(t.begin(), t.end(), x) - t.begin());
        const double f = (x - t[i - 1]) / (t[i] - t[i - 1]);
        return v[i - 1] + f * (v[i] - v[i - 1]);
    }
};

// a(t) - b(t) (b optional) must lie in [lo, hi].
struct Condition {
    const Polyline* a = nullptr;
    const Polyline* b = nullptr;
    double lo = 0, hi = 0;
    std::string what;
    double at(double x) const { return a->at(x) - (b ? b->at(x) : 0.0); }
};

struct Interval {
    double lo, hi;
};

// Where a linear function from (t0, f0) to (t1, f1) lies in [lo, hi], within [t0, t1].
std::optional<Interval> linear_inside(double t0, double f0, double t1, double f1, double lo, double hi) {
    if (t1 - t0 < kEps) {
        if (f0 >= lo - kEps && f0 <= hi + kEps) return Interval{t0, t1};
        return std::nullopt;
    }
    const double slope = (f1 - f0) / (t1 - t0);
    double a = t0, b = t1;
    if (std::fabs(slope) < kEps) {
        if (f0 < lo - kEps || f0 > hi + kEps) return std::nullopt;
    } else {
        double x_lo = t0 + (lo - f0) / slope, x_hi = t0 + (hi - f0) / slope;
        if (x_lo > x_hi) std::swap(x_lo, x_hi);
        a = std::max(a, x_lo - kEps);
        b = std::min(b, x_hi + kEps);
    }
    if (a > b) return std::nullopt;
    return Interval{a, b};
}

// The earliest time in [from, to] (>= not_before) where every condition holds.
std::optional<double> earliest_meeting(const std::vector<Condition>& cs, double from, double to, double not_before) {
    from = std::max(from, not_before);
    if (from > to + kEps) return std::nullopt;
    std::vector<double> breaks{from, to};
    for (const Condition& c : cs)
        for (const Polyline* p : {c.a, c.b})
            if (p)
                for (double t : p->t)
                    if (t > from && t < to) breaks.push_back(t);
    std::sort(breaks.begin(), breaks.end());
    for (size_t i = 0; i + 1 < breaks.size(); ++i) {
        const double t0 = breaks[i], t1 = breaks[i + 1];
        Interval all{t0, t1};
        bool ok = true;
        for (const Condition& c : cs) {
            auto in = linear_inside(t0, c.at(t0), t1, c.at(t1), c.lo, c.hi);
            if (!in) { ok = false; break; }
            all.lo = std::max(all.lo, in->lo);
            all.hi = std::min(all.hi, in->hi);
            if (all.lo > all.hi + kEps) { ok = false; break; }
        }
        if (ok) return std::max(all.lo, t0);
    }
    return std::nullopt;
}

std::string extent(const Condition& c, double from, double to) {
    double lo = c.at(from), hi = lo;
    for (const Polyline* p : {c.a, c.b})
        if (p)
            for (double t : p->t)
                if (t > from && t < to) { lo = std::min(lo, c.at(t)); hi = std::max(hi, c.at(t)); }
    lo = std::min(lo, c.at(to));
    hi = std::max(hi, c.at(to));
    return fmt::format("{} is {:.3g} to {:.3g} there, not in [{:.3g}, {:.3g}]", c.what, lo, hi, c.lo, c.hi);
}

class Curves {
public:
    Curves(const Model& model, const RequirementsState& state) : model_(model), state_(state) {}
    // nullptr if the rig has no such channel; a channel without keys holds its neutral value.
    const Polyline* channel(const std::string& name) {
        auto it = cache_.find(name);
        if (it == cache_.end()) it = cache_.emplace(name, read(name)).first;
        return it->second ? &*it->second : nullptr;
    }

private:
    std::optional<Polyline> read(const std::string& name) const {
        ChannelId c;
        std::string why;
        if (!state_.rig.resolve(model_, name, c, why)) return std::nullopt;
        Polyline p;
        for (CpId id : model_.channel(c).cps) {
            p.t.push_back(model_.cp_time(id));
            p.v.push_back(model_.cp_value(id));
        }
        if (p.t.empty()) {
            p.t.push_back(0);
            p.v.push_back(model_.channel(c).neutral);
        }
        return p;
    }
    const Model& model_;
    const RequirementsState& state_;
    std::map<std::string, std::optional<Polyline>> cache_;
};

// The conditions of a shape, or the reason it cannot be checked (a channel the rig lacks).
std::vector<Condition> conditions_of(Curves& curves, const ShapeMapping& m, const Timing& timing, std::string& missing) {
    std::vector<Condition> cs;
    const Polyline* jaw = nullptr;
    const Polyline* lips = nullptr;
    for (const ChannelRange& r : m.ranges) {
        const Polyline* p = curves.channel(r.channel);
        if (!p) { missing = fmt::format("the rig has no channel {}", r.channel); return {}; }
        cs.push_back({p, nullptr, r.lo, r.hi, r.channel});
        if (r.channel == "jawOpen") jaw = p;
        if (r.channel == "mouthClose") lips = p;
    }
    if (m.closed && jaw && lips) cs.push_back({jaw, lips, 0, timing.closed_tolerance, "jawOpen - mouthClose"});
    return cs;
}

// The timed channel (and a sealed mouth) at one moment inside the window, no sooner than
// `not_before`; every other mapped channel somewhere in the window widened by the tolerance.
CueCheck check_one(Curves& curves, const PlannedCue& p, const Timing& timing, double tolerance, double not_before,
                   bool rest) {
    CueCheck out;
    out.cue = p.cue;
    out.rest = rest;
    std::string missing;
    const std::vector<Condition> cs = conditions_of(curves, *p.mapping, timing, missing);
    if (!missing.empty()) {
        out.reason = missing;
        return out;
    }
    std::vector<Condition> joint{cs.front()}, others;
    for (size_t i = 1; i < cs.size(); ++i) (cs[i].b ? joint : others).push_back(cs[i]);
    for (const Condition& c : others)
        if (!earliest_meeting({c}, p.window_lo - tolerance, p.window_hi + tolerance, -INFINITY)) {
            out.reason = extent(c, p.window_lo - tolerance, p.window_hi + tolerance);
            return out;
        }
    if (auto t = earliest_meeting(joint, p.window_lo, p.window_hi, not_before)) {
        out.met = true;
        out.at = *t;
        return out;
    }
    if (earliest_meeting(joint, p.window_lo, p.window_hi, -INFINITY)) {
        out.reason = fmt::format("reached only within the minimum hold ({:.0f} ms) of the previous mouth shape",
                                 timing.min_hold * 1000);
        return out;
    }
    for (const Condition& c : joint)
        if (!earliest_meeting({c}, p.window_lo, p.window_hi, -INFINITY)) {
            out.reason = extent(c, p.window_lo, p.window_hi);
            return out;
        }
    out.reason = fmt::format("{} and {} each reach their ranges, but not at the same moment", joint[0].what,
                             joint.back().what);
    return out;
}

}  // namespace

TrackCheck check_track(const Model& model, const RequirementsState& state, const Track& track, const Mapping& mapping,
                       double start_frame) {
    TrackCheck out;
    out.plan = plan_cues(track, mapping, model.options().fps, start_frame, model.grid(VarKind::Time).step);
    Curves curves(model, state);
    const double tolerance = mapping.timing.tolerance * model.options().fps;
    double previous = -INFINITY;
    for (const PlannedCue& p : out.plan.kept) {
        CueCheck c = check_one(curves, p, mapping.timing, tolerance, previous + out.plan.hold_frames, false);
        if (c.met) previous = c.at;
        out.cues.push_back(std::move(c));
    }
    for (const PlannedCue& p : out.plan.rests) {
        const Cue& cue = track.cues[p.cue];
        if (cue.end - cue.start < kMinPause) continue;
        out.cues.push_back(check_one(curves, p, mapping.timing, tolerance, -INFINITY, true));
    }
    for (const CueCheck& c : out.cues) out.missed += c.met ? 0 : 1;
    return out;
}

}  // namespace mien::lipsync
