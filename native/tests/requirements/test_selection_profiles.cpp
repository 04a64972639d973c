// Channel profiles named by requirement files ([profile.<channel>]): what copy and paste map
// values between, and the errors a bad profile table gives.
#include "helpers.hpp"

#include "requirements/clipboard.hpp"

using namespace mien_test;

namespace {

const mien_blocking_policy kLocal{MIEN_BLOCK_LOCAL, 24};

mien_status load(mien_model* m, const std::string& text, const char* origin = "rig.toml") {
    return mien_requirements_load_string(m, text.c_str(), origin);
}

std::string copy(mien_model* m, const std::vector<mien_cp_id>& cps) {
    const char* out = nullptr;
    EXPECT_EQ(mien_selection_copy(m, cps.data(), static_cast<int32_t>(cps.size()), &out), MIEN_OK) << mien_last_error();
    return out ? out : "";
}

std::vector<double> pasted_values(mien_model* m, const std::string& clip, double start, const char* profiles = nullptr) {
    mien_paste_options o;
    mien_paste_options_default(&o);
    o.start = start;
    o.profiles_json = profiles;
    const char* out = nullptr;
    EXPECT_EQ(mien_selection_paste(m, clip.c_str(), &o, &kLocal, &out), MIEN_OK) << mien_last_error();
    std::vector<double> values;
    if (!out) return values;
    const auto result = nlohmann::json::parse(out);
    for (auto id : result["channels"][0]["cps"]) values.push_back(m->model.cp_value(id));
    return values;
}

}  // namespace

TEST(Profiles, ARequirementFileGivesAChannelTheProfilePastesMapTo) {
    ModelPtr source(30);
    const std::string clip = copy(source, set_cps(source, "jawOpen", {0, 5, 10, 15}, {0, 0.5, 1, 0.25}));
    ModelPtr target(30);
    // Left out, the maximum stays the channel's own (1).
    ASSERT_EQ(load(target, "[profile.jawOpen]\nneutral = 0.2\nmin = 0.1\n"), MIEN_OK) << mien_last_error();
    const auto values = pasted_values(target, clip, 100);
    ASSERT_EQ(values.size(), 4u);
    EXPECT_NEAR(values[0], 0.2, 1e-9);  // neutral -> neutral
    EXPECT_NEAR(values[1], 0.6, 1e-9);  // 0.2 + 0.5 * (1 - 0.2)
    EXPECT_NEAR(values[2], 1.0, 1e-9);  // max -> max
    EXPECT_NEAR(values[3], 0.4, 1e-9);
    // A copy from the channel carries the file's profile.
    const auto j = nlohmann::json::parse(copy(target, target->model.channel(channel(target, "jawOpen")).cps));
    EXPECT_EQ(j["channels"][0]["neutral"], 0.2);
    EXPECT_EQ(j["channels"][0]["min"], 0.1);
    EXPECT_EQ(j["channels"][0]["max"], 1.0);
    // An override given with the paste wins over the file's.
    const auto overridden = pasted_values(target, clip, 200, R"({"target": {"jawOpen": [0, 0, 0.5]}})");
    EXPECT_NEAR(overridden[2], 0.5, 1e-9);
    // A file loaded later wins; reloading the first without its table gives the slider back.
    ASSERT_EQ(load(target, "[profile.jaw_open]\nmax = 0.8\n", "later.toml"), MIEN_OK) << mien_last_error();
    EXPECT_NEAR(pasted_values(target, clip, 300)[2], 0.8, 1e-9);
    ASSERT_EQ(load(target, "set = \"rig\"\n"), MIEN_OK);
    ASSERT_EQ(load(target, "set = \"rig\"\n", "later.toml"), MIEN_OK);
    EXPECT_NEAR(pasted_values(target, clip, 400)[1], 0.5, 1e-9);
    ASSERT_TRUE(target->requirements->file_profile(channel(target, "jawOpen")) == std::nullopt);
    EXPECT_TRUE(all_satisfied(target.model()));
}

TEST(Profiles, TheCAbiGivesAChannelsProfile) {
    ModelPtr m(30);
    const mien_channel_id jaw = channel(m, "jawOpen");
    double lo = -1, neutral = -1, hi = -1;
    ASSERT_EQ(mien_channel_profile(m, jaw, &lo, &neutral, &hi), MIEN_OK) << mien_last_error();
    EXPECT_EQ(std::make_tuple(lo, neutral, hi), std::make_tuple(0.0, 0.0, 1.0));  // the slider range and rest
    ASSERT_EQ(load(m, "[profile.jawOpen]\nneutral = 0.2\nmax = 0.8\n"), MIEN_OK) << mien_last_error();
    ASSERT_EQ(mien_channel_profile(m, jaw, &lo, &neutral, &hi), MIEN_OK);
    EXPECT_EQ(std::make_tuple(lo, neutral, hi), std::make_tuple(0.0, 0.2, 0.8));
    EXPECT_EQ(mien_channel_profile(m, jaw, nullptr, &neutral, nullptr), MIEN_OK);
    EXPECT_EQ(mien_channel_profile(m, m->model.channel_count(), &lo, &neutral, &hi), MIEN_ERROR_NOT_FOUND);
    EXPECT_NE(std::string(mien_last_error()).find("no channel with index"), std::string::npos) << mien_last_error();
    EXPECT_EQ(mien_channel_profile(nullptr, jaw, &lo, &neutral, &hi), MIEN_ERROR_INVALID_ARGUMENT);
    EXPECT_EQ(std::make_tuple(lo, neutral, hi), std::make_tuple(0.0, 0.2, 0.8));  // failures write nothing
}

TEST(Profiles, TheProfileIsSavedWithTheState) {
    ModelPtr m(30);
    ASSERT_EQ(load(m, "[profile.eyeBlinkLeft]\nmax = 0.9\n"), MIEN_OK) << mien_last_error();
    const char* state = nullptr;
    ASSERT_EQ(mien_state_json(m, &state), MIEN_OK);
    const std::string saved = state;
    ModelPtr again(30);
    ASSERT_EQ(mien_state_restore(again, saved.c_str()), MIEN_OK) << mien_last_error();
    const auto p = again->requirements->file_profile(channel(again, "eyeBlinkLeft"));
    ASSERT_TRUE(p.has_value());
    EXPECT_EQ(p->max, 0.9);
}

TEST(Profiles, BadTablesNameTheFileLineAndWhatIsWrong) {
    struct Case {
        const char* text;
        mien_status status;
        const char* expected;
    };
    const Case cases[] = {
        {"[profile.jawOpen]\nmin = 0.5\nmax = 0.2\n", MIEN_ERROR_PARSE,
         "rig.toml:1:10: profile 'jawOpen' needs min <= neutral <= max and min < max (min 0.5, neutral 0, max 0.2)"},
        {"[profile.jawOpen]\nneutral = 1.5\n", MIEN_ERROR_PARSE, "rig.toml:1:10: profile 'jawOpen' needs min <= neutral"},
        {"[profile.jawOpen]\nmin = 0.4\nmax = 0.4\nneutral = 0.4\n", MIEN_ERROR_PARSE, "and min < max"},
        {"\n[profile.jawOpen]\nmax = 2\n", MIEN_ERROR_PARSE,
         "rig.toml:2:10: profile 'jawOpen' [0, 2] reaches outside channel 'jawOpen' [0, 1]"},
        {"[profile.jawOpen]\nmax = \"1\"\n", MIEN_ERROR_PARSE, "rig.toml:2:7: 'max' must be a number, not a string"},
        {"[profile.jawOpen]\nmax = nan\n", MIEN_ERROR_PARSE, "rig.toml:2:7: 'max' must be finite"},
        {"[profile.jawOpen]\nmaximum = 1\n", MIEN_ERROR_PARSE,
         "rig.toml:2:1: unknown key 'maximum' in a profile (allowed: min, neutral, max)"},
        {"[profile.jawOpen]\n", MIEN_ERROR_PARSE, "rig.toml:1:10: profile 'jawOpen' sets none of min, neutral and max"},
        {"[profile.jawOpne]\nmax = 1\n", MIEN_ERROR_NOT_FOUND, "rig.toml:1:10: "},
        {"[profile.eyeBlinkLeft]\nmax = 1\n[profile.eyeBlink_L]\nmax = 0.5\n", MIEN_ERROR_PARSE,
         "rig.toml:3:10: channel 'eyeBlinkLeft' has a profile already (line 1)"},
        {"profile = 3\n", MIEN_ERROR_PARSE, "rig.toml:1:11: 'profile' must be a table"},
        {"[profile]\njawOpen = 0.5\n", MIEN_ERROR_PARSE, "rig.toml:2:11: profile 'jawOpen' must be a table"},
    };
    for (const Case& c : cases) {
        ModelPtr m(30);
        ASSERT_EQ(load(m, "[profile.jawOpen]\nmax = 0.5\n", "kept.toml"), MIEN_OK) << mien_last_error();
        EXPECT_EQ(load(m, c.text), c.status) << c.text;
        const std::string msg = mien_last_error();
        EXPECT_NE(msg.find(c.expected), std::string::npos) << "expected '" << c.expected << "' in: " << msg;
        // Nothing of the failing file applies; the other file's profile stands.
        EXPECT_EQ(m->requirements->texts.size(), 1u);
        EXPECT_EQ(m->requirements->file_profile(channel(m, "jawOpen"))->max, 0.5);
    }
}
