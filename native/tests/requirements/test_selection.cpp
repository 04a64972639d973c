// Editing operations on selections (paper 3.6): the bilinear value map, copy and paste between
// channels of other names and profiles as a constrained change, scaling a selection under its
// requirements (an expression's own included), and repetition with its spacing a requirement.
#include "helpers.hpp"

#include <array>
#include <cmath>

#include "core/value_map.hpp"

using namespace mien_test;
using mien::ChannelProfile;
using mien::map_value;

namespace {

const mien_blocking_policy kLocal{MIEN_BLOCK_LOCAL, 24};

// Every channel's keys, for "nothing changed" comparisons.
std::vector<std::vector<std::pair<double, double>>> keys_of(mien_model* m) {
    std::vector<std::vector<std::pair<double, double>>> out;
    for (mien::ChannelId c = 0; c < m->model.channel_count(); ++c) {
        out.emplace_back();
        for (auto id : m->model.channel(c).cps) out.back().emplace_back(m->model.cp_time(id), m->model.cp_value(id));
    }
    return out;
}

std::string copy(mien_model* m, const std::vector<mien_cp_id>& cps) {
    const char* out = nullptr;
    EXPECT_EQ(mien_selection_copy(m, cps.data(), static_cast<int32_t>(cps.size()), &out), MIEN_OK) << mien_last_error();
    return out ? out : "";
}

mien_status paste(mien_model* m, const std::string& clip, double start, nlohmann::json* result = nullptr,
                  uint32_t flags = MIEN_PASTE_OVERWRITE_RANGE, double duration = 0,
                  const std::vector<mien_channel_id>& targets = {}, const char* profiles = nullptr) {
    mien_paste_options o;
    mien_paste_options_default(&o);
    o.start = start;
    o.duration = duration;
    o.flags = flags;
    o.targets = targets.data();
    o.n_targets = static_cast<int32_t>(targets.size());
    o.profiles_json = profiles;
    const char* out = nullptr;
    mien_status st = mien_selection_paste(m, clip.c_str(), &o, &kLocal, &out);
    if (st == MIEN_OK && result) *result = nlohmann::json::parse(out);
    return st;
}

// A model with the demo head's spellings (eyeBlink_L, mouthSmile_R, ...) and other ranges.
struct RigModel : ModelPtr {
    explicit RigModel(double fps, double blink_max, double smile_max) : ModelPtr(fps, false) {
        mien_channel_id id;
        for (auto [name, max] : {std::pair{"eyeBlink_L", blink_max}, {"eyeBlink_R", blink_max},
                                 {"mouthSmile_L", smile_max}, {"mouthSmile_R", smile_max}, {"jaw_open", 1.0}})
            EXPECT_EQ(mien_channel_add(m, name, 0, max, 0, &id), MIEN_OK) << mien_last_error();
    }
};

std::vector<mien_cp_id> action_cps(mien_model* m, int64_t id) {
    auto cps = m->requirements->find_action(id)->cps;
    return {cps.begin(), cps.end()};
}

int64_t insert(mien_model* m, const char* expression, double start) {
    int64_t id = -1;
    EXPECT_EQ(mien_expression_insert(m, expression, start, MIEN_CHOICE_DEFAULT, 0, 1.0, &kLocal, &id), MIEN_OK)
        << mien_last_error();
    return id;
}

}  // namespace

TEST(ValueMap, NeutralMinAndMaxCorrespondExactly) {
    const ChannelProfile from{-0.3, 0.1, 0.7}, to{0, 0.25, 2};
    EXPECT_EQ(map_value(from, to, from.neutral), to.neutral);
    EXPECT_EQ(map_value(from, to, from.min), to.min);
    EXPECT_EQ(map_value(from, to, from.max), to.max);
    EXPECT_DOUBLE_EQ(map_value(from, to, 0.4), 0.25 + 0.3 * (1.75 / 0.6));  // linear on the upper side
    EXPECT_DOUBLE_EQ(map_value(from, to, -0.1), 0.25 - 0.2 * (0.25 / 0.4));  // and on the lower one
}

TEST(ValueMap, MonotoneBetweenTheEnds) {
    const ChannelProfile from{-1, 0.2, 1}, to{-0.5, -0.4, 3};
    double last = -INFINITY;
    for (int i = 0; i <= 2000; ++i) {
        const double v = -1 + i * 0.001;
        const double w = map_value(from, to, v);
        EXPECT_GE(w, last) << "at " << v;
        EXPECT_GE(w, to.min);
        EXPECT_LE(w, to.max);
        last = w;
    }
}

TEST(ValueMap, NeutralAtTheMinimum) {
    // Shape keys rest at their minimum: only the upper side exists.
    const ChannelProfile from{0, 0, 1}, to{0, 0, 2.5};
    EXPECT_EQ(map_value(from, to, 0), 0);
    EXPECT_EQ(map_value(from, to, 1), 2.5);
    EXPECT_DOUBLE_EQ(map_value(from, to, 0.4), 1.0);
    // Into a channel whose neutral is inside its range: the rest lands on the rest.
    const ChannelProfile mid{-1, 0.5, 1};
    EXPECT_EQ(map_value(from, mid, 0), 0.5);
    EXPECT_DOUBLE_EQ(map_value(from, mid, 0.5), 0.75);
    // And back: the lower side of `mid` has no room in `from` (width 0 there), it goes to rest.
    EXPECT_EQ(map_value(mid, from, -0.5), 0);
    EXPECT_EQ(map_value(mid, from, 1), 1);
    EXPECT_THROW(mien::check_profile({0, 1, 0.5}, "x"), mien::Error);
}

TEST(Paste, ABlinkAndASmileGoToOtherNamesAndRangesAndBack) {
    ModelPtr head(24);  // ARKit names, 0..1
    ASSERT_EQ(mien_expressions_load(head, expressions_dir().c_str()), MIEN_OK) << mien_last_error();
    int64_t blink = insert(head, "blink", 10), smile = insert(head, "smile", 30);
    auto cps = action_cps(head, blink);
    auto more = action_cps(head, smile);
    cps.insert(cps.end(), more.begin(), more.end());
    const std::string clip = copy(head, cps);
    auto j = nlohmann::json::parse(clip);
    EXPECT_EQ(j["channels"].size(), 4u);
    EXPECT_EQ(j["actions"].size(), 2u);

    // Other spellings, blink range 0..2 (factor 2), smile 0..0.5, another frame rate.
    RigModel rig(48, 2.0, 0.5);
    ASSERT_EQ(mien_expressions_load(rig, expressions_dir().c_str()), MIEN_OK);
    nlohmann::json r;
    ASSERT_EQ(paste(rig, clip, 100, &r), MIEN_OK) << mien_last_error();
    EXPECT_EQ(r["actions"].size(), 2u) << r.dump();
    EXPECT_DOUBLE_EQ(r["time_scale"].get<double>(), 2.0);  // 24 -> 48 fps
    std::map<std::string, std::string> to;
    for (const auto& c : r["channels"]) to[c["from"]] = c["to"];
    EXPECT_EQ(to["eyeBlinkLeft"], "eyeBlink_L");
    EXPECT_EQ(to["mouthSmileRight"], "mouthSmile_R");
    EXPECT_TRUE(all_satisfied(rig.model()));
    // Values: bilinear (here one stretch above neutral 0); times: the clip's first key at 100.
    const auto& head_l = head.model().channel(channel(head, "eyeBlinkLeft")).cps;
    const auto& rig_l = rig.model().channel(channel(rig, "eyeBlink_L")).cps;
    ASSERT_EQ(rig_l.size(), head_l.size());
    for (size_t i = 0; i < rig_l.size(); ++i) {
        EXPECT_NEAR(rig.model().cp_value(rig_l[i]), 2 * head.model().cp_value(head_l[i]), 1e-4);
        EXPECT_DOUBLE_EQ(rig.model().cp_time(rig_l[i]), 100 + 2 * (head.model().cp_time(head_l[i]) - 10));
    }
    for (int64_t id : r["actions"]) {
        const auto* a = rig->requirements->find_action(id);
        ASSERT_NE(a, nullptr);
        EXPECT_TRUE(satisfied(rig.model(), a->requirement));
        EXPECT_DOUBLE_EQ(a->intensity, a->expression == "blink" ? 2.0 : 0.5);
    }

    // And back: the values and times of the original, the actions at their intensities.
    std::vector<mien_cp_id> pasted;
    for (const auto& c : r["channels"])
        for (auto id : c["cps"]) pasted.push_back(id);
    const std::string back = copy(rig, pasted);
    ModelPtr again(24);
    ASSERT_EQ(mien_expressions_load(again, expressions_dir().c_str()), MIEN_OK);
    nlohmann::json r2;
    ASSERT_EQ(paste(again, back, 10, &r2), MIEN_OK) << mien_last_error();
    EXPECT_EQ(r2["actions"].size(), 2u);
    for (const char* name : {"eyeBlinkLeft", "eyeBlinkRight", "mouthSmileLeft", "mouthSmileRight"}) {
        const auto& a = head.model().channel(channel(head, name)).cps;
        const auto& b = again.model().channel(channel(again, name)).cps;
        ASSERT_EQ(a.size(), b.size()) << name;
        for (size_t i = 0; i < a.size(); ++i) {
            EXPECT_DOUBLE_EQ(again.model().cp_time(b[i]), head.model().cp_time(a[i])) << name;
            EXPECT_NEAR(again.model().cp_value(b[i]), head.model().cp_value(a[i]), 1e-4) << name;
        }
    }
    for (int64_t id : r2["actions"]) EXPECT_DOUBLE_EQ(again->requirements->find_action(id)->intensity, 1.0);
}

TEST(Paste, UnpairableChannelsAreRefusedListingBothSides) {
    ModelPtr a(30);
    auto cps = set_cps(a, "jawOpen", {0, 5, 10}, {0, 0.5, 0});
    auto more = set_cps(a, "cheekPuff", {0, 6}, {0, 0.3});
    cps.insert(cps.end(), more.begin(), more.end());
    const std::string clip = copy(a, cps);
    ModelPtr b(30, false);
    mien_channel_id x, y, z;
    ASSERT_EQ(mien_channel_add(b, "Key 1", 0, 1, 0, &x), MIEN_OK);
    ASSERT_EQ(mien_channel_add(b, "Key 2", 0, 1, 0, &y), MIEN_OK);
    ASSERT_EQ(mien_channel_add(b, "Key 3", 0, 1, 0, &z), MIEN_OK);
    const auto before = keys_of(b);
    EXPECT_EQ(paste(b, clip, 0, nullptr, MIEN_PASTE_OVERWRITE_RANGE, 0, {x, y, z}), MIEN_ERROR_NOT_FOUND);
    const std::string msg = mien_last_error();
    for (const char* n : {"jawOpen", "cheekPuff", "Key 1", "Key 3", "clip 2", "targets 3"})
        EXPECT_NE(msg.find(n), std::string::npos) << n << " in: " << msg;
    EXPECT_EQ(keys_of(b), before);
    // As many targets as clip channels: paired in order (the channels come in model order).
    nlohmann::json r;
    ASSERT_EQ(paste(b, clip, 0, &r, MIEN_PASTE_OVERWRITE_RANGE, 0, {z, x}), MIEN_OK) << mien_last_error();
    EXPECT_EQ(r["channels"][0]["to"], "Key 3");
    EXPECT_EQ(b.model().channel(z).cps.size(), 3u);  // jawOpen comes first in the ARKit order
    EXPECT_EQ(b.model().channel(x).cps.size(), 2u);
    EXPECT_EQ(paste(b, clip, 0, nullptr, MIEN_PASTE_PAIR_IN_ORDER, 0, {x}), MIEN_ERROR_INVALID_ARGUMENT);
}

TEST(Paste, RepairedUnderTheTargetsRequirementsOrRefusedExactly) {
    ModelPtr a(30);
    ASSERT_EQ(mien_expressions_load(a, expressions_dir().c_str()), MIEN_OK);
    const std::string clip = copy(a, action_cps(a, insert(a, "blink", 10)));
    const char* lid = "[[requirement]]\nname = \"lid-limit\"\nscope = \"channel\"\nchannels = [\"eyeBlinkLeft\", "
                      "\"eyeBlinkRight\"]\nconstraint = \"v <= 0.6\"\n";
    // Plain keys: the pasted peak breaks the target's limit and is repaired down to it.
    ModelPtr b(30);
    ASSERT_EQ(mien_requirements_load_string(b, lid, "lid.toml"), MIEN_OK) << mien_last_error();
    set_cps(b, "eyeBlinkLeft", {0, 40}, {0, 0});
    nlohmann::json r;
    ASSERT_EQ(paste(b, clip, 20, &r, MIEN_PASTE_OVERWRITE_RANGE | MIEN_PASTE_PLAIN), MIEN_OK) << mien_last_error();
    EXPECT_TRUE(all_satisfied(b.model()));
    double peak = 0;
    for (auto id : b.model().channel(channel(b, "eyeBlinkLeft")).cps) peak = std::max(peak, b.model().cp_value(id));
    EXPECT_NEAR(peak, 0.6, 1e-9);
    EXPECT_EQ(b.model().channel(channel(b, "eyeBlinkLeft")).cps.size(), 6u);  // 0 and 40 kept around the 4 pasted
    // With the blink's own constraints (lid closed at least 0.75) the paste cannot hold.
    ModelPtr c(30);
    ASSERT_EQ(mien_expressions_load(c, expressions_dir().c_str()), MIEN_OK);
    ASSERT_EQ(mien_requirements_load_string(c, lid, "lid.toml"), MIEN_OK);
    set_cps(c, "eyeBlinkLeft", {0, 40}, {0, 0});
    const auto before = keys_of(c);
    const auto constraints = constraint_set(c.model());
    ASSERT_EQ(paste(c, clip, 20), MIEN_ERROR_CONFLICT);
    EXPECT_NE(std::string(mien_last_error()).find("the paste at frame 20 cannot be made valid"), std::string::npos)
        << mien_last_error();
    EXPECT_EQ(keys_of(c), before);
    EXPECT_EQ(constraint_set(c.model()), constraints);
    EXPECT_TRUE(c->requirements->actions.empty());
    auto conflict = json_of(mien_conflict_json, c);
    EXPECT_NE(conflict["requirements"].dump().find("lid-limit"), std::string::npos) << conflict.dump();
    // The pasted action's own requirement is gone with the refused paste; the message names it.
    EXPECT_NE(conflict["message"].get<std::string>().find("blink #1"), std::string::npos) << conflict.dump();
}

TEST(Paste, OverwritesTheRangeButNotAnExpressionsKeys) {
    ModelPtr a(30);
    const std::string clip = copy(a, set_cps(a, "jawOpen", {0, 4, 8}, {0, 0.4, 0}));
    ModelPtr b(30);
    set_cps(b, "jawOpen", {0, 10, 11, 12, 13, 14, 30}, {0, 0.1, 0.1, 0.1, 0.1, 0.1, 0});
    ASSERT_EQ(paste(b, clip, 10), MIEN_OK) << mien_last_error();
    std::vector<double> times;
    for (auto id : b.model().channel(channel(b, "jawOpen")).cps) times.push_back(b.model().cp_time(id));
    EXPECT_EQ(times, (std::vector<double>{0, 10, 14, 18, 30}));
    // Mixing instead: only the key on a pasted frame is replaced.
    ModelPtr c(30);
    set_cps(c, "jawOpen", {0, 10, 11, 30}, {0, 0.1, 0.1, 0});
    ASSERT_EQ(paste(c, clip, 10, nullptr, 0), MIEN_OK) << mien_last_error();
    EXPECT_EQ(c.model().channel(channel(c, "jawOpen")).cps.size(), 6u);  // 0, 10 (pasted), 11, 14, 18, 30
    // A key of an expression action in the way: refused, nothing changed.
    ModelPtr d(30);
    ASSERT_EQ(mien_expressions_load(d, expressions_dir().c_str()), MIEN_OK);
    insert(d, "blink", 10);
    const std::string blinkclip = copy(a, set_cps(a, "eyeBlinkLeft", {0, 20}, {0, 0}));
    const auto before = keys_of(d);
    EXPECT_EQ(paste(d, blinkclip, 5), MIEN_ERROR_INVALID_ARGUMENT);
    EXPECT_NE(std::string(mien_last_error()).find("blink #1"), std::string::npos) << mien_last_error();
    EXPECT_EQ(keys_of(d), before);
}

TEST(Paste, RescalesToADurationAndTakesProfileOverrides) {
    ModelPtr a(30);
    const std::string clip = copy(a, set_cps(a, "jawOpen", {5, 10, 25}, {0, 0.5, 0.2}));
    ModelPtr b(30);
    nlohmann::json r;
    ASSERT_EQ(paste(b, clip, 100, &r, MIEN_PASTE_OVERWRITE_RANGE, 40, {}, R"({"target": {"jawOpen": [0, 0, 0.5]}})"),
              MIEN_OK)
        << mien_last_error();
    EXPECT_DOUBLE_EQ(r["time_scale"].get<double>(), 2.0);
    std::vector<std::pair<double, double>> got;
    for (auto id : b.model().channel(channel(b, "jawOpen")).cps) got.emplace_back(b.model().cp_time(id), b.model().cp_value(id));
    ASSERT_EQ(got.size(), 3u);
    EXPECT_EQ(got[0], (std::pair<double, double>{100, 0}));
    EXPECT_DOUBLE_EQ(got[1].first, 110);
    EXPECT_NEAR(got[1].second, 0.25, 1e-12);
    EXPECT_DOUBLE_EQ(got[2].first, 140);
    EXPECT_NEAR(got[2].second, 0.1, 1e-12);
    // A profile reaching outside the channel's range, a malformed clip: clear errors, no change.
    const auto before = keys_of(b);
    EXPECT_EQ(paste(b, clip, 0, nullptr, MIEN_PASTE_OVERWRITE_RANGE, 0, {}, R"({"target": {"jawOpen": [0, 0, 2]}})"),
              MIEN_ERROR_INVALID_ARGUMENT);
    EXPECT_NE(std::string(mien_last_error()).find("outside the channel's range"), std::string::npos);
    EXPECT_EQ(paste(b, "{\"mien_clip\": 1, \"fps\": 30, \"channels\": [{\"name\": \"jawOpen\"}]}", 0),
              MIEN_ERROR_PARSE);
    EXPECT_NE(std::string(mien_last_error()).find("channels[0].min"), std::string::npos) << mien_last_error();
    EXPECT_EQ(paste(b, "not json", 0), MIEN_ERROR_PARSE);
    auto bad = nlohmann::json::parse(clip);
    bad["actions"] = nlohmann::json::parse(R"([{"expression": "x", "intensity": 1, "keys": [[0, 1e20]]}])");
    EXPECT_EQ(paste(b, bad.dump(), 0), MIEN_ERROR_PARSE);
    EXPECT_NE(std::string(mien_last_error()).find("actions[0].keys[0][1] must be a whole number"), std::string::npos)
        << mien_last_error();
    bad["actions"][0]["keys"] = nlohmann::json::parse("[[0, 7]]");
    EXPECT_EQ(paste(b, bad.dump(), 0), MIEN_ERROR_INVALID_ARGUMENT);  // the clip has no key 7
    EXPECT_NE(std::string(mien_last_error()).find("names key [0, 7]"), std::string::npos) << mien_last_error();
    EXPECT_EQ(paste(b, clip, 0, nullptr, MIEN_PASTE_OVERWRITE_RANGE, 0.5), MIEN_ERROR_INVALID_ARGUMENT);
    EXPECT_NE(std::string(mien_last_error()).find("would land on frame"), std::string::npos);
    EXPECT_EQ(keys_of(b), before);
}

namespace {

mien_status scale(mien_model* m, const std::vector<mien_cp_id>& cps, double tf, double tp, double vf, uint32_t flags,
                  double* reached = nullptr, double vp = 0) {
    mien_scale s{tf, tp, vf, vp, flags};
    return mien_selection_scale(m, cps.data(), static_cast<int32_t>(cps.size()), &s, &kLocal, reached);
}

std::array<double, 4> range(mien_model* m, const std::vector<mien_cp_id>& cps, double pivot, uint32_t flags) {
    mien_scale s{1, pivot, 1, 0, flags};
    std::array<double, 4> r{};
    EXPECT_EQ(mien_selection_scale_range(m, cps.data(), static_cast<int32_t>(cps.size()), &s, &kLocal, 16, r.data()),
              MIEN_OK)
        << mien_last_error();
    return r;
}

double span_of(mien_model* m, const std::vector<mien_cp_id>& cps) {
    double lo = INFINITY, hi = -INFINITY;
    for (auto id : cps) lo = std::min(lo, m->model.cp_time(id)), hi = std::max(hi, m->model.cp_time(id));
    return hi - lo;
}

// The expression library loaded, then blinks repeated every 60-180 frames over [from, to].
nlohmann::json repeat_blinks(mien_model* m, double from, double to, int32_t choice, uint64_t seed) {
    EXPECT_EQ(mien_expressions_load(m, expressions_dir().c_str()), MIEN_OK) << mien_last_error();
    const char* out = nullptr;
    EXPECT_EQ(mien_expression_repeat(m, "blink", from, to, 60, 180, choice, seed, 1.0, 0, &kLocal, &out), MIEN_OK)
        << mien_last_error();
    return nlohmann::json::parse(out ? out : "{}");
}

}  // namespace

TEST(Scale, PlainKeysScaleAroundTheirPivots) {
    ModelPtr m(30);
    auto cps = set_cps(m, "jawOpen", {0, 10, 20}, {0, 0.5, 0.1});
    ASSERT_EQ(scale(m, cps, 2, 0, 0.5, 0), MIEN_OK) << mien_last_error();
    std::vector<std::pair<double, double>> got;
    for (auto id : cps) got.emplace_back(m.model().cp_time(id), m.model().cp_value(id));
    EXPECT_EQ(got, (std::vector<std::pair<double, double>>{{0, 0}, {20, 0.25}, {40, 0.05}}));
    // The first key would go to 0.05 - 3 * 0.05, below the channel's range.
    const auto unscaled = keys_of(m);
    EXPECT_EQ(scale(m, cps, 0.5, 40, 3, 0, nullptr, 0.05), MIEN_ERROR_CONFLICT);
    EXPECT_NE(std::string(mien_last_error()).find("cannot go to frame 20, value -0.1"), std::string::npos)
        << mien_last_error();
    EXPECT_EQ(keys_of(m), unscaled);
    ASSERT_EQ(scale(m, cps, 0.5, 40, 2, MIEN_SCALE_VALUE_AROUND_NEUTRAL), MIEN_OK) << mien_last_error();
    EXPECT_DOUBLE_EQ(m.model().cp_time(cps[0]), 20);
    EXPECT_NEAR(m.model().cp_value(cps[1]), 0.5, 1e-12);
    EXPECT_NEAR(m.model().cp_value(cps[2]), 0.1, 1e-12);
    const auto before = keys_of(m);
    EXPECT_EQ(scale(m, cps, 0, 0, 1, 0), MIEN_ERROR_INVALID_ARGUMENT);
    EXPECT_EQ(scale(m, cps, 1, 0, 1, 1u << 7), MIEN_ERROR_INVALID_ARGUMENT);
    EXPECT_EQ(keys_of(m), before);
}

TEST(Scale, AStretchedSmileKeepsItsExpressionConstraints) {
    ModelPtr m(30);
    ASSERT_EQ(mien_expressions_load(m, expressions_dir().c_str()), MIEN_OK);
    const int64_t smile = insert(m, "smile", 10);
    const auto cps = action_cps(m, smile);
    const auto requirement = m->requirements->find_action(smile)->requirement;
    const double span = span_of(m, cps);
    // Uniformly, 1.6 times longer breaks the release and relaxation limits: refused, no change.
    const auto before = keys_of(m);
    EXPECT_EQ(scale(m, cps, 1.6, 10, 1, 0), MIEN_ERROR_CONFLICT);
    EXPECT_EQ(keys_of(m), before);
    auto conflict = json_of(mien_conflict_json, m);
    EXPECT_NE(conflict["requirements"].dump().find("smile #1"), std::string::npos) << conflict.dump();
    // The feasible range of a uniform stretch, and of one that lets the inner keys find their places.
    const auto uniform = range(m, cps, 10, 0), fit = range(m, cps, 10, MIEN_SCALE_FIT);
    EXPECT_GT(uniform[1], 1.0);
    EXPECT_LT(uniform[1], 1.6);
    EXPECT_GE(fit[1], 1.6);
    EXPECT_LT(fit[1], 1.75);  // the smile lasts at most 1 s (30 frames) of its 18
    EXPECT_LT(uniform[0], 1.0);
    EXPECT_EQ(keys_of(m), before);
    // Stopping at the boundary: as far as it goes, valid.
    double reached = 0;
    ASSERT_EQ(scale(m, cps, 1.6, 10, 1, MIEN_SCALE_STOP_AT_BOUNDARY, &reached), MIEN_OK) << mien_last_error();
    EXPECT_GT(reached, 0.0);
    EXPECT_LT(reached, 1.0);
    EXPECT_NEAR(1 + 0.6 * reached, uniform[1], 0.03);
    EXPECT_TRUE(satisfied(m.model(), requirement));
    EXPECT_TRUE(all_satisfied(m.model()));
    // Fit: the ends go exactly to 1.6 x, the onset stays within the expression's limits.
    ModelPtr f(30);
    ASSERT_EQ(mien_expressions_load(f, expressions_dir().c_str()), MIEN_OK);
    const auto fcps = action_cps(f, insert(f, "smile", 10));
    ASSERT_EQ(scale(f, fcps, 1.6, 10, 1, MIEN_SCALE_FIT), MIEN_OK) << mien_last_error();
    EXPECT_NEAR(span_of(f, fcps), std::round(1.6 * span), 0.5);
    EXPECT_TRUE(all_satisfied(f.model()));
    const double onset = f.model().cp_time(fcps[1]) - f.model().cp_time(fcps[0]);  // R2 - R1
    EXPECT_LE(onset, 9.0);  // 300 ms at 30 fps
    EXPECT_GE(onset, 1.5);
}

TEST(Scale, ValueFactorsStopAtTheExpressionsValueLimits) {
    ModelPtr m(30);
    ASSERT_EQ(mien_expressions_load(m, expressions_dir().c_str()), MIEN_OK);
    const auto cps = action_cps(m, insert(m, "blink", 10));
    const auto r = range(m, cps, 10, MIEN_SCALE_VALUE_AROUND_NEUTRAL);
    EXPECT_NEAR(r[3], 1.0 / 0.9, 0.005);   // the lid's peak 0.9 may reach 1
    EXPECT_NEAR(r[2], 0.75 / 0.9, 0.005);  // and must stay at 0.75 or more
    double reached = 0;
    ASSERT_EQ(scale(m, cps, 1, 10, 2, MIEN_SCALE_VALUE_AROUND_NEUTRAL | MIEN_SCALE_STOP_AT_BOUNDARY, &reached), MIEN_OK);
    EXPECT_NEAR(1 + reached, r[3], 0.005);
    EXPECT_TRUE(all_satisfied(m.model()));
}

TEST(Repeat, BlinksAreSpacedAndTheSpacingIsARequirement) {
    ModelPtr m(30);
    const auto r = repeat_blinks(m, 0, 900, MIEN_CHOICE_RANDOM, 7);
    const auto& actions = r["actions"];
    ASSERT_GE(actions.size(), 6u);
    ASSERT_LE(actions.size(), 16u);
    EXPECT_EQ(r["spacing"].size(), actions.size() - 1);
    std::set<uint64_t> seeds;
    std::set<double> gaps;
    for (size_t i = 0; i < actions.size(); ++i) {
        const auto* a = m->requirements->find_action(actions[i]);
        seeds.insert(a->seed);
        if (i > 0) {
            const double gap = r["starts"][i].get<double>() - r["starts"][i - 1].get<double>();
            EXPECT_GE(gap, 60);
            EXPECT_LE(gap, 180);
            gaps.insert(gap);
            EXPECT_TRUE(satisfied(m.model(), r["spacing"][i - 1].get<int64_t>()));
        }
    }
    EXPECT_EQ(seeds.size(), actions.size());
    EXPECT_GT(gaps.size(), 1u);  // random intervals, not one
    EXPECT_TRUE(all_satisfied(m.model()));
    // The same seed, the same track.
    ModelPtr again(30);
    EXPECT_EQ(repeat_blinks(again, 0, 900, MIEN_CHOICE_RANDOM, 7)["starts"], r["starts"]);
    EXPECT_EQ(keys_of(again), keys_of(m));

    // Moving the second blink 30 frames after the first: with the first one held, the spacing
    // stops it 60 frames after; with everything free, the first one moves away.
    ModelPtr copy(30);
    repeat_blinks(copy, 0, 900, MIEN_CHOICE_RANDOM, 7);
    mien_cp_id first_key = action_cps(m, actions[1])[0];
    const double start = r["starts"][0].get<double>(), target = start + 30;
    const mien_blocking_policy held{MIEN_BLOCK_LEFT_TO_RIGHT, 0}, free{0, 0};
    double value = m.model().cp_value(first_key);
    ASSERT_EQ(mien_change(m, &first_key, &target, &value, 1, &held), MIEN_OK) << mien_last_error();
    EXPECT_DOUBLE_EQ(m.model().cp_time(first_key), start + 60);
    EXPECT_TRUE(all_satisfied(m.model()));
    ASSERT_EQ(mien_change(copy, &first_key, &target, &value, 1, &free), MIEN_OK) << mien_last_error();
    EXPECT_DOUBLE_EQ(copy.model().cp_time(first_key), target);
    EXPECT_TRUE(all_satisfied(copy.model()));
    EXPECT_LE(copy.model().cp_time(action_cps(copy, actions[0])[0]), target - 60);
}

TEST(Repeat, DefaultIntervalsAndBadArguments) {
    ModelPtr m(30);
    EXPECT_EQ(repeat_blinks(m, 10, 610, MIEN_CHOICE_DEFAULT, 0)["starts"],
              nlohmann::json::parse("[10, 130, 250, 370, 490, 610]"));
    const char* out = nullptr;
    const auto before = keys_of(m);
    EXPECT_EQ(mien_expression_repeat(m, "blink", 0, 100, 50, 40, MIEN_CHOICE_DEFAULT, 0, 1.0, 0, &kLocal, &out),
              MIEN_ERROR_INVALID_ARGUMENT);
    EXPECT_EQ(mien_expression_repeat(m, "nope", 0, 100, 50, 60, MIEN_CHOICE_DEFAULT, 0, 1.0, 0, &kLocal, &out),
              MIEN_ERROR_NOT_FOUND);
    EXPECT_NE(std::string(mien_last_error()).find("occurrence 1 of 'nope'"), std::string::npos) << mien_last_error();
    // Occurrences on top of blinks already there: refused as a whole.
    EXPECT_EQ(mien_expression_repeat(m, "blink", 700, 1000, 5, 5, MIEN_CHOICE_DEFAULT, 0, 1.0, 0, &kLocal, &out),
              MIEN_ERROR_CONFLICT);
    EXPECT_EQ(keys_of(m), before);
    EXPECT_EQ(m->requirements->actions.size(), 6u);
}

TEST(Scale, APreviewStartsFromTheStateBeforeItAndEndsExactly) {
    ModelPtr m(30);
    auto cps = set_cps(m, "jawOpen", {10, 20, 30}, {0, 0.5, 0.1});
    set_cps(m, "cheekPuff", {0, 100}, {0.2, 0.3});
    ASSERT_EQ(mien_requirements_load_string(m, "[[requirement]]\nname = \"gap\"\nconstraint = \"t1 - t0 >= 4f\"\n", "gap.toml"),
              MIEN_OK);
    const auto before = keys_of(m);
    auto preview = [&](double tf, double* reached = nullptr) {
        mien_scale s{tf, 10, 1, 0, 0};
        return mien_selection_scale_preview(m, cps.data(), static_cast<int32_t>(cps.size()), &s, &kLocal, reached);
    };
    double reached = 0;
    ASSERT_EQ(preview(2, &reached), MIEN_OK) << mien_last_error();
    EXPECT_EQ(reached, 1);
    EXPECT_DOUBLE_EQ(m.model().cp_time(cps[2]), 50);
    ASSERT_EQ(preview(1.5), MIEN_OK) << mien_last_error();  // from the original, not from x2
    EXPECT_DOUBLE_EQ(m.model().cp_time(cps[1]), 25);
    EXPECT_DOUBLE_EQ(m.model().cp_time(cps[2]), 40);
    ASSERT_EQ(preview(0.1, &reached), MIEN_OK) << mien_last_error();  // 1 frame apart: stops at 4
    EXPECT_LT(reached, 1);
    EXPECT_GE(m.model().cp_time(cps[1]) - m.model().cp_time(cps[0]), 4);
    EXPECT_TRUE(all_satisfied(m.model()));
    ASSERT_EQ(mien_selection_scale_preview_end(m, 0), MIEN_OK);
    EXPECT_EQ(keys_of(m), before);
    EXPECT_EQ(mien_selection_scale_preview_end(m, 0), MIEN_ERROR_INVALID_ARGUMENT);
    ASSERT_EQ(preview(2), MIEN_OK);
    ASSERT_EQ(mien_selection_scale_preview_end(m, 1), MIEN_OK);
    EXPECT_DOUBLE_EQ(m.model().cp_time(cps[2]), 50);
    EXPECT_EQ(mien_selection_scale_preview(m, cps.data(), 3, nullptr, &kLocal, nullptr), MIEN_ERROR_INVALID_ARGUMENT);
}

TEST(Repeat, OccurrencesReplaceTheKeysOfACaptureKeyedOnEveryFrame) {
    ModelPtr m(30);
    std::vector<double> times, values;
    for (int f = 0; f <= 400; ++f) times.push_back(f), values.push_back(0.1 + 0.05 * std::sin(f * 0.1));
    set_cps(m, "eyeBlinkLeft", times, values);
    set_cps(m, "eyeBlinkRight", times, values);
    ASSERT_EQ(mien_expressions_load(m, expressions_dir().c_str()), MIEN_OK) << mien_last_error();
    const auto before = keys_of(m);
    const char* out = nullptr;
    EXPECT_EQ(mien_expression_repeat(m, "blink", 20, 380, 60, 180, MIEN_CHOICE_RANDOM, 3, 1.0, 0, &kLocal, &out),
              MIEN_ERROR_CONFLICT);
    EXPECT_NE(std::string(mien_last_error()).find("already has a key"), std::string::npos) << mien_last_error();
    EXPECT_EQ(keys_of(m), before);
    ASSERT_EQ(mien_expression_repeat(m, "blink", 20, 380, 60, 180, MIEN_CHOICE_RANDOM, 3, 1.0, MIEN_REPEAT_REPLACE_KEYS,
                                     &kLocal, &out),
              MIEN_OK)
        << mien_last_error();
    const auto r = nlohmann::json::parse(out);
    ASSERT_GE(r["actions"].size(), 2u);
    EXPECT_TRUE(all_satisfied(m.model()));
    // Inside each occurrence's span only its own keys; far from every occurrence the capture.
    std::set<mien_cp_id> own;
    std::vector<std::pair<double, double>> spans;
    for (int64_t id : r["actions"]) {
        const auto cps = action_cps(m, id);
        own.insert(cps.begin(), cps.end());
        double lo = INFINITY, hi = -INFINITY;
        for (auto cp : cps) lo = std::min(lo, m->model.cp_time(cp)), hi = std::max(hi, m->model.cp_time(cp));
        spans.emplace_back(lo, hi);
    }
    size_t untouched = 0;
    for (const char* name : {"eyeBlinkLeft", "eyeBlinkRight"}) {
        for (auto cp : m->model.channel(channel(m, name)).cps) {
            const double t = m->model.cp_time(cp);
            bool near = false;
            for (auto [lo, hi] : spans) {
                if (t > lo && t < hi) EXPECT_TRUE(own.count(cp)) << name << " keeps a key at " << t;
                near = near || (t > lo - 30 && t < hi + 30);
            }
            if (!near && !own.count(cp)) {
                EXPECT_DOUBLE_EQ(m->model.cp_value(cp), values[static_cast<size_t>(t)]) << name << " at " << t;
                ++untouched;
            }
        }
    }
    EXPECT_GT(untouched, 200u);
    // Keys of an expression action in the way still refuse it.
    const auto after = keys_of(m);
    EXPECT_EQ(mien_expression_repeat(m, "blink", r["starts"][0].get<double>(), r["starts"][0].get<double>(), 60, 180,
                                     MIEN_CHOICE_DEFAULT, 0, 1.0, MIEN_REPEAT_REPLACE_KEYS, &kLocal, &out),
              MIEN_ERROR_INVALID_ARGUMENT);
    EXPECT_NE(std::string(mien_last_error()).find("belongs to the expression action"), std::string::npos)
        << mien_last_error();
    EXPECT_EQ(keys_of(m), after);
}
