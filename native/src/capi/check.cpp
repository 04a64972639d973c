// C ABI of the checker: mien_check_json, mien_check_samples, mien_check_curves,
// mien_check_mode.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <set>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "capi/handle.hpp"
#include "check/checker.hpp"
#include "check/curve.hpp"
#include "check/state.hpp"

using mien::guarded;

namespace {

// A channel's between-key samples for the next check; none: the channel has none.
void set_samples(mien_model* model, mien_channel_id channel, mien::CheckSamples samples) {
    if (samples.times.empty())
        model->check->samples.erase(channel);
    else
        model->check->samples[channel] = std::move(samples);
}

}  // namespace

extern "C" {

MIEN_API mien_status mien_check_json(mien_model* model, const char** out) {
    return guarded([&]() -> mien_status {
        MIEN_REQUIRE(model != nullptr, "mien_check_json: model is null");
        MIEN_REQUIRE(out != nullptr, "mien_check_json: out is null");
        mien::CheckReport report = mien::check_model(model->model, model->check.get());
        std::string json = mien::report_json(report);
        model->out = std::move(json);
        // Samples describe the curves as they were when sent; never reuse them for a later check.
        model->check->samples.clear();
        *out = model->out.c_str();
        return MIEN_OK;
    });
}

MIEN_API mien_status mien_check_samples(mien_model* model, mien_channel_id channel, const double* times,
                                        const double* values, int32_t n) {
    return guarded([&]() -> mien_status {
        MIEN_REQUIRE(model != nullptr, "mien_check_samples: model is null");
        if (!model->model.valid_channel(channel))
            mien::fail(MIEN_ERROR_NOT_FOUND, "mien_check_samples: no channel " + std::to_string(channel));
        MIEN_REQUIRE(n >= 0, "mien_check_samples: negative sample count");
        MIEN_REQUIRE(n == 0 || (times != nullptr && values != nullptr), "mien_check_samples: times or values is null");
        mien::CheckSamples samples;
        samples.times.assign(times, times + n);
        samples.values.assign(values, values + n);
        const std::string& name = model->model.channel(channel).name;
        for (int32_t i = 0; i < n; ++i) {
            if (!std::isfinite(times[i]) || !std::isfinite(values[i]))
                mien::fail(MIEN_ERROR_INVALID_ARGUMENT, "mien_check_samples: channel " + name + ": sample " +
                                                            std::to_string(i) + " is not finite");
            if (i > 0 && !(times[i] > times[i - 1]))
                mien::fail(MIEN_ERROR_INVALID_ARGUMENT, "mien_check_samples: channel " + name +
                                                            ": sample times must be strictly increasing (sample " +
                                                            std::to_string(i) + ")");
        }
        set_samples(model, channel, std::move(samples));
        return MIEN_OK;
    });
}

MIEN_API mien_status mien_check_curves(mien_model* model, const mien_check_curve* curves, int32_t count) {
    return guarded([&]() -> mien_status {
        MIEN_REQUIRE(model != nullptr, "mien_check_curves: model is null");
        MIEN_REQUIRE(count >= 0, "mien_check_curves: negative curve count");
        MIEN_REQUIRE(count == 0 || curves != nullptr, "mien_check_curves: curves is null");
        const mien::Model& m = model->model;
        // Everything is validated before any channel's samples change.
        std::vector<std::pair<mien_channel_id, mien::CurveView>> views;
        std::set<mien_channel_id> seen;
        for (int32_t i = 0; i < count; ++i) {
            const mien_check_curve& c = curves[i];
            if (!m.valid_channel(c.channel))
                mien::fail(MIEN_ERROR_NOT_FOUND, fmt::format("mien_check_curves: curve {}: no channel {}", i, c.channel));
            const mien::Channel& ch = m.channel(c.channel);
            const std::string what = fmt::format("mien_check_curves: curve {} (channel '{}')", i, ch.name);
            MIEN_REQUIRE(seen.insert(c.channel).second, what + ": the channel already has a curve in this call");
            MIEN_REQUIRE(c.n >= 0 && c.m >= 0, what + ": negative key or sample count");
            MIEN_REQUIRE(c.n == 0 || c.co != nullptr, what + ": co is null");
            MIEN_REQUIRE(c.m == 0 || c.samples != nullptr, what + ": samples is null with m > 0");
            MIEN_REQUIRE((c.handle_left == nullptr) == (c.handle_right == nullptr),
                         what + ": handle_left and handle_right must both be given or both be null");
            const auto n = static_cast<size_t>(c.n);
            if (n != ch.cps.size())
                mien::fail(MIEN_ERROR_INVALID_ARGUMENT,
                           fmt::format("{}: {} keys, but the channel has {} CPs", what, n, ch.cps.size()));
            mien::CurveView v;
            v.co = {c.co, 2 * n};
            if (c.handle_left) v.handle_left = {c.handle_left, 2 * n};
            if (c.handle_right) v.handle_right = {c.handle_right, 2 * n};
            if (c.interpolation) v.interpolation = {c.interpolation, n};
            v.samples = {c.samples, 2 * static_cast<size_t>(c.m)};
            mien::validate_curve(v, what);
            // The curve must be the one the CPs were set from (to the stored floats' precision).
            for (size_t k = 0; k < n; ++k) {
                const double t = m.cp_time(ch.cps[k]), y = m.cp_value(ch.cps[k]);
                auto near = [](double a, double b) { return std::fabs(a - b) <= 1e-6 * std::max(1.0, std::fabs(b)); };
                if (!near(v.co[2 * k], t) || !near(v.co[2 * k + 1], y))
                    mien::fail(MIEN_ERROR_INVALID_ARGUMENT,
                               fmt::format("{}: key {} is ({}, {}), but the channel's CP {} is ({}, {}): send the curve "
                                           "the channel's CPs were set from",
                                           what, k, v.co[2 * k], v.co[2 * k + 1], k, t, y));
            }
            views.emplace_back(c.channel, v);
        }
        std::vector<std::pair<mien_channel_id, mien::CheckSamples>> computed;
        computed.reserve(views.size());
        for (const auto& [channel, view] : views) computed.emplace_back(channel, mien::curve_samples(view));
        for (auto& [channel, samples] : computed) set_samples(model, channel, std::move(samples));
        return MIEN_OK;
    });
}

MIEN_API mien_status mien_check_mode(mien_model* model, int32_t on) {
    return guarded([&]() -> mien_status {
        MIEN_REQUIRE(model != nullptr, "mien_check_mode: model is null");
        model->model.set_auto_align(on == 0);
        return MIEN_OK;
    });
}

}  // extern "C"
