#include "requirements/clipboard.hpp"

#include <algorithm>
#include <cmath>
#include <set>

#include <fmt/format.h>

#include "core/error.hpp"
#include "requirements/loader.hpp"
#include "requirements/rig_map.hpp"

namespace mien {

namespace {

std::string quoted_list(const std::vector<std::string>& names) {
    std::string out;
    for (const auto& n : names) out += (out.empty() ? "'" : ", '") + n + "'";
    return out.empty() ? "none" : out;
}

// A clip channel's name resolved in the model: the name itself through the rig map, then the
// ARKit name it spells (so an explicit rig map entry for that name applies to every spelling).
bool resolve_name(const Model& model, const RigMap& rig, const std::string& name, ChannelId& out, std::string& why) {
    if (rig.resolve(model, name, out, why)) return true;
    const std::string key = channel_key(name);
    for (const char* arkit : arkit_names()) {
        std::string ignored;
        if (arkit != name && channel_key(arkit) == key && rig.resolve(model, arkit, out, ignored)) return true;
    }
    return false;
}

std::vector<ChannelId> pair_channels(const Model& model, const RequirementsState& state, const Clip& clip,
                                     const PasteOptions& o) {
    std::vector<std::string> clip_names, target_names;
    for (const auto& ch : clip.channels) clip_names.push_back(ch.name);
    for (ChannelId c : o.targets) {
        if (!model.valid_channel(c)) fail(MIEN_ERROR_NOT_FOUND, fmt::format("no channel with index {}", c));
        target_names.push_back(model.channel(c).name);
    }
    const bool counts_match = o.targets.size() == clip.channels.size();
    std::vector<ChannelId> out;
    if (o.pairing == Pairing::ByName) {
        std::string why;
        for (const auto& ch : clip.channels) {
            ChannelId c = -1;
            if (!resolve_name(model, state.rig, ch.name, c, why)) break;
            out.push_back(c);
        }
        if (out.size() != clip.channels.size()) {
            if (!counts_match)
                fail(MIEN_ERROR_NOT_FOUND,
                     fmt::format("the clip's channels cannot be paired by name ({}); to pair them in order, give as "
                                 "many target channels as the clip has: clip {} ({}), targets {} ({})",
                                 why, clip_names.size(), quoted_list(clip_names), target_names.size(),
                                 quoted_list(target_names)));
            out = o.targets;
        }
    } else {
        if (!counts_match)
            fail(MIEN_ERROR_INVALID_ARGUMENT,
                 fmt::format("pairing in order needs as many target channels as the clip has: clip {} ({}), targets {} "
                             "({})",
                             clip_names.size(), quoted_list(clip_names), target_names.size(), quoted_list(target_names)));
        out = o.targets;
    }
    for (size_t i = 0; i < out.size(); ++i)
        for (size_t j = 0; j < i; ++j)
            if (out[i] == out[j])
                fail(MIEN_ERROR_INVALID_ARGUMENT, fmt::format("clip channels '{}' and '{}' would both be pasted into '{}'",
                                                              clip.channels[j].name, clip.channels[i].name,
                                                              model.channel(out[i]).name));
    return out;
}

ChannelProfile target_profile(const Model& model, const RequirementsState& state, ChannelId c, const PasteOptions& o) {
    const Channel& ch = model.channel(c);
    auto it = o.target_profiles.find(ch.name);
    if (it == o.target_profiles.end()) return channel_profile(model, state, c);
    const ChannelProfile& p = it->second;
    check_profile(p, ch.name.c_str());
    if (p.min < ch.value_min || p.max > ch.value_max)
        fail(MIEN_ERROR_INVALID_ARGUMENT,
             fmt::format("channel '{}': the profile [{:g}, {:g}] reaches outside the channel's range [{:g}, {:g}]",
                         ch.name, p.min, p.max, ch.value_min, ch.value_max));
    return p;
}

ChannelProfile source_profile(const ClipChannel& ch, const PasteOptions& o) {
    auto it = o.source_profiles.find(ch.name);
    ChannelProfile p = it == o.source_profiles.end() ? ch.profile : it->second;
    check_profile(p, ch.name.c_str());
    return p;
}

// The keys of each target channel that the pasted keys replace.
std::vector<CpId> replaced_keys(const Model& model, ChannelId c, const std::vector<double>& times, bool range) {
    const double half = model.grid(VarKind::Time).step * 0.5;
    std::vector<CpId> out;
    for (CpId id : model.channel(c).cps) {
        const double t = model.cp_time(id);
        const bool hit = range ? t > times.front() - half && t < times.back() + half
                               : std::any_of(times.begin(), times.end(), [&](double p) { return std::fabs(t - p) < half; });
        if (hit) out.push_back(id);
    }
    return out;
}

// A clip action re-created on the pasted keys, or the reason it cannot be.
std::string carry_action(Model& model, RequirementsState& state, const Clip& clip, const ClipAction& ca,
                         const PasteResult& r, const std::vector<ChannelProfile>& from,
                         const std::vector<ChannelProfile>& to, int64_t& id) {
    auto it = state.expressions.find(ca.expression);
    if (it == state.expressions.end()) return fmt::format("'{}' is not in this model's expression library", ca.expression);
    const ExpressionDef& def = it->second;
    if (static_cast<int>(ca.keys.size()) != def.cp_count())
        return fmt::format("'{}' has {} CPs here, the clip's action {}", ca.expression, def.cp_count(), ca.keys.size());
    std::vector<ChannelId> channels;
    try {
        channels = resolve_expression_channels(model, state, def);
    } catch (const Error& e) {
        return e.what();
    }
    // The action's constraints are written for values neutral + intensity * (v - neutral): the
    // map keeps them only if it is one stretch around an unchanged neutral.
    double factor = std::nan("");
    ExpressionAction a;
    a.expression = def.name;
    a.choice = ca.choice;
    a.seed = ca.seed;
    a.start = INFINITY;
    for (size_t i = 0; i < ca.keys.size(); ++i) {
        const auto [ch, k] = ca.keys[i];
        if (r.channels[ch] != channels[def.channel_of(static_cast<int>(i))])
            return fmt::format("{} of '{}' would land in '{}', not in the expression's channel", def.cp_name(static_cast<int>(i)),
                               def.name, model.channel(r.channels[ch]).name);
        const double v = clip.channels[ch].keys[k].value;
        if (from[ch].neutral != to[ch].neutral || to[ch].neutral != model.channel(r.channels[ch]).neutral)
            return fmt::format("channel '{}' has another neutral than '{}'", model.channel(r.channels[ch]).name,
                               clip.channels[ch].name);
        if (v != from[ch].neutral) {
            const double f = side_factor(from[ch], to[ch], v);
            if (std::isnan(factor)) factor = f;
            if (std::fabs(f - factor) > 1e-9 * std::max(1.0, std::fabs(factor)))
                return "the value map stretches its channels differently";
        }
        const CpId cp = r.cps[ch][k];
        a.cps.push_back(cp);
        a.start = std::min(a.start, model.cp_time(cp));
    }
    a.intensity = ca.intensity * (std::isnan(factor) ? 1.0 : factor);
    if (!(a.intensity > 0 && a.intensity <= 4))
        return fmt::format("its intensity would be {:g}, outside (0, 4]", a.intensity);
    a.id = state.next_action;
    id = a.id;
    bind_action(model, state, std::move(a));
    return {};
}

}  // namespace

void Clip::validate() const {
    if (!std::isfinite(fps) || fps <= 0) fail(MIEN_ERROR_INVALID_ARGUMENT, "the clip's fps must be a positive number");
    if (channels.empty()) fail(MIEN_ERROR_INVALID_ARGUMENT, "the clip has no channels");
    for (const auto& ch : channels) {
        if (ch.keys.empty()) fail(MIEN_ERROR_INVALID_ARGUMENT, fmt::format("clip channel '{}' has no keys", ch.name));
        check_profile(ch.profile, ch.name.c_str());
        for (size_t k = 0; k < ch.keys.size(); ++k) {
            if (!std::isfinite(ch.keys[k].time) || !std::isfinite(ch.keys[k].value))
                fail(MIEN_ERROR_INVALID_ARGUMENT, fmt::format("clip channel '{}', key {}: not a finite number", ch.name, k));
            if (k > 0 && !(ch.keys[k].time > ch.keys[k - 1].time))
                fail(MIEN_ERROR_INVALID_ARGUMENT,
                     fmt::format("clip channel '{}', key {}: times must be strictly increasing", ch.name, k));
        }
    }
    for (size_t i = 0; i < actions.size(); ++i)
        for (const auto& [ch, k] : actions[i].keys)
            if (ch < 0 || static_cast<size_t>(ch) >= channels.size() || k < 0 ||
                static_cast<size_t>(k) >= channels[static_cast<size_t>(ch)].keys.size())
                fail(MIEN_ERROR_INVALID_ARGUMENT,
                     fmt::format("clip action {} ('{}') names key [{}, {}], which the clip does not have", i,
                                 actions[i].expression, ch, k));
}

double Clip::first_time() const {
    double t = INFINITY;
    for (const auto& ch : channels) t = std::min(t, ch.keys.front().time);
    return t;
}

double Clip::last_time() const {
    double t = -INFINITY;
    for (const auto& ch : channels) t = std::max(t, ch.keys.back().time);
    return t;
}

void refuse_action_keys(const Model& model, const std::vector<CpId>& cps, const char* doing) {
    for (const RequirementId id : model.live_requirements()) {
        const Requirement& req = model.requirement(id);
        if (req.info.scope != Scope::Expression || req.tmpl.tuples != TupleKind::Fixed) continue;
        for (CpId cp : cps)
            if (std::find(req.tmpl.cps.begin(), req.tmpl.cps.end(), cp) != req.tmpl.cps.end())
                fail(MIEN_ERROR_INVALID_ARGUMENT,
                     fmt::format("{} would remove the key at frame {:g} of '{}', which belongs to the expression action "
                                 "{}; remove the whole action first",
                                 doing, model.cp_time(cp), model.channel(model.cp(cp).channel).name, req.info.name));
    }
}

void settle_keeping_or_around(Model& model, const std::vector<CpId>& set, BlockingPolicy policy, Conflict& conflict) {
    try {
        settle(model, set, policy, conflict);
    } catch (const Error& e) {
        if (e.status() != MIEN_ERROR_CONFLICT) throw;
        Conflict second;
        settle_around(model, set, policy, second);  // throws with `conflict` kept from the first try
        conflict = Conflict{};
    }
}

ChannelProfile channel_profile(const Model& model, const RequirementsState& state, ChannelId c) {
    if (auto p = state.file_profile(c)) return *p;
    const Channel& ch = model.channel(c);
    return {ch.value_min, ch.neutral, ch.value_max};
}

Clip copy_selection(const Model& model, const RequirementsState& state, const std::vector<CpId>& cps) {
    if (cps.empty()) fail(MIEN_ERROR_INVALID_ARGUMENT, "nothing is selected: the clip would be empty");
    std::set<CpId> selected;
    for (CpId cp : cps) {
        if (!model.valid_cp(cp)) fail(MIEN_ERROR_NOT_FOUND, fmt::format("no control point with id {}", cp));
        if (!selected.insert(cp).second) fail(MIEN_ERROR_INVALID_ARGUMENT, fmt::format("CP {} is given twice", cp));
    }
    Clip clip;
    clip.fps = model.options().fps;
    std::map<CpId, std::pair<int32_t, int32_t>> where;
    for (ChannelId c = 0; c < model.channel_count(); ++c) {
        const Channel& ch = model.channel(c);
        ClipChannel out{ch.name, channel_profile(model, state, c), {}};
        for (CpId id : ch.cps) {
            if (!selected.count(id)) continue;
            where[id] = {static_cast<int32_t>(clip.channels.size()), static_cast<int32_t>(out.keys.size())};
            out.keys.push_back({model.cp_time(id), model.cp_value(id)});
        }
        if (!out.keys.empty()) clip.channels.push_back(std::move(out));
    }
    for (const ExpressionAction& a : state.actions) {
        if (a.cps.empty() || !std::all_of(a.cps.begin(), a.cps.end(), [&](CpId id) { return selected.count(id) > 0; }))
            continue;
        ClipAction ca{a.expression, a.intensity, a.choice, a.seed, {}};
        for (CpId id : a.cps) ca.keys.push_back(where.at(id));
        clip.actions.push_back(std::move(ca));
    }
    return clip;
}

PasteResult paste_clip(Model& model, RequirementsState& state, const Clip& clip, const PasteOptions& o,
                       BlockingPolicy policy, Conflict& conflict) {
    clip.validate();
    if (!std::isfinite(o.start)) fail(MIEN_ERROR_INVALID_ARGUMENT, "the paste's start frame must be finite");
    if (!std::isfinite(o.duration) || o.duration < 0)
        fail(MIEN_ERROR_INVALID_ARGUMENT, "the paste's duration must be 0 (keep) or a positive number of frames");
    PasteResult r;
    r.channels = pair_channels(model, state, clip, o);
    const double first = clip.first_time(), span = clip.last_time() - first;
    r.time_scale = o.duration > 0 && span > 0 ? o.duration / span : model.options().fps / clip.fps;
    const Grid& tg = model.grid(VarKind::Time);
    const Grid& vg = model.grid(VarKind::Value);
    const double start = tg.value(tg.nearest_index(o.start));
    std::vector<ChannelProfile> from, to;
    std::vector<std::vector<double>> times(clip.channels.size()), values(clip.channels.size());
    std::vector<CpId> removed;
    for (size_t i = 0; i < clip.channels.size(); ++i) {
        const ClipChannel& ch = clip.channels[i];
        const ChannelId c = r.channels[i];
        from.push_back(source_profile(ch, o));
        to.push_back(target_profile(model, state, c, o));
        for (const ClipKey& k : ch.keys) {
            const double t = tg.value(tg.nearest_index(start + (k.time - first) * r.time_scale));
            if (!times[i].empty() && t <= times[i].back())
                fail(MIEN_ERROR_INVALID_ARGUMENT,
                     fmt::format("two keys of '{}' would land on frame {:g}: the duration is too short for them", ch.name, t));
            times[i].push_back(t);
            values[i].push_back(vg.value(vg.nearest_index(map_value(from.back(), to.back(), k.value))));
        }
        auto gone = replaced_keys(model, c, times[i], o.overwrite_range);
        removed.insert(removed.end(), gone.begin(), gone.end());
    }
    refuse_action_keys(model, removed, "the paste");
    model.clear_changed_channels();
    for (CpId id : removed) model.remove_cp(id);
    std::vector<CpId> pasted;
    for (size_t i = 0; i < clip.channels.size(); ++i) {
        r.cps.emplace_back();
        for (size_t k = 0; k < times[i].size(); ++k) r.cps.back().push_back(model.insert_cp(r.channels[i], times[i][k], values[i][k]));
        pasted.insert(pasted.end(), r.cps.back().begin(), r.cps.back().end());
        model.mark_changed(r.channels[i]);
    }
    for (const ClipAction& ca : clip.actions) {
        int64_t id = -1;
        std::string why = o.carry_actions ? carry_action(model, state, clip, ca, r, from, to, id) : "actions are not carried";
        if (why.empty()) r.actions.push_back(id);
        else r.dropped.push_back(fmt::format("{}: {}", ca.expression, why));
    }
    try {
        settle_keeping_or_around(model, pasted, policy, conflict);
    } catch (const Error& e) {
        if (e.status() != MIEN_ERROR_CONFLICT) throw;
        fail(MIEN_ERROR_CONFLICT, fmt::format("the paste at frame {:g} cannot be made valid: {}", start, conflict.message));
    }
    return r;
}

}  // namespace mien
