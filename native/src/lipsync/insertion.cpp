#include "lipsync/insertion.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <set>
#include <sstream>

#include <fmt/format.h>
#include <toml++/toml.h>

#include "core/error.hpp"
#include "core/solve_model.hpp"
#include "requirements/constraint_text.hpp"
#include "requirements/loader.hpp"

namespace mien::lipsync {

namespace {

// How far from its target a peak may be moved to avoid a key already there (grid steps).
constexpr int kMaxShift = 3;

uint64_t seed_of(uint64_t seed, size_t k) {
    // splitmix64 of (seed, index): each cue's variant is independent of the others.
    uint64_t z = seed + 0x9E3779B97F4A7C15ull * (static_cast<uint64_t>(k) + 1);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

const ExpressionDef& expression_of(const RequirementsState& state, const ShapeMapping& m) {
    auto it = state.expressions.find(m.expression);
    if (it == state.expressions.end())
        fail(MIEN_ERROR_NOT_FOUND, fmt::format("{}: shape '{}' is shown by expression '{}', which is not in the "
                                               "expression library (load expressions/ first)",
                                               m.origin, m.shape, m.expression));
    return it->second;
}

// The expression's channel index animating a mapped channel.
int channel_index(const ExpressionDef& def, const ShapeMapping& m, const std::string& channel) {
    for (size_t i = 0; i < def.channels.size(); ++i)
        if (def.channels[i].channel == channel) return static_cast<int>(i);
    fail(MIEN_ERROR_INVALID_ARGUMENT, fmt::format("{}: shape '{}' has a range of {}, which expression '{}' does not "
                                                  "animate",
                                                  m.origin, m.shape, channel, def.name));
}

// The CP of an expression channel farthest from neutral (its peak), flattened index.
int peak_cp(const ExpressionDef& def, int channel, const std::vector<double>& values, double neutral) {
    int best = -1;
    for (int i = 0; i < def.cp_count(); ++i)
        if (def.channel_of(i) == channel && (best < 0 || std::fabs(values[i] - neutral) > std::fabs(values[best] - neutral)))
            best = i;
    return best;
}

struct Placed {
    int64_t action = 0;
    std::vector<CpId> cps;
    std::vector<CpId> range_cps;  // per mapped range
    CpId first = -1, last = -1;   // earliest and latest key of the action
};

bool collides(const Model& model, const std::vector<ChannelId>& channels, const ExpressionDef& def,
              const ActionSolution& sol, double start) {
    const Grid& tg = model.grid(VarKind::Time);
    for (int i = 0; i < def.cp_count(); ++i) {
        const double t = tg.value(tg.nearest_index(start + sol.times[i]));
        for (CpId id : model.channel(channels[def.channel_of(i)]).cps)
            if (std::fabs(model.cp_time(id) - t) < tg.step * 0.5) return true;
    }
    return false;
}

// The neighbours of a viseme: the previous one's peak (this onset comes after it) and last key
// (which may overlap this onset by at most the coarticulation limit), and the next target.
struct Neighbour {
    double peak = -INFINITY, release = -INFINITY, next_target = INFINITY;
};

// Limits on the expression's own solution so that, its peak placed at the target, it starts
// after the previous peak and within the overlap (`rise`: how long before the peak its keys may
// begin), and it ends soon enough for the next viseme to do the same (`fall`).
std::vector<PlacedConstraint> placement_limits(const ExpressionDef& def, int peak, double rise, double fall) {
    std::vector<PlacedConstraint> out;
    auto add = [&](const std::string& text) {
        TextError err;
        auto c = parse_constraint(text, err);
        if (!c) fail(MIEN_ERROR_INTERNAL, "lip-sync placement constraint: " + err.message);
        out.push_back({std::move(*c), 0, 0});
    };
    for (int i = 0; i < def.cp_count(); ++i) {
        if (i == peak) continue;
        if (std::isfinite(rise)) add(fmt::format("{}.t - {}.t <= {:.6f}", def.cp_name(peak), def.cp_name(i), rise));
        if (std::isfinite(fall)) add(fmt::format("{}.t - {}.t <= {:.6f}", def.cp_name(i), def.cp_name(peak), fall));
    }
    return out;
}

// Insert the keys of an action and bind the expression's requirements to them; the final solve
// settles everything, so nothing is repaired here.
int64_t insert_keys(Model& model, RequirementsState& state, const ExpressionDef& def,
                    const std::vector<ChannelId>& channels, const ActionSolution& sol, double start, Choice choice,
                    uint64_t seed, double intensity) {
    const Grid& tg = model.grid(VarKind::Time);
    const Grid& vg = model.grid(VarKind::Value);
    ExpressionAction a;
    a.id = state.next_action;
    a.expression = def.name;
    a.start = tg.value(tg.nearest_index(start));
    a.choice = static_cast<int32_t>(choice);
    a.seed = seed;
    a.intensity = intensity;
    for (int i = 0; i < def.cp_count(); ++i) {
        const ChannelId c = channels[def.channel_of(i)];
        const Channel& ch = model.channel(c);
        const double v = vg.value(vg.nearest_index(ch.neutral + intensity * (sol.values[i] - ch.neutral)));
        a.cps.push_back(model.insert_cp(c, tg.value(tg.nearest_index(start + sol.times[i])), v));
    }
    const int64_t id = a.id;
    bind_action(model, state, std::move(a));
    return id;
}

constexpr int kMaxVariants = 24;

Placed place_viseme(Model& model, RequirementsState& state, const PlannedCue& p, const Neighbour& before,
                    double hold, double coarticulation, Choice choice, uint64_t seed) {
    const ShapeMapping& m = *p.mapping;
    const ExpressionDef& def = expression_of(state, m);
    const std::vector<ChannelId> channels = resolve_expression_channels(model, state, def);
    const int peak_channel = channel_index(def, m, m.ranges.front().channel);
    const double step = model.grid(VarKind::Time).step;
    // The peak is the default action's extreme on the timed channel (for the shipped visemes
    // every action's peak is the same CP).
    const ActionSolution probe = solve_expression(def, model.options(), Choice::Default, 0, m.intensity, {});
    const int peak = peak_cp(def, peak_channel, probe.values, model.channel(channels[peak_channel]).neutral);
    // Targets from the planned one outwards, within the window and the hold.
    std::vector<double> targets{p.target};
    for (int k = 1; k <= kMaxShift; ++k)
        for (double t : {p.target + k * step, p.target - k * step})
            if (t >= std::max(p.window_lo, before.peak + hold) && t <= std::min(p.window_hi, before.next_target - hold))
                targets.push_back(t);
    for (int variant = 0; variant < kMaxVariants; ++variant) {
        const Choice c = variant == 0 ? choice : Choice::Random;
        const uint64_t s = variant == 0 ? seed : seed_of(seed, static_cast<size_t>(variant) << 32);
        for (double target : targets) {
            const double rise = std::min(target - before.peak, target - before.release + coarticulation);
            // The next viseme may start from the hold before its target, up to the overlap.
            const double fall = before.next_target - hold - target + coarticulation;
            const std::vector<PlacedConstraint> limits = placement_limits(def, peak, rise, fall);
            std::vector<ExtraConstraints> extra;
            if (!limits.empty()) extra.push_back({&limits, &m.origin});
            ActionSolution sol;
            try {
                sol = solve_expression(def, model.options(), c, s, m.intensity, extra);
            } catch (const Error& e) {
                if (e.status() != MIEN_ERROR_CONFLICT && e.status() != MIEN_ERROR_PARSE) throw;
                continue;
            }
            const double start = target - sol.times[peak];
            if (collides(model, channels, def, sol, start)) continue;
            Placed out;
            out.action = insert_keys(model, state, def, channels, sol, start, c, s, m.intensity);
            const ExpressionAction* a = state.find_action(out.action);
            out.cps = a->cps;
            std::vector<double> values;
            for (CpId id : a->cps) values.push_back(model.cp_value(id));
            for (const ChannelRange& r : m.ranges) {
                const int ch = channel_index(def, m, r.channel);
                out.range_cps.push_back(a->cps[peak_cp(def, ch, values, model.channel(channels[ch]).neutral)]);
            }
            for (CpId id : a->cps) {
                if (out.first < 0 || model.cp_time(id) < model.cp_time(out.first)) out.first = id;
                if (out.last < 0 || model.cp_time(id) > model.cp_time(out.last)) out.last = id;
            }
            return out;
        }
    }
    fail(MIEN_ERROR_CONFLICT, fmt::format("{}: no action of {} fits the cue at frames {:g}-{:g} after the previous "
                                          "viseme without landing on a key already there",
                                          m.origin, def.name, p.start, p.end));
}

std::string cp_ref(const Model& model, CpId id) {
    return fmt::format("{}@{:g}", model.channel(model.cp(id).channel).name, model.cp_time(id));
}

std::string range_text(double lo, double hi) { return fmt::format("[{:.6g}, {:.6g}]", lo, hi); }

toml::table cue_requirement(const Model& model, const Track& track, const PlannedCue& p, const Placed& v,
                            const Timing& timing) {
    const double tolerance = timing.tolerance * model.options().fps;
    const Cue& cue = track.cues[p.cue];
    const ShapeMapping& m = *p.mapping;
    toml::table cps;
    toml::array constraints;
    for (size_t i = 0; i < m.ranges.size(); ++i) {
        const std::string name = fmt::format("R{}", i + 1);
        cps.insert(name, cp_ref(model, v.range_cps[i]));
        constraints.push_back(fmt::format("{}.v in {}", name, range_text(m.ranges[i].lo, m.ranges[i].hi)));
    }
    constraints.push_back(fmt::format("R1.t in {}", range_text(p.window_lo, p.window_hi)));
    // The other channels' extremes follow the peak within the expression's own limits: they
    // are held to the window widened once more by the tolerance (as the check reads them).
    for (size_t i = 1; i < m.ranges.size(); ++i)
        constraints.push_back(fmt::format("R{}.t in {}", i + 1, range_text(p.window_lo - tolerance, p.window_hi + tolerance)));
    if (m.closed) {
        std::string jaw, lips;
        for (size_t i = 0; i < m.ranges.size(); ++i) {
            if (m.ranges[i].channel == "jawOpen") jaw = fmt::format("R{}", i + 1);
            if (m.ranges[i].channel == "mouthClose") lips = fmt::format("R{}", i + 1);
        }
        constraints.push_back(fmt::format("{}.v - {}.v in {}", jaw, lips, range_text(0, timing.closed_tolerance)));
    }
    return toml::table{{"name", fmt::format("cue {} '{}' at {:.2f} s (line {})", p.cue + 1, cue.shape, cue.start, cue.line)},
                       {"description", fmt::format("{}:{}: the peak of {} inside the cue ({:.3f}-{:.3f} s) within {:.0f} ms",
                                                   track.origin, cue.line, m.expression, cue.start, cue.end,
                                                   timing.tolerance * 1000)},
                       {"scope", "local"},
                       {"cps", std::move(cps)},
                       {"constraints", std::move(constraints)}};
}

toml::table transition_requirement(const Model& model, const Track& track, const PlannedCue& p, const Placed& before,
                                   const Placed& v, double hold_frames, double coarticulation_frames) {
    const Cue& cue = track.cues[p.cue];
    toml::table cps{{"A", cp_ref(model, before.range_cps.front())},
                    {"B", cp_ref(model, v.range_cps.front())},
                    {"E", cp_ref(model, before.last)},
                    {"S", cp_ref(model, v.first)}};
    toml::array constraints{fmt::format("B.t - A.t >= {:g}", hold_frames), "S.t - A.t >= 0",
                            fmt::format("E.t - S.t <= {:.6g}", coarticulation_frames)};
    return toml::table{{"name", fmt::format("hold before cue {} '{}' (line {})", p.cue + 1, cue.shape, cue.line)},
                       {"description", "the minimum hold between mouth shapes, and how far neighbouring visemes overlap"},
                       {"scope", "local"},
                       {"cps", std::move(cps)},
                       {"constraints", std::move(constraints)}};
}

}  // namespace

std::string origin_of(const Track& track) { return "lipsync:" + track.origin; }
std::string set_of(const Track& track) {
    return "lipsync " + std::filesystem::path(track.origin).filename().string();
}

Insertion insert_lipsync(Model& model, RequirementsState& state, const Track& track, const Mapping& mapping,
                         double start_frame, Choice choice, uint64_t seed, Conflict& conflict) {
    if (!std::isfinite(start_frame)) fail(MIEN_ERROR_INVALID_ARGUMENT, "the start frame must be finite");
    Insertion ins;
    ins.origin = origin_of(track);
    ins.set = set_of(track);
    if (state.find_text(ins.origin)) remove_lipsync(model, state, ins.origin);
    const double fps = model.options().fps;
    ins.plan = plan_cues(track, mapping, fps, start_frame, model.grid(VarKind::Time).step);
    std::set<CpId> before;
    for (ChannelId c = 0; c < model.channel_count(); ++c)
        for (CpId id : model.channel(c).cps) before.insert(id);

    std::vector<Placed> placed;
    const double coarticulation = mapping.timing.coarticulation * fps;
    for (size_t k = 0; k < ins.plan.kept.size(); ++k) {
        Neighbour around;
        if (!placed.empty()) {
            around.peak = model.cp_time(placed.back().range_cps.front());
            around.release = model.cp_time(placed.back().last);
        }
        if (k + 1 < ins.plan.kept.size()) around.next_target = ins.plan.kept[k + 1].target;
        placed.push_back(place_viseme(model, state, ins.plan.kept[k], around, ins.plan.hold_frames, coarticulation,
                                      choice, seed_of(seed, k)));
        ins.visemes.push_back({k, placed.back().action, placed.back().range_cps.front()});
    }

    toml::array requirements;
    for (size_t k = 0; k < placed.size(); ++k) {
        requirements.push_back(cue_requirement(model, track, ins.plan.kept[k], placed[k], mapping.timing));
        if (k > 0)
            requirements.push_back(transition_requirement(model, track, ins.plan.kept[k], placed[k - 1], placed[k],
                                                          ins.plan.hold_frames, coarticulation));
    }
    toml::table doc{{"set", ins.set},
                    {"source", "storyboard"},
                    {"description", fmt::format("Mouth shapes of {} ({}), mapped by {}", track.origin, track.format,
                                                mapping.origin)}};
    if (!requirements.empty()) doc.insert("requirement", std::move(requirements));
    std::ostringstream text;
    text << toml::toml_formatter(doc);
    ins.requirements = text.str();
    load_requirements(model, state, ins.requirements, ins.origin);

    // The visemes solved with the rest of the face held where it is: every key that was there
    // before keeps its time and value, so what it met stays met.
    std::vector<VarId> kept;
    for (CpId id : before) {
        kept.push_back(model.cp(id).time_var);
        kept.push_back(model.cp(id).value_var);
    }
    std::sort(kept.begin(), kept.end());
    auto edit = solve_model(model, Choice::Best, seed, conflict, kept);
    edit->commit();
    for (InsertedViseme& v : ins.visemes) v.peak = placed[v.planned].range_cps.front();
    return ins;
}

void remove_lipsync(Model& model, RequirementsState& state, const std::string& origin) {
    const LoadedText* text = state.find_text(origin);
    if (!text) fail(MIEN_ERROR_NOT_FOUND, fmt::format("no lip-sync track '{}' is loaded", origin));
    std::set<CpId> bound;
    for (const auto& cps : text->local_cps) bound.insert(cps.begin(), cps.end());
    std::vector<int64_t> actions;
    for (const ExpressionAction& a : state.actions)
        if (std::any_of(a.cps.begin(), a.cps.end(), [&](CpId id) { return bound.count(id) > 0; })) actions.push_back(a.id);
    unload_requirements(model, state, origin);
    for (int64_t id : actions) {
        const std::vector<CpId> cps = state.find_action(id)->cps;
        remove_action(model, state, id);
        for (CpId cp : cps)
            if (model.valid_cp(cp)) model.remove_cp(cp);
    }
}

}  // namespace mien::lipsync
