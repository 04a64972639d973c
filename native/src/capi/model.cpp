// C ABI: models, channels, control points and feasible intervals.
#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <span>

#include "capi/arguments.hpp"
#include "capi/handle.hpp"
#include "core/bindings.hpp"

using namespace mien;

namespace {

Model& model_of(mien_model* m) {
    if (!m) fail(MIEN_ERROR_INVALID_ARGUMENT, "model is NULL");
    return m->model;
}

const Model& model_of(const mien_model* m) {
    if (!m) fail(MIEN_ERROR_INVALID_ARGUMENT, "model is NULL");
    return m->model;
}

}  // namespace

extern "C" {

MIEN_API void mien_model_options_default(mien_model_options* o) {
    if (!o) return;
    ModelOptions d;
    o->time_step = d.time_step;
    o->value_step = d.value_step;
    o->time_min = d.time_min;
    o->time_max = d.time_max;
    o->fps = d.fps;
    o->search_budget = d.search_budget;
}

MIEN_API mien_status mien_model_create(const mien_model_options* options, mien_model** out) {
    return guarded([&] {
        MIEN_REQUIRE(out, "out is NULL");
        *out = nullptr;
        ModelOptions o;
        if (options) {
            o.time_step = options->time_step;
            o.value_step = options->value_step;
            o.time_min = options->time_min;
            o.time_max = options->time_max;
            o.fps = options->fps;
            o.search_budget = options->search_budget;
        }
        *out = new mien_model(o);
        return MIEN_OK;
    });
}

MIEN_API void mien_model_destroy(mien_model* model) { delete model; }

MIEN_API mien_status mien_channel_add(mien_model* model, const char* name, double value_min, double value_max,
                                      double neutral, mien_channel_id* out) {
    return transactional(model, [&] {
        Model& m = model_of(model);
        MIEN_REQUIRE(name, "channel name is NULL");
        ChannelId c = m.add_channel(name, value_min, value_max, neutral);
        if (out) *out = c;
        return MIEN_OK;
    });
}

MIEN_API mien_status mien_channel_count(const mien_model* model, int32_t* out) {
    return guarded([&] {
        MIEN_REQUIRE(out, "out is NULL");
        *out = model_of(model).channel_count();
        return MIEN_OK;
    });
}

MIEN_API mien_status mien_channel_find(const mien_model* model, const char* name, mien_channel_id* out) {
    return guarded([&] {
        MIEN_REQUIRE(name && out, "name or out is NULL");
        auto c = model_of(model).find_channel(name);
        if (!c) fail(MIEN_ERROR_NOT_FOUND, fmt::format("no channel named '{}'", name));
        *out = *c;
        return MIEN_OK;
    });
}

MIEN_API mien_status mien_channel_name(const mien_model* model, mien_channel_id channel, const char** out) {
    return guarded([&] {
        MIEN_REQUIRE(out, "out is NULL");
        const Model& m = model_of(model);
        check_channel(m, channel);
        *out = m.channel(channel).name.c_str();
        return MIEN_OK;
    });
}

MIEN_API mien_status mien_channel_cp_count(const mien_model* model, mien_channel_id channel, int32_t* out) {
    return guarded([&] {
        MIEN_REQUIRE(out, "out is NULL");
        const Model& m = model_of(model);
        check_channel(m, channel);
        *out = static_cast<int32_t>(m.channel(channel).cps.size());
        return MIEN_OK;
    });
}

MIEN_API mien_status mien_channel_get_cps(const mien_model* model, mien_channel_id channel, mien_cp_id* ids,
                                          double* times, double* values, int32_t capacity) {
    return guarded([&] {
        const Model& m = model_of(model);
        check_channel(m, channel);
        const auto& cps = m.channel(channel).cps;
        check_capacity(capacity, cps.size(), "mien_channel_get_cps");
        for (size_t i = 0; i < cps.size(); ++i) {
            if (ids) ids[i] = cps[i];
            if (times) times[i] = m.cp_time(cps[i]);
            if (values) values[i] = m.cp_value(cps[i]);
        }
        return MIEN_OK;
    });
}

MIEN_API mien_status mien_channel_set_cps(mien_model* model, mien_channel_id channel, const double* times,
                                          const double* values, int32_t n, mien_cp_id* out_ids) {
    return transactional(model, [&] {
        Model& m = model_of(model);
        check_channel(m, channel);
        MIEN_REQUIRE(n >= 0, "n is negative");
        MIEN_REQUIRE(n == 0 || (times && values), "times or values is NULL");
        m.clear_changed_channels();
        auto ids = m.set_cps(channel, std::span<const double>(times, static_cast<size_t>(n)),
                             std::span<const double>(values, static_cast<size_t>(n)));
        if (out_ids)
            for (size_t i = 0; i < ids.size(); ++i) out_ids[i] = ids[i];
        return MIEN_OK;
    });
}

MIEN_API mien_status mien_channels_set_keys(mien_model* model, int32_t n_channels, const mien_channel_id* channels,
                                            const float* const* keys, const int32_t* counts, mien_cp_id* out_first_ids) {
    return transactional(model, [&] {
        Model& m = model_of(model);
        MIEN_REQUIRE(n_channels >= 0, "n_channels is negative");
        MIEN_REQUIRE(n_channels == 0 || (channels && keys && counts), "channels, keys or counts is NULL");
        const std::span<const mien_channel_id> given(channels, static_cast<size_t>(n_channels));
        for (size_t i = 0; i < given.size(); ++i) {
            check_channel(m, given[i]);
            MIEN_REQUIRE(counts[i] >= 0, fmt::format("channel '{}': the count of keys is negative", m.channel(given[i]).name));
            MIEN_REQUIRE(counts[i] == 0 || keys[i], fmt::format("channel '{}': its keys are NULL", m.channel(given[i]).name));
            if (std::find(given.begin(), given.begin() + static_cast<std::ptrdiff_t>(i), given[i]) != given.begin() + static_cast<std::ptrdiff_t>(i))
                fail(MIEN_ERROR_INVALID_ARGUMENT, fmt::format("channel '{}' is given twice", m.channel(given[i]).name));
        }
        m.clear_changed_channels();
        std::vector<double> times, values;
        for (size_t i = 0; i < given.size(); ++i) {
            const auto n = static_cast<size_t>(counts[i]);
            times.resize(n);
            values.resize(n);
            for (size_t j = 0; j < n; ++j) {
                times[j] = keys[i][2 * j];
                values[j] = keys[i][2 * j + 1];
            }
            const std::vector<CpId> ids = m.set_cps(given[i], times, values);
            if (out_first_ids) out_first_ids[i] = ids.empty() ? -1 : ids.front();
        }
        return MIEN_OK;
    });
}

MIEN_API mien_status mien_cp_channel(const mien_model* model, mien_cp_id cp, mien_channel_id* out) {
    return guarded([&] {
        MIEN_REQUIRE(out, "out is NULL");
        const Model& m = model_of(model);
        if (!m.valid_cp(cp)) fail(MIEN_ERROR_NOT_FOUND, fmt::format("no control point with id {}", cp));
        *out = m.cp(cp).channel;
        return MIEN_OK;
    });
}

MIEN_API mien_status mien_cp_get(const mien_model* model, mien_cp_id cp, double* time, double* value) {
    return guarded([&] {
        const Model& m = model_of(model);
        if (!m.valid_cp(cp)) fail(MIEN_ERROR_NOT_FOUND, fmt::format("no control point with id {}", cp));
        if (time) *time = m.cp_time(cp);
        if (value) *value = m.cp_value(cp);
        return MIEN_OK;
    });
}

MIEN_API mien_status mien_cp_requirements(const mien_model* model, const mien_cp_id* cps, int32_t n, int32_t which,
                                          mien_requirement_id* out, int32_t capacity, int32_t* out_n) {
    return guarded([&] {
        const Model& m = model_of(model);
        MIEN_REQUIRE(n >= 0 && (cps || n == 0), "cps is NULL or n is negative");
        MIEN_REQUIRE(which == MIEN_BINDING_ANY || which == MIEN_BINDING_VIOLATED,
                     "which must be MIEN_BINDING_ANY or MIEN_BINDING_VIOLATED");
        const auto ids = requirements_binding(m, std::span<const CpId>(cps, static_cast<size_t>(n)),
                                              which == MIEN_BINDING_VIOLATED ? Binding::Violated : Binding::Any);
        if (out_n) *out_n = static_cast<int32_t>(ids.size());
        if (out) {
            check_capacity(capacity, ids.size(), "mien_cp_requirements");
            std::copy(ids.begin(), ids.end(), out);
        }
        return MIEN_OK;
    });
}

MIEN_API mien_status mien_model_propagate(mien_model* model) {
    return guarded([&] {
        Model& m = model_of(model);
        ConstraintId failed = model->feasibility.propagate_all();
        if (failed != kNoConstraint) {
            const Constraint& c = m.constraint(failed);
            fail(MIEN_ERROR_CONFLICT,
                 fmt::format("the requirements have no solution: propagation emptied a domain at {}",
                             m.requirement_label(c.requirement)));
        }
        return MIEN_OK;
    });
}

MIEN_API mien_status mien_channel_get_feasible(const mien_model* model, mien_channel_id channel, double* time_min,
                                               double* time_max, double* value_min, double* value_max,
                                               int32_t capacity) {
    return guarded([&] {
        const Model& m = model_of(model);
        check_channel(m, channel);
        const auto& cps = m.channel(channel).cps;
        check_capacity(capacity, cps.size(), "mien_channel_get_feasible");
        auto& feasibility = const_cast<mien_model*>(model)->feasibility;  // cached, refreshed lazily
        ConstraintId failed = feasibility.refresh();
        if (failed != kNoConstraint)
            fail(MIEN_ERROR_CONFLICT, fmt::format("the requirements have no solution ({})",
                                                  m.requirement_label(m.constraint(failed).requirement)));
        for (size_t i = 0; i < cps.size(); ++i) {
            const ControlPoint& p = m.cp(cps[i]);
            Interval t = feasibility.interval(p.time_var), v = feasibility.interval(p.value_var);
            if (time_min) time_min[i] = t.lo;
            if (time_max) time_max[i] = t.hi;
            if (value_min) value_min[i] = v.lo;
            if (value_max) value_max[i] = v.hi;
        }
        return MIEN_OK;
    });
}

}  // extern "C"
