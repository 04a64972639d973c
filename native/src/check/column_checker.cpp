#include "check/column_checker.hpp"

#include <fmt/format.h>

#include <algorithm>

namespace mien {

namespace {

// One CP of a tuple: its channel and row.
struct TupleCp {
    ChannelId channel = 0;
    size_t row = 0;
};

// A requirement's pattern ready to be evaluated on tuples.
struct Pattern {
    const ConstraintPattern* pattern = nullptr;
    Constraint constraint;  // kind, arity, interval, expression: what evaluation reads
    std::string measure;
    bool rate = false;  // over times and values: not evaluated across a gap
};

class RequirementCheck {
public:
    RequirementCheck(const Model& model, const TakeColumns& take, const CheckOptions& options, RequirementId id,
                     CheckReport& report)
        : model_(model), take_(take), options_(options), id_(id), report_(report) {
        for (const ConstraintPattern& p : model.requirement(id).tmpl.patterns) {
            Pattern q;
            q.pattern = &p;
            q.constraint.kind = p.kind;
            q.constraint.arity = p.arity;
            q.constraint.allowed = p.allowed;
            q.constraint.expr = p.expr;
            q.constraint.requirement = id;
            VarKind kinds[4] = {VarKind::Value, VarKind::Value, VarKind::Value, VarKind::Value};
            bool has_time = false, has_value = false;
            for (int i = 0; i < p.arity; ++i) {
                kinds[i] = p.slots[static_cast<size_t>(i)].kind;
                (kinds[i] == VarKind::Time ? has_time : has_value) = true;
            }
            q.measure = measure_of(p.kind, kinds);
            q.rate = has_time && has_value;
            patterns_.push_back(std::move(q));
        }
    }

    size_t patterns() const { return patterns_.size(); }

    // Every constraint of the requirement on one tuple, in pattern order (the engine's
    // constraint ids follow tuples, then patterns).
    void tuple(const TupleCp* cps) {
        for (const Pattern& p : patterns_) {
            double x[4] = {0, 0, 0, 0};
            double first = kInf, last = -kInf;
            for (int i = 0; i < p.constraint.arity; ++i) {
                const Slot& slot = p.pattern->slots[static_cast<size_t>(i)];
                const TupleCp& cp = cps[slot.cp];
                const double time = take_.frames[cp.row];
                x[i] = slot.kind == VarKind::Time ? time : static_cast<double>(take_.values[static_cast<size_t>(cp.channel)][cp.row]);
                first = std::min(first, time);
                last = std::max(last, time);
            }
            if (p.rate && spans_gap(options_.gaps, first, last)) {
                ++report_.across_gaps;
                continue;
            }
            ++report_.checked;
            if (p.constraint.satisfied(x, kCheckTolerance)) continue;
            record(p, cps, x);
        }
    }

private:
    CpId cp_id(const TupleCp& cp) const {
        return static_cast<CpId>(static_cast<size_t>(cp.channel) * take_.row_count() + cp.row);
    }

    void record(const Pattern& p, const TupleCp* cps, const double* x) {
        Violation v;
        v.kind = ViolationKind::Constraint;
        fill_requirement(model_, id_, v);
        v.constraint = to_string(p.constraint.kind);
        v.measure = p.measure;
        v.measured = p.constraint.function_value(x);
        v.allowed = p.constraint.allowed;
        for (int i = 0; i < p.constraint.arity; ++i) {
            const TupleCp& cp = cps[p.pattern->slots[static_cast<size_t>(i)].cp];
            const CpId id = cp_id(cp);
            if (std::find(v.cps.begin(), v.cps.end(), id) != v.cps.end()) continue;
            v.cps.push_back(id);
            const std::string& name = model_.channel(cp.channel).name;
            if (std::find(v.channels.begin(), v.channels.end(), name) == v.channels.end()) v.channels.push_back(name);
            const double t = take_.frames[cp.row];
            if (std::find(v.frames.begin(), v.frames.end(), t) == v.frames.end()) v.frames.push_back(t);
        }
        std::sort(v.frames.begin(), v.frames.end());
        report_.violations.push_back(std::move(v));
    }

    const Model& model_;
    const TakeColumns& take_;
    const CheckOptions& options_;
    RequirementId id_;
    CheckReport& report_;
    std::vector<Pattern> patterns_;
};

// The channels a per-channel template covers, in the order the engine expands them.
std::vector<ChannelId> covered_channels(const Model& model, const Template& t) {
    std::vector<ChannelId> out;
    if (t.channels.empty()) {
        for (ChannelId c = 0; c < model.channel_count(); ++c) out.push_back(c);
        return out;
    }
    for (ChannelId c : t.channels)
        if (std::find(out.begin(), out.end(), c) == out.end()) out.push_back(c);
    return out;
}

// The constraints one template makes on the take, evaluated; returns how many it makes.
size_t check_template(const Model& model, const TakeColumns& take, const std::vector<ColumnKey>& named,
                      const CheckOptions& options, RequirementId id, CheckReport& report) {
    const Template& t = model.requirement(id).tmpl;
    RequirementCheck check(model, take, options, id, report);
    // The rows in the template's time range (Interval::contains, on sorted times).
    const auto lo = std::lower_bound(take.frames.begin(), take.frames.end(), t.time_range.lo);
    const auto hi = std::upper_bound(take.frames.begin(), take.frames.end(), t.time_range.hi);
    const size_t first = static_cast<size_t>(lo - take.frames.begin());
    const size_t last = std::max(first, static_cast<size_t>(hi - take.frames.begin()));
    size_t tuples = 0;
    TupleCp cps[2];
    switch (t.tuples) {
        case TupleKind::EachCp:
            for (ChannelId c : covered_channels(model, t))
                for (size_t row = first; row < last; ++row, ++tuples) {
                    cps[0] = {c, row};
                    check.tuple(cps);
                }
            break;
        case TupleKind::Consecutive:
            for (ChannelId c : covered_channels(model, t))
                for (size_t row = first; row + 1 < last; ++row, ++tuples) {
                    cps[0] = {c, row};
                    cps[1] = {c, row + 1};
                    check.tuple(cps);
                }
            break;
        case TupleKind::Paired:
            // Every channel of a take has a key at every row: the pairs by index share a time.
            for (size_t row = first; row < last; ++row, ++tuples) {
                cps[0] = {t.channels[0], row};
                cps[1] = {t.channels[1], row};
                check.tuple(cps);
            }
            break;
        case TupleKind::Fixed: {
            // The model's CPs are the named keys, in CP id order (column_check_unsupported).
            std::vector<TupleCp> chosen;
            for (const CpId cp : t.cps) {
                const ColumnKey& key = named[static_cast<size_t>(cp)];
                chosen.push_back({key.channel, key.row});
            }
            check.tuple(chosen.data());
            ++tuples;
            break;
        }
    }
    return tuples * check.patterns();
}

// Keys outside the slider range, except those a value-range requirement already reports (as
// check_model's slider check).
void check_slider(const Model& model, const TakeColumns& take, CheckReport& report) {
    std::vector<CpId> reported;
    for (const Violation& v : report.violations)
        if (v.kind == ViolationKind::Constraint && v.measure == "value" && v.cps.size() == 1) reported.push_back(v.cps[0]);
    std::sort(reported.begin(), reported.end());
    const size_t rows = take.row_count();
    for (ChannelId c = 0; c < model.channel_count(); ++c) {
        const Channel& ch = model.channel(c);
        const std::vector<float>& values = take.values[static_cast<size_t>(c)];
        report.keys += rows;
        for (size_t row = 0; row < rows; ++row) {
            const double value = values[row];
            if (value >= ch.value_min && value <= ch.value_max) continue;
            const auto cp = static_cast<CpId>(static_cast<size_t>(c) * rows + row);
            if (std::binary_search(reported.begin(), reported.end(), cp)) continue;
            Violation v;
            v.kind = ViolationKind::SliderRange;
            fill_slider(ch, v);
            v.channels = {ch.name};
            v.frames = {take.frames[row]};
            v.cps = {cp};
            v.measured = value;
            report.violations.push_back(std::move(v));
        }
    }
}

}  // namespace

std::string column_check_unsupported(const Model& model, const TakeColumns& take, const std::vector<ColumnKey>& named) {
    if (static_cast<size_t>(model.channel_count()) != take.channels.size()) return "the model's channels are not the take's";
    for (ChannelId c = 0; c < model.channel_count(); ++c)
        if (model.channel(c).name != take.channels[static_cast<size_t>(c)]) return "the model's channels are not the take's";
    if (static_cast<size_t>(model.cp_id_limit()) != named.size()) return "the model holds keys other than the named ones";
    for (size_t i = 0; i < named.size(); ++i) {
        const auto id = static_cast<CpId>(i);
        if (!model.valid_cp(id) || model.cp(id).channel != named[i].channel || named[i].row >= take.row_count() ||
            model.cp_time(id) != take.frames[named[i].row])
            return "the model holds keys other than the named ones";
    }
    // Keys the engine would refuse (mien_channel_set_cps): outside the time domain, or two on
    // one point of its time grid.
    const Grid& grid = model.grid(VarKind::Time);
    for (size_t row = 0; row < take.row_count(); ++row) {
        const double t = take.frames[row];
        if (t < model.options().time_min || t > model.options().time_max) return "a key lies outside the time domain";
        if (row > 0 && grid.nearest_index(t) <= grid.nearest_index(take.frames[row - 1])) return "two keys share a grid time";
    }
    for (const RequirementId id : model.live_requirements()) {
        const Requirement& r = model.requirement(id);
        if (!r.posed) continue;
        if (r.tmpl.tuples == TupleKind::Fixed && r.info.scope != Scope::Local)
            return fmt::format("requirement '{}' names chosen keys (scope {})", r.info.name, to_string(r.info.scope));
        if (r.tmpl.tuples == TupleKind::Paired && r.tmpl.align && model.auto_align())
            return fmt::format("requirement '{}' would insert keys to align its channels", r.info.name);
    }
    return "";
}

ColumnCheck check_columns(const Model& model, const TakeColumns& take, const std::vector<ColumnKey>& named,
                          const CheckOptions& options) {
    ColumnCheck out;
    out.constraints.assign(model.requirement_slots(), 0);
    for (const RequirementId id : model.live_requirements()) {
        if (!model.requirement(id).posed) continue;
        out.constraints[static_cast<size_t>(id)] = check_template(model, take, named, options, id, out.report);
    }
    if (options.slider_range) check_slider(model, take, out.report);
    check_gaps(options, out.report);
    sort_violations(out.report.violations);
    return out;
}

}  // namespace mien
