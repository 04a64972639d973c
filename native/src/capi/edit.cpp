// C ABI: drags, repairs, insertion and deletion, solutions and conflicts (paper 3.3-3.5).
#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <span>

#include "capi/arguments.hpp"
#include "capi/handle.hpp"

using namespace mien;

namespace {

Model& model_of(mien_model* m) {
    if (!m) fail(MIEN_ERROR_INVALID_ARGUMENT, "model is NULL");
    return m->model;
}

Edit& edit_of(const mien_edit* e) {
    if (!e || !e->edit) fail(MIEN_ERROR_INVALID_ARGUMENT, "edit is NULL");
    return *e->edit;
}

std::vector<CpId> cp_list(const mien_cp_id* cps, int32_t n) {
    if (n <= 0) fail(MIEN_ERROR_INVALID_ARGUMENT, "no control points given");
    if (!cps) fail(MIEN_ERROR_INVALID_ARGUMENT, "cps is NULL");
    return std::vector<CpId>(cps, cps + n);
}

// Records the conflict on the model and fails with it.
[[noreturn]] void conflict_failure(mien_model* m, const Conflict& conflict) {
    m->conflict = conflict;
    fail(MIEN_ERROR_CONFLICT, conflict.message);
}

}  // namespace

extern "C" {

MIEN_API mien_status mien_drag_begin(mien_model* model, const mien_cp_id* cps, int32_t n,
                                     const mien_blocking_policy* policy, mien_edit** out) {
    return guarded([&] {
        MIEN_REQUIRE(out, "out is NULL");
        *out = nullptr;
        Model& m = model_of(model);
        auto edit = std::make_unique<Edit>(m, cp_list(cps, n), policy_of(policy), Bands::Shaved);
        if (!edit->grab_ok()) conflict_failure(model, edit->conflict());
        auto* handle = new mien_edit;
        handle->owner = model;
        handle->edit = std::move(edit);
        *out = handle;
        return MIEN_OK;
    });
}

MIEN_API mien_status mien_drag_feasible(const mien_edit* edit, double* time_min, double* time_max, double* value_min,
                                        double* value_max, int32_t capacity) {
    return guarded([&] {
        const Edit& e = edit_of(edit);
        check_capacity(capacity, e.bands().size(), "mien_drag_feasible");
        for (size_t i = 0; i < e.bands().size(); ++i) {
            const Band& b = e.bands()[i];
            if (time_min) time_min[i] = b.time.lo;
            if (time_max) time_max[i] = b.time.hi;
            if (value_min) value_min[i] = b.value.lo;
            if (value_max) value_max[i] = b.value.hi;
        }
        return MIEN_OK;
    });
}

MIEN_API mien_status mien_drag_update(mien_edit* edit, const double* times, const double* values, int32_t n,
                                      uint32_t flags, double* out_reached) {
    return guarded([&] {
        Edit& e = edit_of(edit);
        MIEN_REQUIRE(times && values, "times or values is NULL");
        MIEN_REQUIRE(n >= 0, "n is negative");
        if (flags & ~static_cast<uint32_t>(MIEN_DRAG_STOP_AT_BOUNDARY))
            fail(MIEN_ERROR_INVALID_ARGUMENT, fmt::format("unknown drag flags 0x{:x}", flags));
        double reached = 0;
        bool ok = e.update(std::span<const double>(times, static_cast<size_t>(n)),
                           std::span<const double>(values, static_cast<size_t>(n)),
                           (flags & MIEN_DRAG_STOP_AT_BOUNDARY) != 0, &reached);
        if (!ok) conflict_failure(edit->owner, e.conflict());
        if (out_reached) *out_reached = reached;
        return MIEN_OK;
    });
}

MIEN_API mien_status mien_edit_status_count(const mien_edit* edit, int32_t* out) {
    return guarded([&] {
        MIEN_REQUIRE(out, "out is NULL");
        *out = static_cast<int32_t>(edit_of(edit).statuses().size());
        return MIEN_OK;
    });
}

MIEN_API mien_status mien_edit_status(const mien_edit* edit, mien_cp_id* cps, int32_t* time_status,
                                      int32_t* value_status, int32_t capacity) {
    return guarded([&] {
        auto statuses = edit_of(edit).statuses();
        check_capacity(capacity, statuses.size(), "mien_edit_status");
        for (size_t i = 0; i < statuses.size(); ++i) {
            if (cps) cps[i] = statuses[i].cp;
            if (time_status) time_status[i] = static_cast<int32_t>(statuses[i].time);
            if (value_status) value_status[i] = static_cast<int32_t>(statuses[i].value);
        }
        return MIEN_OK;
    });
}

MIEN_API mien_status mien_edit_change_count(const mien_edit* edit, int32_t* out) {
    return guarded([&] {
        MIEN_REQUIRE(out, "out is NULL");
        *out = static_cast<int32_t>(edit_of(edit).changes().size());
        return MIEN_OK;
    });
}

MIEN_API mien_status mien_edit_changes(const mien_edit* edit, mien_cp_id* cps, double* times, double* values,
                                       int32_t capacity) {
    return guarded([&] {
        auto changes = edit_of(edit).changes();
        check_capacity(capacity, changes.size(), "mien_edit_changes");
        for (size_t i = 0; i < changes.size(); ++i) {
            if (cps) cps[i] = changes[i].cp;
            if (times) times[i] = changes[i].time;
            if (values) values[i] = changes[i].value;
        }
        return MIEN_OK;
    });
}

MIEN_API mien_status mien_edit_commit(mien_edit* edit) {
    if (!edit || !edit->edit) return guarded([] { fail(MIEN_ERROR_INVALID_ARGUMENT, "edit is NULL"); return MIEN_OK; });
    // A commit writes many keys: all of them, or none if it fails part way.
    mien_status status = transactional(edit->owner, [&] {
        Edit& e = edit_of(edit);
        if (!e.has_result()) fail(MIEN_ERROR_INVALID_ARGUMENT, "the edit has no result to commit (no successful update)");
        edit->owner->model.clear_changed_channels();
        e.commit();
        return MIEN_OK;
    });
    if (status == MIEN_OK) delete edit;
    return status;
}

MIEN_API void mien_edit_cancel(mien_edit* edit) { delete edit; }

MIEN_API mien_status mien_change(mien_model* model, const mien_cp_id* cps, const double* times, const double* values,
                                 int32_t n, const mien_blocking_policy* policy) {
    return transactional(model, [&] {
        Model& m = model_of(model);
        MIEN_REQUIRE(times && values, "times or values is NULL");
        Edit e(m, cp_list(cps, n), policy_of(policy), Bands::Shaved);
        if (!e.grab_ok()) conflict_failure(model, e.conflict());
        if (!e.update(std::span<const double>(times, static_cast<size_t>(n)),
                      std::span<const double>(values, static_cast<size_t>(n)), false, nullptr))
            conflict_failure(model, e.conflict());
        m.clear_changed_channels();
        e.commit();
        return MIEN_OK;
    });
}

MIEN_API mien_status mien_cp_insert(mien_model* model, mien_channel_id channel, double time, double value,
                                    const mien_blocking_policy* policy, mien_cp_id* out) {
    return transactional(model, [&] {
        Model& m = model_of(model);
        BlockingPolicy p = policy_of(policy);
        m.clear_changed_channels();
        CpId id = m.insert_cp(channel, time, value);
        Conflict conflict;
        try {
            settle(m, {id}, p, conflict);
        } catch (const Error& e) {
            if (e.status() == MIEN_ERROR_CONFLICT) model->conflict = conflict;
            throw;
        }
        if (out) *out = id;
        return MIEN_OK;
    });
}

MIEN_API mien_status mien_cp_remove(mien_model* model, mien_cp_id cp, const mien_blocking_policy* policy) {
    return transactional(model, [&] {
        Model& m = model_of(model);
        BlockingPolicy p = policy_of(policy);
        if (!m.valid_cp(cp)) fail(MIEN_ERROR_NOT_FOUND, fmt::format("no control point with id {}", cp));
        for (const RequirementId id : m.live_requirements()) {
            const Requirement& req = m.requirement(id);
            if (req.info.scope != Scope::Expression || req.tmpl.tuples != TupleKind::Fixed) continue;
            if (std::find(req.tmpl.cps.begin(), req.tmpl.cps.end(), cp) != req.tmpl.cps.end())
                fail(MIEN_ERROR_INVALID_ARGUMENT,
                     fmt::format("the key belongs to an expression action ({}); remove the whole action instead "
                                 "(single keys cannot be removed from expressions)",
                                 req.info.name));
        }
        const ChannelId c = m.cp(cp).channel;
        const int32_t index = m.index_in_channel(cp);
        const auto& list = m.channel(c).cps;
        std::vector<CpId> neighbours;
        if (index > 0) neighbours.push_back(list[static_cast<size_t>(index - 1)]);
        if (index + 1 < static_cast<int32_t>(list.size())) neighbours.push_back(list[static_cast<size_t>(index + 1)]);
        m.clear_changed_channels();
        m.remove_cp(cp);
        std::vector<CpId> alive;
        for (CpId q : neighbours)
            if (m.valid_cp(q)) alive.push_back(q);
        Conflict conflict;
        try {
            settle_around(m, alive, p, conflict);
        } catch (const Error& e) {
            if (e.status() == MIEN_ERROR_CONFLICT) model->conflict = conflict;
            throw;
        }
        return MIEN_OK;
    });
}

MIEN_API mien_status mien_model_changed_channels(const mien_model* model, mien_channel_id* out, int32_t capacity,
                                                 int32_t* out_n) {
    return guarded([&] {
        MIEN_REQUIRE(model, "model is NULL");
        const auto& changed = model->model.changed_channels();
        if (out_n) *out_n = static_cast<int32_t>(changed.size());
        if (out) {
            check_capacity(capacity, changed.size(), "mien_model_changed_channels");
            for (size_t i = 0; i < changed.size(); ++i) out[i] = changed[i];
        }
        return MIEN_OK;
    });
}

MIEN_API mien_status mien_insertion_region(mien_model* model, mien_channel_id channel, double t_from, double t_to,
                                           double* times, double* value_min, double* value_max, int32_t capacity,
                                           int32_t* out_n) {
    return guarded([&] {
        Model& m = model_of(model);
        auto region = insertion_region(m, channel, t_from, t_to);
        if (out_n) *out_n = static_cast<int32_t>(region.size());
        check_capacity(capacity, region.size(), "mien_insertion_region");
        for (size_t i = 0; i < region.size(); ++i) {
            if (times) times[i] = region[i].time;
            if (value_min) value_min[i] = region[i].value.empty() ? 1.0 : region[i].value.lo;
            if (value_max) value_max[i] = region[i].value.empty() ? 0.0 : region[i].value.hi;
        }
        return MIEN_OK;
    });
}

MIEN_API mien_status mien_solve(mien_model* model, int32_t choice, uint64_t seed, mien_edit** out) {
    return mien_solve_keeping(model, choice, seed, 0, 0.0, nullptr, 0, out);
}

MIEN_API mien_status mien_solve_keeping(mien_model* model, int32_t choice, uint64_t seed, uint32_t keep_flags,
                                        double from_time, const mien_cp_id* kept_cps, int32_t n_kept,
                                        mien_edit** out) {
    return guarded([&] {
        MIEN_REQUIRE(out, "out is NULL");
        *out = nullptr;
        Model& m = model_of(model);
        if (choice < MIEN_CHOICE_DEFAULT || choice > MIEN_CHOICE_BEST)
            fail(MIEN_ERROR_INVALID_ARGUMENT, fmt::format("unknown choice {}", choice));
        check_blocking_flags(keep_flags, "keep");
        if (keep_flags & MIEN_BLOCK_KEEP_VIOLATIONS)
            fail(MIEN_ERROR_INVALID_ARGUMENT, "MIEN_BLOCK_KEEP_VIOLATIONS applies to edits, not to a whole-take solution");
        if (keep_flags & MIEN_BLOCK_LOCAL)
            fail(MIEN_ERROR_INVALID_ARGUMENT,
                 "MIEN_BLOCK_LOCAL is measured from the CPs a change sets, and a solution sets none: "
                 "keep the CPs outside the window with `kept` instead");
        if ((keep_flags & MIEN_BLOCK_LEFT_TO_RIGHT) && !std::isfinite(from_time))
            fail(MIEN_ERROR_INVALID_ARGUMENT, "from_time must be a finite frame");
        MIEN_REQUIRE(n_kept >= 0, "n_kept is negative");
        MIEN_REQUIRE(n_kept == 0 || kept_cps, "kept is NULL");
        std::vector<VarId> kept;
        for (int32_t i = 0; i < n_kept; ++i) {
            if (!m.valid_cp(kept_cps[i])) fail(MIEN_ERROR_NOT_FOUND, fmt::format("kept[{}]: no control point with id {}", i, kept_cps[i]));
            kept.push_back(m.cp(kept_cps[i]).time_var);
            kept.push_back(m.cp(kept_cps[i]).value_var);
        }
        for (ChannelId c = 0; c < m.channel_count(); ++c)
            for (CpId id : m.channel(c).cps) {
                const ControlPoint& p = m.cp(id);
                const bool before = (keep_flags & MIEN_BLOCK_LEFT_TO_RIGHT) && m.cp_time(id) < from_time;
                if (before || (keep_flags & MIEN_BLOCK_KEEP_TIMING)) kept.push_back(p.time_var);
                if (before || (keep_flags & MIEN_BLOCK_KEEP_VALUES)) kept.push_back(p.value_var);
            }
        std::sort(kept.begin(), kept.end());
        kept.erase(std::unique(kept.begin(), kept.end()), kept.end());
        Conflict conflict;
        std::unique_ptr<Edit> edit;
        try {
            edit = solve_model(m, static_cast<Choice>(choice), seed, conflict, kept);
        } catch (const Error&) {
            model->conflict = conflict;
            throw;
        }
        auto* handle = new mien_edit;
        handle->owner = model;
        handle->edit = std::move(edit);
        *out = handle;
        return MIEN_OK;
    });
}

MIEN_API mien_status mien_conflict_json(const mien_model* model, const char** out) {
    return guarded([&] {
        MIEN_REQUIRE(model && out, "model or out is NULL");
        const Model& m = model->model;
        const Conflict& c = model->conflict;
        nlohmann::json j;
        j["message"] = c.message;
        j["reason"] = to_string(c.reason);
        j["requirements"] = nlohmann::json::array();
        j["requirement_ids"] = nlohmann::json::array();
        j["details"] = nlohmann::json::array();
        for (size_t i = 0; i < c.requirements.size(); ++i) {
            const RequirementId r = c.requirements[i];
            j["requirement_ids"].push_back(r);
            nlohmann::json keys = nlohmann::json::array();
            if (i < c.bound_cps.size())
                for (CpId id : c.bound_cps[i])
                    if (m.valid_cp(id))
                        keys.push_back({{"cp", id}, {"channel", m.channel(m.cp(id).channel).name},
                                        {"time", m.cp_time(id)}, {"value", m.cp_value(id)}});
            if (m.valid_requirement(r)) {
                const RequirementInfo& info = m.requirement(r).info;
                j["requirements"].push_back(info.name);
                j["details"].push_back({{"id", r}, {"name", info.name}, {"set", info.set},
                                        {"source", to_string(info.source)}, {"origin", info.origin},
                                        {"line", info.line}, {"keys", keys}});
            } else {
                j["requirements"].push_back(m.requirement_label(r));
                j["details"].push_back({{"id", r}, {"name", m.requirement_label(r)}, {"set", ""},
                                        {"source", "built-in"}, {"origin", ""}, {"line", 0}, {"keys", keys}});
            }
        }
        j["cps"] = c.cps;
        j["involves_change"] = c.involves_change;
        const_cast<mien_model*>(model)->out = j.dump();
        *out = model->out.c_str();
        return MIEN_OK;
    });
}

}  // extern "C"
