#include "check/checker.hpp"

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>

namespace mien {

const char* to_string(ViolationKind kind) {
    switch (kind) {
        case ViolationKind::Constraint: return "constraint";
        case ViolationKind::SliderRange: return "slider_range";
        case ViolationKind::BetweenKeys: return "between_keys";
        case ViolationKind::Gap: return "gap";
    }
    return "constraint";
}

std::string measure_of(ConstraintKind kind, const VarKind* slots) {
    auto both = [&](int a, int b, VarKind k) { return slots[a] == k && slots[b] == k; };
    switch (kind) {
        case ConstraintKind::Range: return slots[0] == VarKind::Value ? "value" : "time";
        case ConstraintKind::Difference:
            if (both(0, 1, VarKind::Value)) return "value difference";
            if (both(0, 1, VarKind::Time)) return "time difference";
            return "difference";
        case ConstraintKind::Ratio: return both(0, 1, VarKind::Value) ? "value ratio" : "ratio";
        case ConstraintKind::Quotient:
            if (both(2, 3, VarKind::Time) && both(0, 1, VarKind::Value)) return "speed";
            if (both(2, 3, VarKind::Time) && both(0, 1, VarKind::Time)) return "duration ratio";
            return "quotient";
        case ConstraintKind::General: return "expression";
    }
    return "value";
}

std::string measure_of(const Model& model, const Constraint& c) {
    VarKind slots[4] = {VarKind::Value, VarKind::Value, VarKind::Value, VarKind::Value};
    for (int i = 0; i < c.arity; ++i) slots[i] = model.var(c.vars[static_cast<size_t>(i)]).kind;
    return measure_of(c.kind, slots);
}

namespace {

// Relative to max(1, |bound|). Checked data comes from Blender and Live Link Face, which store
// times and values as 32-bit floats (about 7 significant digits): a difference of two such
// numbers is off by up to ~1e-7, so a tighter tolerance reports the storage, not the animation.
constexpr double kTolerance = kCheckTolerance;

bool outside(Interval allowed, double v, double* excess) {
    double lo_tol = kTolerance * std::max(1.0, std::isfinite(allowed.lo) ? std::fabs(allowed.lo) : 1.0);
    double hi_tol = kTolerance * std::max(1.0, std::isfinite(allowed.hi) ? std::fabs(allowed.hi) : 1.0);
    if (std::isnan(v)) {
        *excess = kInf;
        return true;
    }
    if (v < allowed.lo - lo_tol) {
        *excess = allowed.lo - v;
        return true;
    }
    if (v > allowed.hi + hi_tol) {
        *excess = v - allowed.hi;
        return true;
    }
    return false;
}

// A constraint over values and times of CPs on both sides of a gap measures a rate across it.
bool rate_across_gap(const Model& model, const Constraint& c, const std::vector<TakeGap>& gaps) {
    if (gaps.empty()) return false;
    bool has_time = false, has_value = false;
    double first = kInf, last = -kInf;
    for (int i = 0; i < c.arity; ++i) {
        const Variable& var = model.var(c.vars[i]);
        (var.kind == VarKind::Time ? has_time : has_value) = true;
        const double t = model.cp_time(var.cp);
        first = std::min(first, t);
        last = std::max(last, t);
    }
    return has_time && has_value && spans_gap(gaps, first, last);
}

void check_constraints(const Model& model, const CheckOptions& options, CheckReport& report) {
    for (size_t r = 0; r < model.requirement_slots(); ++r) {
        auto id = static_cast<RequirementId>(r);
        if (!model.requirement_alive(id)) continue;
        const Requirement& req = model.requirement(id);
        if (!req.posed) continue;
        for (ConstraintId cid : model.constraints_of_requirement(id)) {
            const Constraint& c = model.constraint(cid);
            if (!c.alive) continue;
            double x[4] = {0, 0, 0, 0};
            for (int i = 0; i < c.arity; ++i) x[i] = model.var(c.vars[i]).exact;
            if (rate_across_gap(model, c, options.gaps)) {
                ++report.across_gaps;
                continue;
            }
            ++report.checked;
            if (c.satisfied(x, kTolerance)) continue;
            Violation v;
            v.kind = ViolationKind::Constraint;
            fill_requirement(model, id, v);
            v.constraint = to_string(c.kind);
            v.measure = measure_of(model, c);
            v.measured = c.function_value(x);
            v.allowed = c.allowed;
            for (int i = 0; i < c.arity; ++i) {
                CpId cp = model.var(c.vars[i]).cp;
                if (std::find(v.cps.begin(), v.cps.end(), cp) != v.cps.end()) continue;
                v.cps.push_back(cp);
                const std::string& name = model.channel(model.cp(cp).channel).name;
                if (std::find(v.channels.begin(), v.channels.end(), name) == v.channels.end())
                    v.channels.push_back(name);
                double t = model.cp_time(cp);
                if (std::find(v.frames.begin(), v.frames.end(), t) == v.frames.end()) v.frames.push_back(t);
            }
            std::sort(v.frames.begin(), v.frames.end());
            report.violations.push_back(std::move(v));
        }
    }
}

// Keys outside the slider range, except those a value-range requirement already reports.
void check_slider(const Model& model, CheckReport& report) {
    std::vector<CpId> reported;
    for (const Violation& v : report.violations)
        if (v.kind == ViolationKind::Constraint && v.measure == "value" && v.cps.size() == 1) reported.push_back(v.cps[0]);
    std::sort(reported.begin(), reported.end());
    for (ChannelId c = 0; c < model.channel_count(); ++c) {
        const Channel& ch = model.channel(c);
        for (CpId cp : ch.cps) {
            ++report.keys;
            double value = model.cp_value(cp);
            if (value >= ch.value_min && value <= ch.value_max) continue;
            if (std::binary_search(reported.begin(), reported.end(), cp)) continue;
            Violation v;
            v.kind = ViolationKind::SliderRange;
            fill_slider(ch, v);
            v.channels = {ch.name};
            v.frames = {model.cp_time(cp)};
            v.cps = {cp};
            v.measured = value;
            report.violations.push_back(std::move(v));
        }
    }
}

// A value range that holds along a whole channel: the slider, or a Range pattern on the value
// of every CP (EachCp templates of general or channel scope) restricted to a time range.
struct CurveRange {
    RequirementId requirement = -1;  // -1: the slider range
    Interval allowed;
    Interval time_range = Interval::all();
};

std::vector<CurveRange> curve_ranges(const Model& model, ChannelId c) {
    std::vector<CurveRange> out;
    const Channel& ch = model.channel(c);
    out.push_back({-1, {ch.value_min, ch.value_max}, Interval::all()});
    for (size_t r = 0; r < model.requirement_slots(); ++r) {
        auto id = static_cast<RequirementId>(r);
        if (!model.requirement_alive(id)) continue;
        const Requirement& req = model.requirement(id);
        if (!req.posed || req.tmpl.tuples != TupleKind::EachCp) continue;
        const auto& chans = req.tmpl.channels;
        if (!chans.empty() && std::find(chans.begin(), chans.end(), c) == chans.end()) continue;
        for (const ConstraintPattern& p : req.tmpl.patterns) {
            if (p.kind != ConstraintKind::Range || p.arity != 1 || p.slots[0].kind != VarKind::Value) continue;
            out.push_back({id, p.allowed, req.tmpl.time_range});
        }
    }
    return out;
}

void check_samples(const Model& model, const CheckState& state, CheckReport& report) {
    for (const auto& entry : state.samples) {
        // Named references, not a structured binding: the lambdas below capture them.
        const ChannelId c = entry.first;
        const CheckSamples& samples = entry.second;
        if (!model.valid_channel(c)) continue;
        const Channel& ch = model.channel(c);
        std::vector<double> key_times;
        key_times.reserve(ch.cps.size());
        for (CpId cp : ch.cps) key_times.push_back(model.cp_time(cp));
        report.samples += samples.times.size();
        for (const CurveRange& range : curve_ranges(model, c)) {
            // How far the keys bounding a gap are outside this range (0 inside, or outside the
            // range's time range).
            auto key_excess = [&](size_t k) {
                double e = 0;
                if (!range.time_range.contains(key_times[k])) return 0.0;
                return outside(range.allowed, model.cp_value(ch.cps[k]), &e) ? e : 0.0;
            };
            auto keys_excess = [&](size_t g) {
                double e = 0;
                if (g > 0) e = std::max(e, key_excess(g - 1));
                if (g < key_times.size()) e = std::max(e, key_excess(g));
                return e;
            };
            // Sweep the samples gap by gap; one record per gap: its peak.
            size_t gap = 0;  // number of keys at or before the sample
            size_t best = SIZE_MAX;
            double best_excess = -1;
            size_t best_gap = 0;
            auto flush = [&]() {
                if (best == SIZE_MAX) return;
                Violation v;
                v.kind = ViolationKind::BetweenKeys;
                if (range.requirement >= 0) {
                    fill_requirement(model, range.requirement, v);
                    v.constraint = to_string(ConstraintKind::Range);
                    v.measure = "value";
                    v.allowed = range.allowed;
                } else {
                    fill_slider(ch, v);
                }
                v.channels = {ch.name};
                v.frames = {samples.times[best]};
                v.measured = samples.values[best];
                double left = best_gap > 0 ? key_times[best_gap - 1] : -kInf;
                double right = best_gap < key_times.size() ? key_times[best_gap] : kInf;
                if (best_gap > 0) v.cps.push_back(ch.cps[best_gap - 1]);
                if (best_gap < key_times.size()) v.cps.push_back(ch.cps[best_gap]);
                v.between = {left, right};
                report.violations.push_back(std::move(v));
                best = SIZE_MAX;
                best_excess = -1;
            };
            for (size_t i = 0; i < samples.times.size(); ++i) {
                double t = samples.times[i];
                size_t g = gap;
                while (g < key_times.size() && key_times[g] <= t) ++g;
                if (g != gap) {
                    flush();
                    gap = g;
                }
                // A sample on a key is that key's value: the key checks cover it.
                if (gap > 0 && std::fabs(key_times[gap - 1] - t) <= 1e-9) continue;
                if (!range.time_range.contains(t)) continue;
                double excess = 0;
                if (!outside(range.allowed, samples.values[i], &excess)) continue;
                // Only what goes beyond the keys around it: a curve that leaves the range no
                // further than one of its keys already does is reported at that key.
                if (excess <= keys_excess(gap) + kTolerance) continue;
                if (excess > best_excess) {
                    best_excess = excess;
                    best = i;
                    best_gap = gap;
                }
            }
            flush();
        }
    }
}

nlohmann::ordered_json number_or_null(double x) {
    if (!std::isfinite(x)) return nullptr;
    return x;
}

}  // namespace

void fill_requirement(const Model& model, RequirementId id, Violation& v) {
    const RequirementInfo& info = model.requirement(id).info;
    v.requirement = id;
    v.name = info.name;
    v.source = to_string(info.source);
    v.set = info.set;
    v.scope = to_string(info.scope);
    v.origin = info.origin;
    v.line = info.line;
}

bool spans_gap(const std::vector<TakeGap>& gaps, double first, double last) {
    if (gaps.empty()) return false;
    // Gaps are in time order: the first one ending after `first` is the only candidate.
    auto it = std::lower_bound(gaps.begin(), gaps.end(), first, [](const TakeGap& g, double t) { return g.to <= t; });
    return it != gaps.end() && it->from >= first && it->to <= last;
}

void fill_slider(const Channel& ch, Violation& v) {
    v.requirement = -1;
    v.name = kSliderRangeName;
    v.source = to_string(Source::Physical);
    v.set = "";
    v.scope = to_string(Scope::Channel);
    v.constraint = "slider";
    v.measure = "value";
    v.origin = "";
    v.line = 0;
    v.allowed = {ch.value_min, ch.value_max};
}

void check_gaps(const CheckOptions& options, CheckReport& report) {
    for (const TakeGap& g : options.gaps) {
        Violation v;
        v.kind = ViolationKind::Gap;
        v.name = options.gap_name;
        v.source = to_string(Source::Physical);
        v.scope = to_string(Scope::General);
        v.constraint = "max_gap";
        v.measure = "time difference";
        v.origin = options.gap_origin;
        v.line = options.gap_line;
        v.frames = {g.from, g.to};
        v.measured = g.to - g.from;
        v.allowed = {0, options.max_gap};
        report.violations.push_back(std::move(v));
    }
}

void sort_violations(std::vector<Violation>& violations) {
    std::stable_sort(violations.begin(), violations.end(), [](const Violation& a, const Violation& b) {
        double fa = a.frames.empty() ? -kInf : a.frames.front();
        double fb = b.frames.empty() ? -kInf : b.frames.front();
        if (fa != fb) return fa < fb;
        if (a.name != b.name) return a.name < b.name;
        if (a.channels != b.channels) return a.channels < b.channels;
        if (a.frames != b.frames) return a.frames < b.frames;
        if (a.kind != b.kind) return a.kind < b.kind;
        if (a.constraint != b.constraint) return a.constraint < b.constraint;
        return false;
    });
}

CheckReport check_model(const Model& model, const CheckState* state, const CheckOptions& options) {
    CheckReport report;
    check_constraints(model, options, report);
    if (options.slider_range) check_slider(model, report);
    if (state) check_samples(model, *state, report);
    check_gaps(options, report);
    // By frame, then requirement, then channel; the remaining keys only make the order
    // independent of constraint ids (which depend on the editing history).
    sort_violations(report.violations);
    return report;
}

// The unit of a measure: times in frames, speeds per frame, values in the shape key's own units.
const char* unit_of(const std::string& measure) {
    if (measure == "time" || measure == "time difference") return "frames";
    if (measure == "speed") return "per frame";
    return "";
}

std::string report_json(const CheckReport& report, double fps) {
    using json = nlohmann::ordered_json;
    json violations = json::array();
    for (const Violation& v : report.violations) {
        json rec;
        rec["kind"] = to_string(v.kind);
        rec["requirement"] = v.name;
        rec["source"] = v.source;
        rec["set"] = v.set;
        rec["scope"] = v.scope;
        rec["constraint"] = v.constraint;
        rec["measure"] = v.measure;
        rec["channels"] = v.channels;
        rec["frames"] = v.frames;
        rec["cps"] = v.cps;
        rec["measured"] = number_or_null(v.measured);
        rec["allowed"] = json::array({number_or_null(v.allowed.lo), number_or_null(v.allowed.hi)});
        rec["unit"] = unit_of(v.measure);
        if (fps > 0 && v.measure == "speed") {
            rec["measured_per_second"] = number_or_null(v.measured * fps);
            rec["allowed_per_second"] = json::array({number_or_null(v.allowed.lo * fps), number_or_null(v.allowed.hi * fps)});
        } else if (fps > 0 && unit_of(v.measure) == std::string("frames")) {
            rec["measured_seconds"] = number_or_null(v.measured / fps);
            rec["allowed_seconds"] = json::array({number_or_null(v.allowed.lo / fps), number_or_null(v.allowed.hi / fps)});
        }
        if (v.kind == ViolationKind::BetweenKeys)
            rec["between"] = json::array({number_or_null(v.between.lo), number_or_null(v.between.hi)});
        rec["origin"] = v.origin;
        rec["line"] = v.line;
        violations.push_back(std::move(rec));
    }
    json out;
    out["violations"] = std::move(violations);
    out["checked"] = report.checked;
    out["keys"] = report.keys;
    out["samples"] = report.samples;
    out["across_gaps"] = report.across_gaps;
    return out.dump();
}

}  // namespace mien
