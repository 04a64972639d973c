// C ABI: persistence of the requirement state (texts, pose states, rig map, expression
// library, local constraints, expression actions), with CPs named by (channel, time) so the
// state survives saving and reloading the animation.
#include <algorithm>
#include <cmath>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "capi/handle.hpp"
#include "requirements/loader.hpp"
#include "requirements/state.hpp"

using namespace mien;
using nlohmann::json;

namespace {

constexpr int kStateVersion = 1;

json cp_ref(const Model& m, CpId id) {
    return {{"channel", m.channel(m.cp(id).channel).name}, {"time", m.cp_time(id)}};
}

bool posed_of(const Model& m, RequirementId id) { return id >= 0 && m.valid_requirement(id) && m.requirement(id).posed; }

CpId find_cp(const Model& m, const json& ref, const std::string& what) {
    std::string channel = ref.at("channel").get<std::string>();
    double time = ref.at("time").get<double>();
    auto c = m.find_channel(channel);
    if (!c) fail(MIEN_ERROR_NOT_FOUND, fmt::format("state: {}: no channel '{}'", what, channel));
    double tol = std::max(1e-3, m.options().time_step * 1e-3);
    for (CpId id : m.channel(*c).cps)
        if (std::fabs(m.cp_time(id) - time) <= tol) return id;
    fail(MIEN_ERROR_NOT_FOUND, fmt::format("state: {}: channel '{}' has no CP at frame {:g}", what, channel, time));
}

// The CP a saved reference names, or -1.
CpId find_cp_or_none(const Model& m, const json& ref) {
    auto c = m.find_channel(ref.at("channel").get<std::string>());
    if (!c) return -1;
    double time = ref.at("time").get<double>();
    double tol = std::max(1e-3, m.options().time_step * 1e-3);
    for (CpId id : m.channel(*c).cps)
        if (std::fabs(m.cp_time(id) - time) <= tol) return id;
    return -1;
}

void clear_state(Model& m, RequirementsState& s) {
    for (const ExpressionAction& a : s.actions) {
        if (a.requirement >= 0 && m.valid_requirement(a.requirement)) m.remove_requirement(a.requirement);
        for (const auto& rr : a.rule_requirements)
            if (m.valid_requirement(rr.requirement)) m.remove_requirement(rr.requirement);
    }
    for (const LocalConstraint& l : s.locals)
        if (m.valid_requirement(l.requirement)) m.remove_requirement(l.requirement);
    for (const LoadedText& t : s.texts)
        for (RequirementId id : t.requirements)
            if (id >= 0 && m.valid_requirement(id)) m.remove_requirement(id);
    s = RequirementsState{};
}

}  // namespace

extern "C" {

mien_status mien_state_json(const mien_model* model, const char** out) {
    return guarded([&] {
        MIEN_REQUIRE(model && out, "null argument");
        const Model& m = model->model;
        const RequirementsState& s = *model->requirements;
        json doc;
        doc["mien_state"] = kStateVersion;
        doc["rig_map"] = s.rig.table;
        json exprs = json::array();
        for (const auto& [name, def] : s.expressions) exprs.push_back({{"origin", def.origin}, {"text", def.text}});
        doc["expressions"] = exprs;
        // A local constraint or an action one of whose CPs was deleted (or replaced by
        // mien_channel_set_cps) has no constraints left (fixed tuples do not follow the keys),
        // so it is not saved: a restored model has exactly the constraints this one has.
        auto all_valid = [&](const std::vector<CpId>& cps) {
            return std::all_of(cps.begin(), cps.end(), [&](CpId id) { return m.valid_cp(id); });
        };
        json texts = json::array();
        for (const LoadedText& t : s.texts) {
            json posed = json::array(), rules = json::array();
            // true / false, or null for a requirement the user removed
            for (RequirementId id : t.requirements) posed.push_back(id < 0 ? json(nullptr) : json(posed_of(m, id)));
            for (const ExpressionRule& r : t.rules) rules.push_back(r.posed);
            // The CPs its local requirements are bound to now (they may have moved away from
            // the "channel@time" the text names); null when they are gone.
            json local_cps = json::array();
            for (const auto& cps : t.local_cps) {
                if (cps.empty() || !all_valid(cps)) {
                    local_cps.push_back(nullptr);
                    continue;
                }
                json refs = json::array();
                for (CpId id : cps) refs.push_back(cp_ref(m, id));
                local_cps.push_back(refs);
            }
            texts.push_back({{"origin", t.origin}, {"text", t.text}, {"posed", posed}, {"rules_posed", rules},
                             {"local_cps", local_cps}});
        }
        doc["texts"] = texts;
        json locals = json::array();
        for (const LocalConstraint& l : s.locals) {
            if (!all_valid(l.cps)) continue;
            json cps = json::array();
            for (CpId id : l.cps) cps.push_back(cp_ref(m, id));
            locals.push_back({{"name", l.name}, {"kind", l.kind}, {"lo", l.lo}, {"hi", l.hi},
                              {"posed", posed_of(m, l.requirement)}, {"cps", cps}});
        }
        doc["locals"] = locals;
        json actions = json::array();
        for (const ExpressionAction& a : s.actions) {
            if (!all_valid(a.cps)) continue;
            json cps = json::array();
            for (CpId id : a.cps) cps.push_back(cp_ref(m, id));
            // The requirements expression rules gave it, each posed or withdrawn for it alone.
            json rules_posed = json::array();
            for (const auto& rr : a.rule_requirements)
                if (rr.requirement >= 0 && m.valid_requirement(rr.requirement))
                    rules_posed.push_back({{"origin", rr.origin}, {"rule", rr.rule}, {"posed", posed_of(m, rr.requirement)}});
            actions.push_back({{"id", a.id}, {"expression", a.expression}, {"start", a.start}, {"choice", a.choice},
                               {"seed", a.seed}, {"intensity", a.intensity},
                               {"posed", a.requirement < 0 || posed_of(m, a.requirement)}, {"rules_posed", rules_posed},
                               {"cps", cps}});
        }
        doc["actions"] = actions;
        auto* mm = const_cast<mien_model*>(model);
        // Infinite bounds of local constraints are not JSON numbers: nlohmann writes null.
        mm->out = doc.dump();
        *out = mm->out.c_str();
        return MIEN_OK;
    });
}

mien_status mien_state_restore(mien_model* model, const char* text) {
    if (!model || !text) return guarded([] { fail(MIEN_ERROR_INVALID_ARGUMENT, "null argument"); return MIEN_OK; });
    return transactional(model, [&] {
        json doc = json::parse(text, nullptr, false);
        if (doc.is_discarded() || !doc.is_object()) fail(MIEN_ERROR_PARSE, "state: not a JSON object");
        try {
            if (doc.value("mien_state", 0) != kStateVersion)
                fail(MIEN_ERROR_PARSE, fmt::format("state: unknown version (expected \"mien_state\": {})", kStateVersion));
            Model& m = model->model;
            m.clear_changed_channels();
            clear_state(m, *model->requirements);
            RequirementsState& s = *model->requirements;
            const json rig = doc.value("rig_map", json::object());
            if (!rig.is_object()) fail(MIEN_ERROR_PARSE, "state: rig_map must be an object");
            for (auto it = rig.begin(); it != rig.end(); ++it) {
                const std::string& k = it.key();
                std::string ch = it.value().get<std::string>();
                if (!m.find_channel(ch)) fail(MIEN_ERROR_NOT_FOUND, fmt::format("state: rig map {} -> {}: no such channel", k, ch));
                s.rig.table[k] = ch;
            }
            const json exprs = doc.value("expressions", json::array());
            const json texts = doc.value("texts", json::array());
            const json locals = doc.value("locals", json::array());
            const json actions = doc.value("actions", json::array());
            for (const json& e : exprs) {
                ExpressionDef def = parse_expression(e.at("text").get<std::string>(), e.at("origin").get<std::string>());
                prepare_expression(m.options(), def);
                std::string name = def.name;
                s.expressions[name] = std::move(def);
            }
            for (const json& t : texts) {
                std::string origin = t.at("origin").get<std::string>();
                std::vector<LocalBinding> bindings;
                for (const json& refs : t.value("local_cps", json::array())) {
                    LocalBinding b;
                    if (refs.is_null()) {
                        b.gone = true;
                    } else {
                        for (const json& r : refs) {
                            CpId id = find_cp_or_none(m, r);
                            if (id < 0) {  // moved or gone since: fall back to the text's channel@time
                                b.cps.clear();
                                break;
                            }
                            b.cps.push_back(id);
                        }
                    }
                    bindings.push_back(std::move(b));
                }
                load_requirements(m, s, t.at("text").get<std::string>(), origin, &bindings);
                LoadedText* lt = s.find_text(origin);
                const json posed = t.value("posed", json::array());
                const json rules = t.value("rules_posed", json::array());
                for (size_t i = 0; lt && i < lt->requirements.size() && i < posed.size(); ++i) {
                    RequirementId id = lt->requirements[i];
                    if (id < 0) continue;  // not bound (its CPs were gone)
                    if (posed[i].is_null()) {
                        m.remove_requirement(id);
                        lt->requirements[i] = -1;
                    } else {
                        m.set_posed(id, posed[i].get<bool>());
                    }
                }
                for (size_t i = 0; lt && i < lt->rules.size() && i < rules.size(); ++i)
                    lt->rules[i].posed = rules[i].get<bool>();
            }
            for (const json& l : locals) {
                std::string name = l.at("name").get<std::string>();
                std::vector<CpId> cps;
                bool gone = false;  // a CP that no longer existed when the state was saved
                for (const json& r : l.at("cps")) {
                    if (r.is_null()) gone = true;
                    else cps.push_back(find_cp(m, r, "local constraint '" + name + "'"));
                }
                if (gone) continue;
                auto bound = [&](const char* key, double dflt) {
                    const json& b = l.at(key);
                    return b.is_null() ? dflt : b.get<double>();
                };
                RequirementId id = add_local(m, s, name, l.at("kind").get<int32_t>(), cps, bound("lo", -kInf), bound("hi", kInf));
                m.set_posed(id, l.value("posed", true));
            }
            for (const json& a : actions) {
                ExpressionAction act;
                act.id = a.at("id").get<int64_t>();
                act.expression = a.at("expression").get<std::string>();
                act.start = a.at("start").get<double>();
                act.choice = a.value("choice", 0);
                act.seed = a.value("seed", uint64_t{0});
                act.intensity = a.value("intensity", 1.0);
                bool gone = false;
                for (const json& r : a.at("cps")) {
                    if (r.is_null()) gone = true;
                    else act.cps.push_back(find_cp(m, r, fmt::format("action {} ({})", act.id, act.expression)));
                }
                if (gone) continue;
                int64_t id = act.id;
                bind_action(m, s, std::move(act));
                ExpressionAction* bound = s.find_action(id);
                if (bound && bound->requirement >= 0) m.set_posed(bound->requirement, a.value("posed", true));
                for (const json& saved : a.value("rules_posed", json::array())) {
                    const std::string origin = saved.at("origin").get<std::string>();
                    const size_t rule = saved.at("rule").get<size_t>();
                    const bool posed = saved.at("posed").get<bool>();
                    if (!bound) break;
                    for (const auto& rr : bound->rule_requirements)
                        if (rr.origin == origin && rr.rule == rule && rr.requirement >= 0) m.set_posed(rr.requirement, posed);
                }
            }
        } catch (const json::exception& e) {
            fail(MIEN_ERROR_PARSE, std::string("state: ") + e.what());
        }
        return MIEN_OK;
    });
}

}  // extern "C"
