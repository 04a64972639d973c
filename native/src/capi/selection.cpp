// C ABI: copy and paste of selections, scaling a selection, repetition (paper 3.6).
#include <set>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "capi/arguments.hpp"
#include "capi/handle.hpp"
#include "core/scale.hpp"
#include "requirements/clipboard.hpp"
#include "requirements/repetition.hpp"
#include "requirements/state.hpp"

using namespace mien;
using nlohmann::json;

namespace {

constexpr int kClipFormat = 1;

std::vector<CpId> cp_list(const mien_cp_id* cps, int32_t n) {
    MIEN_REQUIRE(n >= 0, "n is negative");
    MIEN_REQUIRE(n == 0 || cps, "cps is NULL");
    return std::vector<CpId>(cps, cps + n);
}

json clip_to_json(const Clip& clip) {
    json channels = json::array(), actions = json::array();
    for (const ClipChannel& ch : clip.channels) {
        json keys = json::array();
        for (const ClipKey& k : ch.keys) keys.push_back({k.time, k.value});
        channels.push_back({{"name", ch.name},
                            {"min", ch.profile.min},
                            {"neutral", ch.profile.neutral},
                            {"max", ch.profile.max},
                            {"keys", keys}});
    }
    for (const ClipAction& a : clip.actions) {
        json keys = json::array();
        for (const auto& [c, k] : a.keys) keys.push_back({c, k});
        actions.push_back({{"expression", a.expression},
                           {"intensity", a.intensity},
                           {"choice", a.choice},
                           {"seed", a.seed},
                           {"keys", keys}});
    }
    return {{"mien_clip", kClipFormat}, {"fps", clip.fps}, {"channels", channels}, {"actions", actions}};
}

// A field of a clip's JSON, or an error naming where it was expected.
const json& field(const json& j, const char* key, const std::string& where, json::value_t type) {
    auto it = j.find(key);
    const bool number = type == json::value_t::number_float;
    if (it == j.end() || (number ? !it->is_number() : it->type() != type))
        fail(MIEN_ERROR_PARSE, fmt::format("clip: {}.{} is missing or not {}", where, key,
                                           number ? "a number" : type == json::value_t::string ? "a string"
                                                                : type == json::value_t::array ? "an array"
                                                                                               : "an object"));
    return *it;
}

double number(const json& j, const char* key, const std::string& where) {
    return field(j, key, where, json::value_t::number_float).get<double>();
}

std::pair<double, double> pair_of(const json& j, const std::string& where) {
    if (!j.is_array() || j.size() != 2 || !j[0].is_number() || !j[1].is_number())
        fail(MIEN_ERROR_PARSE, fmt::format("clip: {} must be a pair of numbers", where));
    return {j[0].get<double>(), j[1].get<double>()};
}

// Element i of a list of objects, or an error naming it.
const json& object_at(const json& list, size_t i, const char* what, std::string& where) {
    where = fmt::format("{}[{}]", what, i);
    if (!list[i].is_object()) fail(MIEN_ERROR_PARSE, fmt::format("clip: {} is not an object", where));
    return list[i];
}

ClipChannel channel_from_json(const json& c, const std::string& where) {
    ClipChannel ch;
    ch.name = field(c, "name", where, json::value_t::string).get<std::string>();
    ch.profile = {number(c, "min", where), number(c, "neutral", where), number(c, "max", where)};
    const json& keys = field(c, "keys", where, json::value_t::array);
    for (size_t k = 0; k < keys.size(); ++k) {
        auto [t, v] = pair_of(keys[k], fmt::format("{}.keys[{}]", where, k));
        ch.keys.push_back({t, v});
    }
    return ch;
}

// A whole number in [0, limit), or an error naming where it was expected.
int32_t whole_number(const json& j, int64_t limit, const std::string& where) {
    if (!j.is_number_integer() || j.get<int64_t>() < 0 || j.get<int64_t>() >= limit)
        fail(MIEN_ERROR_PARSE, fmt::format("clip: {} must be a whole number from 0 to {}", where, limit - 1));
    return static_cast<int32_t>(j.get<int64_t>());
}

ClipAction action_from_json(const json& a, const std::string& where) {
    ClipAction ca;
    ca.expression = field(a, "expression", where, json::value_t::string).get<std::string>();
    ca.intensity = number(a, "intensity", where);
    ca.choice = whole_number(a.value("choice", json(0)), 2, where + ".choice");
    const json& seed = a.value("seed", json(0));
    if (!seed.is_number_unsigned() && !(seed.is_number_integer() && seed.get<int64_t>() >= 0))
        fail(MIEN_ERROR_PARSE, fmt::format("clip: {}.seed must be a whole number, 0 or more", where));
    ca.seed = seed.get<uint64_t>();
    const json& keys = field(a, "keys", where, json::value_t::array);
    for (size_t k = 0; k < keys.size(); ++k) {
        const std::string at = fmt::format("{}.keys[{}]", where, k);
        if (!keys[k].is_array() || keys[k].size() != 2)
            fail(MIEN_ERROR_PARSE, fmt::format("clip: {} must be a pair [channel, key]", at));
        constexpr int64_t kLimit = int64_t{1} << 31;
        ca.keys.push_back({whole_number(keys[k][0], kLimit, at + "[0]"), whole_number(keys[k][1], kLimit, at + "[1]")});
    }
    return ca;
}

Clip clip_from_json(const char* text) {
    json j;
    try {
        j = json::parse(text);
    } catch (const json::parse_error& e) {
        fail(MIEN_ERROR_PARSE, fmt::format("clip: not JSON ({})", e.what()));
    }
    if (!j.is_object() || !j.contains("mien_clip"))
        fail(MIEN_ERROR_PARSE, "clip: not a Mien clip (no \"mien_clip\" field)");
    if (j["mien_clip"] != kClipFormat)
        fail(MIEN_ERROR_PARSE, fmt::format("clip: format {} is not known (this library reads {})", j["mien_clip"].dump(),
                                           kClipFormat));
    Clip clip;
    clip.fps = number(j, "fps", "clip");
    std::string where;
    const json& channels = field(j, "channels", "clip", json::value_t::array);
    for (size_t i = 0; i < channels.size(); ++i)
        clip.channels.push_back(channel_from_json(object_at(channels, i, "channels", where), where));
    const json& actions = j.contains("actions") ? field(j, "actions", "clip", json::value_t::array) : json::array();
    for (size_t i = 0; i < actions.size(); ++i)
        clip.actions.push_back(action_from_json(object_at(actions, i, "actions", where), where));
    return clip;
}

std::map<std::string, ChannelProfile> profiles_of(const json& j, const char* side) {
    std::map<std::string, ChannelProfile> out;
    if (!j.contains(side)) return out;
    if (!j[side].is_object()) fail(MIEN_ERROR_PARSE, fmt::format("profiles: \"{}\" must be an object", side));
    for (const auto& [name, p] : j[side].items()) {
        if (!p.is_array() || p.size() != 3 || !p[0].is_number() || !p[1].is_number() || !p[2].is_number())
            fail(MIEN_ERROR_PARSE, fmt::format("profiles: {}.{} must be [min, neutral, max]", side, name));
        out[name] = {p[0].get<double>(), p[1].get<double>(), p[2].get<double>()};
    }
    return out;
}

PasteOptions paste_options_of(const mien_paste_options* o) {
    mien_paste_options d;
    mien_paste_options_default(&d);
    if (!o) o = &d;
    constexpr uint32_t known = MIEN_PASTE_OVERWRITE_RANGE | MIEN_PASTE_PAIR_IN_ORDER | MIEN_PASTE_PLAIN;
    if (o->flags & ~known) fail(MIEN_ERROR_INVALID_ARGUMENT, fmt::format("unknown paste flags 0x{:x}", o->flags));
    MIEN_REQUIRE(o->n_targets >= 0, "n_targets is negative");
    MIEN_REQUIRE(o->n_targets == 0 || o->targets, "targets is NULL");
    PasteOptions p;
    p.start = o->start;
    p.duration = o->duration;
    p.overwrite_range = o->flags & MIEN_PASTE_OVERWRITE_RANGE;
    p.pairing = o->flags & MIEN_PASTE_PAIR_IN_ORDER ? Pairing::InOrder : Pairing::ByName;
    p.carry_actions = !(o->flags & MIEN_PASTE_PLAIN);
    p.targets.assign(o->targets, o->targets + o->n_targets);
    if (o->profiles_json && *o->profiles_json) {
        json j;
        try {
            j = json::parse(o->profiles_json);
        } catch (const json::parse_error& e) {
            fail(MIEN_ERROR_PARSE, fmt::format("profiles: not JSON ({})", e.what()));
        }
        if (!j.is_object()) fail(MIEN_ERROR_PARSE, "profiles: must be an object {\"source\": {...}, \"target\": {...}}");
        p.source_profiles = profiles_of(j, "source");
        p.target_profiles = profiles_of(j, "target");
    }
    return p;
}

ScaleSpec scale_of(const mien_scale* s) {
    MIEN_REQUIRE(s, "scale is NULL");
    constexpr uint32_t known = MIEN_SCALE_VALUE_AROUND_NEUTRAL | MIEN_SCALE_FIT | MIEN_SCALE_STOP_AT_BOUNDARY;
    if (s->flags & ~known) fail(MIEN_ERROR_INVALID_ARGUMENT, fmt::format("unknown scale flags 0x{:x}", s->flags));
    ScaleSpec spec;
    spec.time_factor = s->time_factor;
    spec.time_pivot = s->time_pivot;
    spec.value_factor = s->value_factor;
    spec.value_pivot = s->value_pivot;
    spec.value_around_neutral = s->flags & MIEN_SCALE_VALUE_AROUND_NEUTRAL;
    spec.fit = s->flags & MIEN_SCALE_FIT;
    return spec;
}

// A refused change leaves its conflict on the model for mien_conflict_json.
template <typename Body>
void keeping_conflict(mien_model* model, Body&& body) {
    model->conflict = Conflict{};
    Conflict conflict;
    try {
        body(conflict);
    } catch (const Error& e) {
        if (e.status() == MIEN_ERROR_CONFLICT) model->conflict = conflict;
        throw;
    }
}

}  // namespace

extern "C" {

void mien_paste_options_default(mien_paste_options* options) {
    if (!options) return;
    *options = mien_paste_options{};
    options->flags = MIEN_PASTE_OVERWRITE_RANGE;
}

mien_status mien_selection_copy(const mien_model* model, const mien_cp_id* cps, int32_t n, const char** out) {
    return guarded([&] {
        MIEN_REQUIRE(model && out, "null argument");
        Clip clip = copy_selection(model->model, *model->requirements, cp_list(cps, n));
        auto* m = const_cast<mien_model*>(model);
        m->out = clip_to_json(clip).dump();
        *out = m->out.c_str();
        return MIEN_OK;
    });
}

mien_status mien_channel_profile(const mien_model* model, mien_channel_id channel, double* min, double* neutral,
                                 double* max) {
    return guarded([&] {
        MIEN_REQUIRE(model, "null model");
        check_channel(model->model, channel);
        const ChannelProfile p = channel_profile(model->model, *model->requirements, channel);
        if (min) *min = p.min;
        if (neutral) *neutral = p.neutral;
        if (max) *max = p.max;
        return MIEN_OK;
    });
}

mien_status mien_selection_paste(mien_model* model, const char* clip_json, const mien_paste_options* options,
                                 const mien_blocking_policy* policy, const char** out) {
    if (!model || !clip_json) return guarded([] { fail(MIEN_ERROR_INVALID_ARGUMENT, "null argument"); return MIEN_OK; });
    return transactional(model, [&] {
        const Clip clip = clip_from_json(clip_json);
        const PasteOptions o = paste_options_of(options);
        const BlockingPolicy p = policy_of(policy);
        PasteResult r;
        keeping_conflict(model, [&](Conflict& c) { r = paste_clip(model->model, *model->requirements, clip, o, p, c); });
        json channels = json::array();
        for (size_t i = 0; i < r.channels.size(); ++i)
            channels.push_back({{"from", clip.channels[i].name},
                                {"to", model->model.channel(r.channels[i]).name},
                                {"channel", r.channels[i]},
                                {"cps", r.cps[i]}});
        if (out) {
            model->out = json{{"channels", channels}, {"actions", r.actions}, {"dropped", r.dropped},
                              {"time_scale", r.time_scale}}.dump();
            *out = model->out.c_str();
        }
        return MIEN_OK;
    });
}

mien_status mien_selection_scale(mien_model* model, const mien_cp_id* cps, int32_t n, const mien_scale* scale,
                                 const mien_blocking_policy* policy, double* out_reached) {
    return transactional(model, [&] {
        const ScaleSpec spec = scale_of(scale);
        const BlockingPolicy p = policy_of(policy);
        const std::vector<CpId> list = cp_list(cps, n);
        const bool stop = scale->flags & MIEN_SCALE_STOP_AT_BOUNDARY;
        model->model.clear_changed_channels();
        double reached = 0;
        keeping_conflict(model, [&](Conflict& c) { reached = scale_selection(model->model, list, spec, p, stop, c); });
        if (out_reached) *out_reached = reached;
        return MIEN_OK;
    });
}

mien_status mien_selection_scale_preview(mien_model* model, const mien_cp_id* cps, int32_t n, const mien_scale* scale,
                                         const mien_blocking_policy* policy, double* out_reached) {
    return guarded([&] {
        MIEN_REQUIRE(model, "model is NULL");
        MIEN_REQUIRE(scale, "scale is NULL");
        if (model->scale_preview) {  // each preview starts from the state before the first
            model->model.roll_back_change();
            model->scale_preview = false;
        }
        const ScaleSpec spec = scale_of(scale);
        const BlockingPolicy p = policy_of(policy);
        const std::vector<CpId> list = cp_list(cps, n);
        model->model.begin_change();
        model->model.clear_changed_channels();
        try {
            double reached = 0;
            keeping_conflict(model, [&](Conflict& c) { reached = scale_selection(model->model, list, spec, p, true, c); });
            if (out_reached) *out_reached = reached;
        } catch (...) {
            model->model.roll_back_change();
            throw;
        }
        model->scale_preview = true;
        return MIEN_OK;
    });
}

mien_status mien_selection_scale_preview_end(mien_model* model, int32_t keep) {
    return guarded([&] {
        MIEN_REQUIRE(model, "model is NULL");
        MIEN_REQUIRE(model->scale_preview, "no scale preview is open");
        model->scale_preview = false;
        if (keep) model->model.keep_change();
        else model->model.roll_back_change();
        return MIEN_OK;
    });
}

mien_status mien_selection_scale_range(mien_model* model, const mien_cp_id* cps, int32_t n, const mien_scale* scale,
                                       const mien_blocking_policy* policy, double limit, double* out_range) {
    return transactional(model, [&] {
        MIEN_REQUIRE(out_range, "out_range is NULL");
        const FactorRange r = scale_range(model->model, cp_list(cps, n), scale_of(scale), policy_of(policy), limit);
        out_range[0] = r.time_lo;
        out_range[1] = r.time_hi;
        out_range[2] = r.value_lo;
        out_range[3] = r.value_hi;
        return MIEN_OK;
    });
}

mien_status mien_expression_repeat(mien_model* model, const char* expression, double from, double to,
                                   double min_interval, double max_interval, int32_t choice, uint64_t seed,
                                   double intensity, uint32_t flags, const mien_blocking_policy* policy,
                                   const char** out) {
    if (!model || !expression) return guarded([] { fail(MIEN_ERROR_INVALID_ARGUMENT, "null argument"); return MIEN_OK; });
    return transactional(model, [&] {
        MIEN_REQUIRE(choice == MIEN_CHOICE_DEFAULT || choice == MIEN_CHOICE_RANDOM,
                     "choice must be MIEN_CHOICE_DEFAULT or MIEN_CHOICE_RANDOM");
        RepeatSpec spec{expression, from, to, min_interval, max_interval,
                        choice == MIEN_CHOICE_RANDOM ? Choice::Random : Choice::Default, seed, intensity,
                        (flags & MIEN_REPEAT_REPLACE_KEYS) != 0};
        const BlockingPolicy p = policy_of(policy);
        model->model.clear_changed_channels();
        RepeatResult r;
        keeping_conflict(model, [&](Conflict& c) { r = repeat_expression(model->model, *model->requirements, spec, p, c); });
        if (out) {
            model->out = json{{"actions", r.actions}, {"spacing", r.spacing}, {"starts", r.starts}}.dump();
            *out = model->out.c_str();
        }
        return MIEN_OK;
    });
}

}  // extern "C"
