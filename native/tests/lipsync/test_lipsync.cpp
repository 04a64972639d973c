// A track becomes storyboard requirements and viseme actions, solved with the rest of the
// face; the check finds missed cues; removing the track removes everything it added.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <random>

#include <fmt/format.h>

#include "files.hpp"
#include "requirements/helpers.hpp"

using ::testing::HasSubstr;
using namespace mien_test;

namespace {

std::string default_mapping() { return source_dir() + "/lipsync/default.toml"; }

// A Rhubarb TSV track of `seconds` of speech: cues of 40-260 ms (some shorter than a frame),
// words separated by pauses, X at the end; the same seed gives the same track.
std::string spoken_line(double seconds, unsigned seed) {
    std::mt19937 rng(seed);
    const char* shapes = "ABCDEFGH";
    std::uniform_int_distribution<int> shape(0, 7), length(4, 26), word(3, 7), pause(15, 45);
    std::string out = "0.00\tX\n";
    double t = 0.30;
    char last = 'X';
    while (t < seconds - 0.6) {
        for (int n = word(rng); n > 0 && t < seconds - 0.6; --n) {
            char s;
            do s = shapes[shape(rng)]; while (s == last);
            out += fmt::format("{:.2f}\t{}\n", t, s);
            last = s;
            t += length(rng) / 100.0;
        }
        out += fmt::format("{:.2f}\tX\n", t);
        last = 'X';
        t += pause(rng) / 100.0;
    }
    out += fmt::format("{:.2f}\tX\n", seconds);
    return out;
}

class Lipsync : public TrackFiles {
protected:
    ModelPtr m{24};
    void SetUp() override {
        TrackFiles::SetUp();
        ASSERT_EQ(mien_expressions_load(m, expressions_dir().c_str()), MIEN_OK) << mien_last_error();
    }
    nlohmann::json call(mien_status (*f)(mien_model*, const char*, const char*, double, const char**),
                        const std::string& track, double start = 0) {
        const char* out = nullptr;
        EXPECT_EQ(f(m, track.c_str(), default_mapping().c_str(), start, &out), MIEN_OK) << mien_last_error();
        return nlohmann::json::parse(out ? out : "{}");
    }
    nlohmann::json insert(const std::string& track, int32_t choice = MIEN_CHOICE_DEFAULT, uint64_t seed = 0,
                          double start = 0) {
        const char* out = nullptr;
        const mien_status st =
            mien_lipsync_insert(m, track.c_str(), default_mapping().c_str(), start, choice, seed, &out);
        EXPECT_EQ(st, MIEN_OK) << mien_last_error();
        return st == MIEN_OK ? nlohmann::json::parse(out) : nlohmann::json{};
    }
    std::vector<double> jaw_keys() {
        std::vector<double> out;
        const mien::Model& model = m.model();
        for (mien::CpId id : model.channel(channel(m, "jawOpen")).cps) {
            out.push_back(model.cp_time(id));
            out.push_back(model.cp_value(id));
        }
        return out;
    }
    size_t violations() {
        const char* out = nullptr;
        EXPECT_EQ(mien_check_json(m, &out), MIEN_OK) << mien_last_error();
        auto j = nlohmann::json::parse(out);
        for (const auto& v : j["violations"]) ADD_FAILURE() << v.dump();
        return j["violations"].size();
    }
};

// Peaks of the inserted visemes in time order, in frames.
std::vector<double> peaks_of(const nlohmann::json& ins) {
    std::vector<double> out;
    for (const auto& c : ins["cues"])
        if (c.contains("peak")) out.push_back(c["peak"].get<double>());
    return out;
}

}  // namespace

TEST_F(Lipsync, ATenSecondLineMeetsEveryRequirementWithoutFlicker) {
    // A blink and a smile already there stay as they are.
    auto blink = set_cps(m, "eyeBlinkLeft", {30, 33, 36}, {0, 1, 0});
    auto smile = set_cps(m, "mouthSmileLeft", {0, 60, 200}, {0, 0.4, 0});
    const std::string track = write("line.tsv", spoken_line(10, 3));
    const auto ins = insert(track);
    ASSERT_FALSE(ins.empty());
    EXPECT_EQ(violations(), 0u);
    const auto peaks = peaks_of(ins);
    ASSERT_GT(peaks.size(), 30u);
    const double hold = ins["hold_frames"].get<double>();
    EXPECT_DOUBLE_EQ(hold, 3);  // 120 ms at 24 fps, on the frame grid
    for (size_t i = 1; i < peaks.size(); ++i) EXPECT_GE(peaks[i] - peaks[i - 1], hold) << i;
    for (size_t i = 0; i < peaks.size(); ++i) {  // never more than 8 changes in a second
        size_t n = 0;
        for (size_t j = i; j < peaks.size() && peaks[j] - peaks[i] < 24; ++j) ++n;
        EXPECT_LE(n, 8u) << "from frame " << peaks[i];
    }
    for (const auto& c : ins["cues"])
        if (c.contains("peak")) {
            EXPECT_GE(c["peak"].get<double>(), c["window"][0].get<double>());
            EXPECT_LE(c["peak"].get<double>(), c["window"][1].get<double>());
        }
    const auto check = call(mien_lipsync_check, track);
    EXPECT_EQ(check["missed"], 0) << check["checked"].dump();
    double t, v;
    ASSERT_EQ(mien_cp_get(m, blink[1], &t, &v), MIEN_OK);
    EXPECT_EQ(t, 33);
    EXPECT_EQ(v, 1);
    ASSERT_EQ(mien_cp_get(m, smile[1], &t, &v), MIEN_OK);
    EXPECT_EQ(t, 60);
}

TEST_F(Lipsync, CuesShorterThanTheHoldAreDroppedAndSaidWhy) {
    const std::string track = write("short.tsv", "0.00\tX\n0.10\tD\n0.20\tB\n0.22\tC\n0.60\tX\n1.20\tX\n");
    const auto plan = call(mien_lipsync_read, track);
    const auto& cues = plan["cues"];
    EXPECT_EQ(cues[1]["status"], "kept");
    EXPECT_EQ(cues[2]["status"], "dropped");
    EXPECT_THAT(cues[2]["reason"].get<std::string>(), HasSubstr("minimum hold (120 ms) of the cue of line 2"));
    EXPECT_EQ(cues[3]["status"], "kept");
    EXPECT_EQ(cues[4]["status"], "rest");
}

TEST_F(Lipsync, ASeedGivesAVariantThatStillMeetsTheTrack) {
    // A variant either fits every cue (and then meets the whole track) or is refused whole,
    // naming the cue; the default always fits this track, and most seeds do.
    const std::string track = write("line.tsv", spoken_line(4, 5));
    const auto d = insert(track);
    ASSERT_FALSE(d.empty());
    const auto jaw_default = jaw_keys();
    const size_t actions_default = json_of(mien_actions_json, m)["actions"].size();
    int fitted = 0;
    for (uint64_t seed = 1; seed <= 6; ++seed) {
        const char* out = nullptr;
        const mien_status st = mien_lipsync_insert(m, track.c_str(), default_mapping().c_str(), 0, MIEN_CHOICE_RANDOM,
                                                   seed, &out);
        if (st != MIEN_OK) {
            EXPECT_EQ(st, MIEN_ERROR_CONFLICT) << mien_last_error();
            EXPECT_THAT(mien_last_error(), HasSubstr("fits the cue at frames"));
            EXPECT_EQ(jaw_keys(), jaw_default);  // nothing changed
            EXPECT_EQ(json_of(mien_actions_json, m)["actions"].size(), actions_default);
            continue;
        }
        ++fitted;
        EXPECT_EQ(violations(), 0u);
        EXPECT_EQ(call(mien_lipsync_check, track)["missed"], 0) << "seed " << seed;
        EXPECT_NE(jaw_keys(), jaw_default) << "seed " << seed;
        ASSERT_EQ(mien_lipsync_insert(m, track.c_str(), default_mapping().c_str(), 0, MIEN_CHOICE_DEFAULT, 0, &out),
                  MIEN_OK);
        EXPECT_EQ(jaw_keys(), jaw_default);  // the default again, exactly
    }
    EXPECT_GE(fitted, 3);
}

TEST_F(Lipsync, RemovingTheTrackRemovesItsActionsAndRequirementsAsOne) {
    set_cps(m, "eyeBlinkLeft", {30, 33, 36}, {0, 1, 0});
    const auto before = constraint_set(m.model());
    const std::string track = write("line.tsv", spoken_line(3, 9));
    const auto ins = insert(track);
    ASSERT_FALSE(ins["actions"].empty());
    auto reqs = json_of(mien_requirements_json, m);
    bool found = false;
    for (const auto& r : reqs["requirements"])
        if (r["set"] == ins["set"]) {
            found = true;
            EXPECT_EQ(r["source"], "storyboard");
        }
    EXPECT_TRUE(found);
    ASSERT_EQ(mien_lipsync_remove(m, ins["origin"].get<std::string>().c_str()), MIEN_OK) << mien_last_error();
    EXPECT_EQ(json_of(mien_actions_json, m)["actions"].size(), 0u);
    EXPECT_EQ(constraint_set(m.model()), before);
    int32_t n = -1;
    ASSERT_EQ(mien_channel_cp_count(m, channel(m, "jawOpen"), &n), MIEN_OK);
    EXPECT_EQ(n, 0);
    EXPECT_EQ(mien_lipsync_remove(m, ins["origin"].get<std::string>().c_str()), MIEN_ERROR_NOT_FOUND);
}

TEST_F(Lipsync, TheCheckNamesTheCuesAnEditMissed) {
    const std::string track = write("line.tsv", "0.00\tX\n0.40\tD\n0.70\tA\n0.90\tX\n1.60\tX\n");
    insert(track);
    EXPECT_EQ(call(mien_lipsync_check, track)["missed"], 0);
    // Flatten the jaw: D is not reached and the closed mouth of A is no longer sealed.
    const mien_channel_id jaw = channel(m, "jawOpen");
    mien::Model& model = m.model();
    for (mien::CpId id : model.channel(jaw).cps) model.assign(model.cp(id).value_var, 0);
    const auto check = call(mien_lipsync_check, track);
    EXPECT_EQ(check["missed"], 2) << check.dump();
    const auto& c = check["checked"];
    EXPECT_EQ(c[0]["line"], 2);
    EXPECT_FALSE(c[0]["met"].get<bool>());
    EXPECT_THAT(c[0]["reason"].get<std::string>(), HasSubstr("jawOpen is 0 to 0 there, not in [0.4, 0.8]"));
    EXPECT_EQ(c[1]["line"], 3);
    EXPECT_THAT(c[1]["reason"].get<std::string>(), HasSubstr("mouthClose and jawOpen - mouthClose each reach their ranges, but not at the same moment"));
}

TEST_F(Lipsync, MappingErrorsNameTheFileAndLine) {
    const std::string map = write("bad.toml", "min_hold = \"3f\"\n");
    const std::string track = write("t.tsv", "0\tX\n1\tX\n");
    const char* out = nullptr;
    EXPECT_EQ(mien_lipsync_read(m, track.c_str(), map.c_str(), 0, &out), MIEN_ERROR_PARSE);
    EXPECT_THAT(mien_last_error(), HasSubstr("bad.toml:1:12: min_hold must be a time in s or ms"));
    const std::string child = write("child.toml", fmt::format("base = \"{}\"\n\n[rhubarb.D]\nexpression = \"viseme_aa\"\n"
                                                              "ranges = [[\"jawOpen\", 0.9, 0.1]]\n",
                                                              default_mapping()));
    EXPECT_EQ(mien_lipsync_read(m, track.c_str(), child.c_str(), 0, &out), MIEN_ERROR_PARSE);
    EXPECT_THAT(mien_last_error(), HasSubstr("child.toml:5:11: the range of jawOpen is reversed"));
    const std::string partial = write("partial.toml", "[rhubarb.X]\nranges = [[\"jawOpen\", 0, 0.1]]\n");
    const std::string with_d = write("d.tsv", "0\tX\n0.5\tD\n1\tX\n");
    EXPECT_EQ(mien_lipsync_read(m, with_d.c_str(), partial.c_str(), 0, &out), MIEN_ERROR_NOT_FOUND);
    EXPECT_THAT(mien_last_error(), HasSubstr("d.tsv:2: the mapping"));
    EXPECT_THAT(mien_last_error(), HasSubstr("has no entry for the rhubarb shape 'D'"));
}

TEST_F(Lipsync, ACharacterFileOverridesTheDefault) {
    const std::string child = write("child.toml", fmt::format("base = \"{}\"\nmin_hold = \"200ms\"\n", default_mapping()));
    const std::string track = write("t.tsv", "0\tX\n0.5\tD\n1\tX\n");
    const char* out = nullptr;
    ASSERT_EQ(mien_lipsync_read(m, track.c_str(), child.c_str(), 0, &out), MIEN_OK) << mien_last_error();
    EXPECT_DOUBLE_EQ(nlohmann::json::parse(out)["hold_frames"].get<double>(), 5);  // 200 ms at 24 fps, rounded up
}
