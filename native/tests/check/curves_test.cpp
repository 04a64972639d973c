// mien_check_curves: the between-key check from a channel's keys, handles and interpolation
// modes in one call, through the C ABI as the add-on and mien-check call it.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "check/bezier.hpp"
#include "mien/mien.h"

namespace {

const char* kJawRange = R"(set = "r"
source = "physical"
[[requirement]]
name = "jaw range"
scope = "channel"
channel = "jawOpen"
constraint = "v in [0, 0.95]"
)";

// A channel's F-curve in the host's arrays.
struct Curve {
    std::vector<double> co, left, right, samples;
    std::vector<int32_t> interp;
    mien_check_curve view(mien_channel_id channel) const {
        return {channel,
                static_cast<int32_t>(co.size() / 2),
                co.data(),
                left.empty() ? nullptr : left.data(),
                right.empty() ? nullptr : right.data(),
                interp.empty() ? nullptr : interp.data(),
                static_cast<int32_t>(samples.size() / 2),
                samples.empty() ? nullptr : samples.data()};
    }
    std::vector<double> times() const {
        std::vector<double> out;
        for (size_t i = 0; i < co.size(); i += 2) out.push_back(co[i]);
        return out;
    }
    std::vector<double> values() const {
        std::vector<double> out;
        for (size_t i = 1; i < co.size(); i += 2) out.push_back(co[i]);
        return out;
    }
};

// JawOpen keys 0 @1, 0.9 @11, 0.9 @21, 0 @31, Bezier with free handles: between 11 and 21 the
// curve rises to about 1.1 (unequal handles), between 21 and 31 the right handle of 21 is
// longer than its segment (Blender shortens it); the first segment is LINEAR.
Curve overshoot() {
    Curve c;
    c.co = {1, 0, 11, 0.9, 21, 0.9, 31, 0};
    c.left = {0, 0, 9, 0.9, 19.5, 1.2, 30, 0};
    c.right = {2, 0, 13, 1.25, 45, 1.8, 32, 0};
    c.interp = {MIEN_INTERP_LINEAR, MIEN_INTERP_BEZIER, MIEN_INTERP_BEZIER, MIEN_INTERP_BEZIER};
    return c;
}

mien::BezierSegment segment(const Curve& c, size_t k) {
    return {c.co[2 * k],       c.co[2 * k + 1],       c.right[2 * k], c.right[2 * k + 1],
            c.left[2 * k + 2], c.left[2 * k + 3],     c.co[2 * k + 2], c.co[2 * k + 3]};
}

struct Model {
    Model() {
        mien_model_options options;
        mien_model_options_default(&options);
        EXPECT_EQ(mien_model_create(&options, &m), MIEN_OK);
        EXPECT_EQ(mien_check_mode(m, 1), MIEN_OK);
    }
    ~Model() { mien_model_destroy(m); }
    mien_channel_id channel(const char* name, const Curve& c) {
        mien_channel_id id = -1;
        EXPECT_EQ(mien_channel_add(m, name, 0, 1, 0, &id), MIEN_OK) << mien_last_error();
        auto t = c.times(), v = c.values();
        EXPECT_EQ(mien_channel_set_cps(m, id, t.data(), v.data(), static_cast<int32_t>(t.size()), nullptr), MIEN_OK)
            << mien_last_error();
        return id;
    }
    nlohmann::json check() {
        const char* out = nullptr;
        EXPECT_EQ(mien_check_json(m, &out), MIEN_OK) << mien_last_error();
        return nlohmann::json::parse(out ? out : "{}");
    }
    mien_model* m = nullptr;
};

TEST(CheckCurves, BezierPeaksAreExactInTheReport) {
    Model model;
    Curve c = overshoot();
    mien_channel_id jaw = model.channel("JawOpen", c);
    ASSERT_EQ(mien_requirements_load_string(model.m, kJawRange, "curves_test.toml"), MIEN_OK) << mien_last_error();
    mien_check_curve view = c.view(jaw);
    ASSERT_EQ(mien_check_curves(model.m, &view, 1), MIEN_OK) << mien_last_error();
    nlohmann::json j = model.check();
    const auto& vs = j["violations"];
    ASSERT_EQ(vs.size(), 3u) << j.dump(1);
    // 11-21 leaves the jaw's range and the slider's, 21-31 only the jaw's; 1-11 is LINEAR.
    EXPECT_EQ(vs[0]["requirement"], "jaw range");
    EXPECT_EQ(vs[1]["requirement"], "slider range");
    EXPECT_EQ(vs[2]["requirement"], "jaw range");
    for (const auto& v : vs) {
        EXPECT_EQ(v["kind"], "between_keys");
        EXPECT_EQ(v["channels"], nlohmann::json::array({"JawOpen"}));
        // The peak is the top of the curve: a scan every 5e-5 frame finds nothing higher
        // (by more than the scan's own step), and the curve passes through it.
        const double a = v["between"][0], b = v["between"][1];
        const mien::BezierSegment g = segment(c, a == 11 ? 1 : 2);
        double top = -1, top_t = 0;
        for (int i = 1; i < 200000; ++i) {
            double t = a + (b - a) * i / 200000.0;
            double y = mien::bezier_value(g, t);
            if (y > top) top = y, top_t = t;
        }
        const double peak = v["measured"], frame = v["frames"][0];
        EXPECT_GE(peak, top - 1e-12) << a;
        EXPECT_LE(peak, top + 1e-9) << a;
        EXPECT_NEAR(frame, top_t, 1e-4) << a;
        EXPECT_NEAR(mien::bezier_value(g, frame), peak, 1e-9) << a;
    }
    EXPECT_GT(vs[0]["measured"].get<double>(), 1.0);
    EXPECT_NE(vs[0]["frames"][0].get<double>(), 16.0);  // unequal handles: not the middle
    EXPECT_EQ(j["samples"], 2);                        // one extreme in each Bezier hump
}

TEST(CheckCurves, HostSamplesAndBezierExtremesMergeByFrame) {
    Model model;
    Curve c = overshoot();
    c.interp[0] = 5;  // an easing mode on 1-11: the host sends its values
    c.samples = {3, 0.2, 6, 0.97, 9, 0.6};
    mien_channel_id jaw = model.channel("JawOpen", c);
    ASSERT_EQ(mien_requirements_load_string(model.m, kJawRange, "curves_test.toml"), MIEN_OK);
    mien_check_curve view = c.view(jaw);
    ASSERT_EQ(mien_check_curves(model.m, &view, 1), MIEN_OK) << mien_last_error();
    nlohmann::json j = model.check();
    EXPECT_EQ(j["samples"], 3 + 2);
    ASSERT_EQ(j["violations"].size(), 4u) << j.dump(1);
    EXPECT_EQ(j["violations"][0]["frames"], nlohmann::json::array({6.0}));
    EXPECT_EQ(j["violations"][0]["measured"], 0.97);
    EXPECT_EQ(j["violations"][0]["between"], nlohmann::json::array({1.0, 11.0}));
}

TEST(CheckCurves, NoInterpolationMeansSamplesOnlyAndNothingRemovesThem) {
    Model model;
    Curve c = overshoot();
    mien_channel_id jaw = model.channel("JawOpen", c);
    ASSERT_EQ(mien_requirements_load_string(model.m, kJawRange, "curves_test.toml"), MIEN_OK);
    // F-modified curve: no segment is evaluated natively, only the host's samples count.
    Curve modified = c;
    modified.interp.clear();
    modified.samples = {15, 0.99};
    mien_check_curve view = modified.view(jaw);
    ASSERT_EQ(mien_check_curves(model.m, &view, 1), MIEN_OK) << mien_last_error();
    nlohmann::json j = model.check();
    EXPECT_EQ(j["samples"], 1);
    ASSERT_EQ(j["violations"].size(), 1u) << j.dump(1);
    EXPECT_EQ(j["violations"][0]["measured"], 0.99);
    // LINEAR everywhere: no extreme, no sample; a previous call's samples are removed.
    ASSERT_EQ(mien_check_samples(model.m, jaw, std::vector<double>{15}.data(), std::vector<double>{0.99}.data(), 1), MIEN_OK);
    Curve linear = c;
    linear.interp.assign(4, MIEN_INTERP_LINEAR);
    linear.left.clear();
    linear.right.clear();
    view = linear.view(jaw);
    ASSERT_EQ(mien_check_curves(model.m, &view, 1), MIEN_OK) << mien_last_error();
    j = model.check();
    EXPECT_EQ(j["samples"], 0);
    EXPECT_TRUE(j["violations"].empty()) << j.dump(1);
}

TEST(CheckCurves, SeveralChannelsInOneCall) {
    Model model;
    Curve c = overshoot();
    mien_channel_id jaw = model.channel("JawOpen", c);
    mien_channel_id smile = model.channel("MouthSmileLeft", c);
    std::vector<mien_check_curve> views = {c.view(jaw), c.view(smile)};
    ASSERT_EQ(mien_check_curves(model.m, views.data(), 2), MIEN_OK) << mien_last_error();
    nlohmann::json j = model.check();
    EXPECT_EQ(j["samples"], 4);
    ASSERT_EQ(j["violations"].size(), 2u) << j.dump(1);  // the slider range [0, 1], once per channel
    EXPECT_EQ(j["violations"][0]["channels"], nlohmann::json::array({"JawOpen"}));
    EXPECT_EQ(j["violations"][1]["channels"], nlohmann::json::array({"MouthSmileLeft"}));
    EXPECT_EQ(mien_check_curves(model.m, nullptr, 0), MIEN_OK);
}

TEST(CheckCurves, BadInputIsRejectedWithAMessageAndChangesNothing) {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    const double inf = std::numeric_limits<double>::infinity();
    struct Case {
        const char* what;
        std::function<void(Curve&, mien_check_curve&)> spoil;
        mien_status status;
        std::string message;  // expected in mien_last_error()
    };
    const std::string jaw = "mien_check_curves: curve 1 (channel 'JawOpen'): ";
    std::vector<Case> cases = {
        {"NaN frame", [&](Curve& c, mien_check_curve&) { c.co[4] = nan; }, MIEN_ERROR_INVALID_ARGUMENT,
         jaw + "key 2: its frame is not a finite number (nan)"},
        {"infinite handle", [&](Curve& c, mien_check_curve&) { c.left[5] = inf; }, MIEN_ERROR_INVALID_ARGUMENT,
         jaw + "key 2: the value of its left handle is not a finite number (inf)"},
        {"unsorted keys", [&](Curve& c, mien_check_curve&) { c.co[4] = 9; }, MIEN_ERROR_INVALID_ARGUMENT,
         jaw + "key 2 at frame 9 is not after key 1 at frame 11: keys must be in time order"},
        {"too few keys", [&](Curve&, mien_check_curve& v) { v.n = 3; }, MIEN_ERROR_INVALID_ARGUMENT,
         jaw + "3 keys, but the channel has 4 CPs"},
        {"another curve", [&](Curve& c, mien_check_curve&) { c.co[3] = 0.8; }, MIEN_ERROR_INVALID_ARGUMENT,
         jaw + "key 1 is (11, 0.8), but the channel's CP 1 is (11, 0.9): send the curve the channel's CPs were set from"},
        {"negative count", [&](Curve&, mien_check_curve& v) { v.m = -1; }, MIEN_ERROR_INVALID_ARGUMENT,
         jaw + "negative key or sample count"},
        {"null co", [&](Curve&, mien_check_curve& v) { v.co = nullptr; }, MIEN_ERROR_INVALID_ARGUMENT, jaw + "co is null"},
        {"Bezier without handles",
         [&](Curve&, mien_check_curve& v) { v.handle_left = v.handle_right = nullptr; }, MIEN_ERROR_INVALID_ARGUMENT,
         jaw + "it has Bezier segments but no handles"},
        {"one handle array", [&](Curve&, mien_check_curve& v) { v.handle_left = nullptr; }, MIEN_ERROR_INVALID_ARGUMENT,
         jaw + "handle_left and handle_right must both be given or both be null"},
        {"negative interpolation", [&](Curve& c, mien_check_curve&) { c.interp[2] = -1; }, MIEN_ERROR_INVALID_ARGUMENT,
         jaw + "key 2: interpolation -1 is not one of Blender's"},
        {"right handle backwards", [&](Curve& c, mien_check_curve&) { c.right[2] = 10; }, MIEN_ERROR_INVALID_ARGUMENT,
         jaw + "key 1: its right handle at frame 10 is before the key at frame 11"},
        {"left handle beyond its key", [&](Curve& c, mien_check_curve&) { c.left[4] = 22; }, MIEN_ERROR_INVALID_ARGUMENT,
         jaw + "key 2: its left handle at frame 22 is after the key at frame 21"},
        {"unsorted samples", [&](Curve& c, mien_check_curve& v) { c.samples = {5, 0.1, 5, 0.2}; v.m = 2; v.samples = c.samples.data(); },
         MIEN_ERROR_INVALID_ARGUMENT, jaw + "sample 1 at frame 5 is not after sample 0 at frame 5"},
        {"NaN sample", [&](Curve& c, mien_check_curve& v) { c.samples = {5, nan}; v.m = 1; v.samples = c.samples.data(); },
         MIEN_ERROR_INVALID_ARGUMENT, jaw + "sample 0: its value is not a finite number (nan)"},
        {"samples null", [&](Curve&, mien_check_curve& v) { v.m = 2; v.samples = nullptr; }, MIEN_ERROR_INVALID_ARGUMENT,
         jaw + "samples is null with m > 0"},
        {"unknown channel", [&](Curve&, mien_check_curve& v) { v.channel = 9; }, MIEN_ERROR_NOT_FOUND,
         "mien_check_curves: curve 1: no channel 9"},
        {"channel twice", [&](Curve&, mien_check_curve& v) { v.channel = 0; }, MIEN_ERROR_INVALID_ARGUMENT,
         "mien_check_curves: curve 1 (channel 'MouthSmileLeft'): the channel already has a curve in this call"},
    };
    for (const Case& k : cases) {
        Model model;
        Curve good = overshoot();
        mien_channel_id smile = model.channel("MouthSmileLeft", good);
        mien_channel_id jaw_id = model.channel("JawOpen", good);
        // Samples sent before: a failed call must leave them as they were.
        std::vector<double> t = {16}, v = {0.5};
        ASSERT_EQ(mien_check_samples(model.m, jaw_id, t.data(), v.data(), 1), MIEN_OK);
        Curve bad = overshoot();
        std::vector<mien_check_curve> views = {good.view(smile), bad.view(jaw_id)};
        k.spoil(bad, views[1]);
        if (views[1].co != nullptr) views[1].co = bad.co.data();
        EXPECT_EQ(mien_check_curves(model.m, views.data(), 2), k.status) << k.what;
        EXPECT_NE(std::string(mien_last_error()).find(k.message), std::string::npos)
            << k.what << ": " << mien_last_error() << "\n  expected: " << k.message;
        nlohmann::json j = model.check();
        EXPECT_EQ(j["samples"], 1) << k.what << ": the call changed the samples";
    }
    Model model;
    EXPECT_EQ(mien_check_curves(nullptr, nullptr, 0), MIEN_ERROR_INVALID_ARGUMENT);
    EXPECT_EQ(mien_check_curves(model.m, nullptr, 1), MIEN_ERROR_INVALID_ARGUMENT);
    EXPECT_STREQ(mien_last_error(), "mien_check_curves: curves is null");
    EXPECT_EQ(mien_check_curves(model.m, nullptr, -1), MIEN_ERROR_INVALID_ARGUMENT);
}

}  // namespace
