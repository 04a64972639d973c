// C ABI: requirement files, sets and sources, rig mapping, local constraints (paper 2.3, 3.5).
#include <algorithm>
#include <fstream>
#include <set>
#include <sstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "capi/arguments.hpp"
#include "capi/handle.hpp"
#include "requirements/loader.hpp"
#include "requirements/state.hpp"

using namespace mien;

namespace {

std::string read_file(const char* path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) fail(MIEN_ERROR_IO, fmt::format("{}: cannot open the file", path));
    std::ostringstream ss;
    ss << in.rdbuf();
    if (in.bad()) fail(MIEN_ERROR_IO, fmt::format("{}: read error", path));
    return ss.str();
}

// Every alive requirement matching `pred`; also updates expression rules (future actions).
template <typename Pred>
size_t pose_where(mien_model* m, bool posed, Pred pred) {
    size_t n = 0;
    for (const RequirementId id : m->model.live_requirements()) {
        if (!pred(m->model.requirement(id).info)) continue;
        m->model.set_posed(id, posed);
        ++n;
    }
    for (LoadedText& t : m->requirements->texts)
        for (ExpressionRule& r : t.rules)
            if (pred(r.info)) {
                r.posed = posed;
                ++n;
            }
    return n;
}

std::vector<std::string> set_names(const mien_model* m) {
    std::set<std::string> names;
    for (const RequirementId id : m->model.live_requirements()) names.insert(m->model.requirement(id).info.set);
    for (const LoadedText& t : m->requirements->texts)
        for (const ExpressionRule& r : t.rules) names.insert(r.info.set);
    return {names.begin(), names.end()};
}

}  // namespace

extern "C" {

mien_status mien_requirements_load_string(mien_model* model, const char* text, const char* origin) {
    if (!model || !text) return guarded([] { fail(MIEN_ERROR_INVALID_ARGUMENT, "null argument"); return MIEN_OK; });
    return transactional(model, [&] {
        load_requirements(model->model, *model->requirements, text, origin ? origin : "<text>");
        return MIEN_OK;
    });
}

mien_status mien_requirements_load_file(mien_model* model, const char* path) {
    if (!model || !path) return guarded([] { fail(MIEN_ERROR_INVALID_ARGUMENT, "null argument"); return MIEN_OK; });
    return transactional(model, [&] {
        std::string text = read_file(path);
        load_requirements(model->model, *model->requirements, text, path);
        return MIEN_OK;
    });
}

mien_status mien_set_posed(mien_model* model, const char* set_name, int32_t posed) {
    if (!model || !set_name) return guarded([] { fail(MIEN_ERROR_INVALID_ARGUMENT, "null argument"); return MIEN_OK; });
    return transactional(model, [&] {
        std::string set = set_name;
        size_t n = pose_where(model, posed != 0, [&](const RequirementInfo& i) { return i.set == set; });
        if (n == 0) {
            std::string list;
            for (const auto& s : set_names(model)) list += (list.empty() ? "" : ", ") + s;
            fail(MIEN_ERROR_NOT_FOUND, fmt::format("no requirement set '{}' (sets: {})", set, list.empty() ? "none" : list));
        }
        return MIEN_OK;
    });
}

mien_status mien_source_posed(mien_model* model, const char* source, int32_t posed) {
    if (!model || !source) return guarded([] { fail(MIEN_ERROR_INVALID_ARGUMENT, "null argument"); return MIEN_OK; });
    return transactional(model, [&] {
        Source s;
        if (!parse_source(source, s))
            fail(MIEN_ERROR_INVALID_ARGUMENT,
                 fmt::format("unknown source '{}' (physical, repertoire, storyboard or animator)", source));
        pose_where(model, posed != 0, [&](const RequirementInfo& i) { return i.source == s; });
        return MIEN_OK;
    });
}

mien_status mien_requirement_posed(mien_model* model, mien_requirement_id id, int32_t posed) {
    if (!model) return guarded([] { fail(MIEN_ERROR_INVALID_ARGUMENT, "null model"); return MIEN_OK; });
    return transactional(model, [&] {
        if (!model->model.valid_requirement(id)) fail(MIEN_ERROR_NOT_FOUND, fmt::format("no requirement {}", id));
        model->model.set_posed(id, posed != 0);
        return MIEN_OK;
    });
}

mien_status mien_requirement_remove(mien_model* model, mien_requirement_id id) {
    if (!model) return guarded([] { fail(MIEN_ERROR_INVALID_ARGUMENT, "null model"); return MIEN_OK; });
    return transactional(model, [&] {
        if (!model->model.valid_requirement(id)) fail(MIEN_ERROR_NOT_FOUND, fmt::format("no requirement {}", id));
        model->model.remove_requirement(id);
        model->requirements->forget_requirement(id);
        return MIEN_OK;
    });
}

mien_status mien_requirements_json(const mien_model* model, const char** out) {
    return guarded([&] {
        MIEN_REQUIRE(model && out, "null argument");
        nlohmann::json reqs = nlohmann::json::array();
        std::set<std::string> sources;
        for (const RequirementId id : model->model.live_requirements()) {
            const Requirement& r = model->model.requirement(id);
            reqs.push_back({{"id", id},
                            {"name", r.info.name},
                            {"set", r.info.set},
                            {"source", to_string(r.info.source)},
                            {"scope", to_string(r.info.scope)},
                            {"posed", r.posed},
                            {"origin", r.info.origin},
                            {"line", r.info.line},
                            {"column", r.info.column},
                            {"description", r.info.description},
                            {"constraints", model->model.constraint_count_of_requirement(id)}});
            sources.insert(to_string(r.info.source));
        }
        nlohmann::json rules = nlohmann::json::array();
        for (const LoadedText& t : model->requirements->texts)
            for (const ExpressionRule& ru : t.rules) {
                rules.push_back({{"name", ru.info.name},
                                 {"set", ru.info.set},
                                 {"source", to_string(ru.info.source)},
                                 {"expression", ru.expression},
                                 {"posed", ru.posed},
                                 {"origin", ru.info.origin},
                                 {"line", ru.info.line}});
                sources.insert(to_string(ru.info.source));
            }
        nlohmann::json doc{{"requirements", reqs},
                           {"expression_rules", rules},
                           {"sets", set_names(model)},
                           {"sources", std::vector<std::string>(sources.begin(), sources.end())}};
        auto* m = const_cast<mien_model*>(model);
        m->out = doc.dump();
        *out = m->out.c_str();
        return MIEN_OK;
    });
}

mien_status mien_rig_map(mien_model* model, const char* canonical_name, const char* channel_name) {
    if (!model || !canonical_name || !channel_name)
        return guarded([] { fail(MIEN_ERROR_INVALID_ARGUMENT, "null argument"); return MIEN_OK; });
    return transactional(model, [&] {
        std::string canonical = canonical_name, channel = channel_name;
        MIEN_REQUIRE(!canonical.empty(), "empty canonical name");
        if (channel.empty()) {  // an empty target removes the entry
            model->requirements->rig.table.erase(canonical);
            return MIEN_OK;
        }
        if (!model->model.find_channel(channel)) {
            auto near = RigMap::closest(model->model, channel, 3);
            std::string list;
            for (const auto& n : near) list += (list.empty() ? "'" : ", '") + n + "'";
            fail(MIEN_ERROR_NOT_FOUND, fmt::format("rig map {} -> {}: no channel '{}'{}", canonical, channel, channel,
                                                   list.empty() ? "" : "; closest: " + list));
        }
        model->requirements->rig.table[canonical] = channel;
        return MIEN_OK;
    });
}

mien_status mien_local_add(mien_model* model, const char* name, int32_t kind, const mien_cp_id* cps, int32_t n,
                           double lo, double hi, const mien_blocking_policy* policy, mien_requirement_id* out) {
    if (!model || (!cps && n > 0) || n < 0)
        return guarded([] { fail(MIEN_ERROR_INVALID_ARGUMENT, "null or bad argument"); return MIEN_OK; });
    return transactional(model, [&] {
        BlockingPolicy p = policy_of(policy);
        model->model.clear_changed_channels();
        std::vector<CpId> list(cps, cps + n);
        RequirementId id = add_local(model->model, *model->requirements, name ? name : "", kind, list, lo, hi);
        model->conflict = Conflict{};
        settle_around(model->model, list, p, model->conflict);
        if (out) *out = id;
        return MIEN_OK;
    });
}

}  // extern "C"
