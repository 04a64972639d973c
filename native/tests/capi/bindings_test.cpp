// mien_cp_requirements and MIEN_BLOCK_KEEP_VIOLATIONS through the C ABI, with requirements
// loaded from text the way the add-on loads them.
#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "mien/mien.h"

namespace {

const char* kJaw = R"(set = "face"
source = "physical"

[[requirement]]
name = "jaw-limit"
scope = "channel"
channel = "jawOpen"
constraint = "v in [0, 0.7]"

[[requirement]]
name = "jaw-speed"
scope = "channel"
channel = "jawOpen"
constraint = "(v1 - v0) / (t1 - t0) in [-0.8, 0.8]"
)";

struct Jaw {
    Jaw() {
        mien_model_options options;
        mien_model_options_default(&options);
        EXPECT_EQ(mien_model_create(&options, &m), MIEN_OK);
        EXPECT_EQ(mien_channel_add(m, "jawOpen", 0, 1, 0, &jaw), MIEN_OK) << mien_last_error();
        std::vector<double> t, v;
        for (int f = 1; f <= 41; ++f) {
            t.push_back(f);
            v.push_back(f >= 13 && f <= 31 ? 0.9 : 0.3);  // a captured peak over the limit
        }
        cps.resize(t.size());
        EXPECT_EQ(mien_channel_set_cps(m, jaw, t.data(), v.data(), static_cast<int32_t>(t.size()), cps.data()),
                  MIEN_OK);
        EXPECT_EQ(mien_requirements_load_string(m, kJaw, "jaw.toml"), MIEN_OK) << mien_last_error();
        const char* out = nullptr;
        EXPECT_EQ(mien_requirements_json(m, &out), MIEN_OK);
        const nlohmann::json doc = nlohmann::json::parse(out);
        for (const auto& r : doc["requirements"])
            ids[r["name"].get<std::string>()] = r["id"].get<mien_requirement_id>();
    }
    ~Jaw() { mien_model_destroy(m); }
    std::vector<mien_requirement_id> binding(std::vector<mien_cp_id> of, int32_t which) {
        int32_t n = -1;
        EXPECT_EQ(mien_cp_requirements(m, of.data(), static_cast<int32_t>(of.size()), which, nullptr, 0, &n), MIEN_OK)
            << mien_last_error();
        std::vector<mien_requirement_id> out(static_cast<size_t>(std::max(n, 0)));
        EXPECT_EQ(mien_cp_requirements(m, of.data(), static_cast<int32_t>(of.size()), which, out.data(), n, &n),
                  MIEN_OK);
        return out;
    }
    mien_model* m = nullptr;
    mien_channel_id jaw = -1;
    std::vector<mien_cp_id> cps;
    std::map<std::string, mien_requirement_id> ids;
};

TEST(CpRequirements, ListsWhatBindsAKeyAndWhatItBreaks) {
    Jaw j;
    const auto limit = j.ids.at("jaw-limit"), speed = j.ids.at("jaw-speed");
    EXPECT_EQ(j.binding({j.cps[0]}, MIEN_BINDING_ANY), (std::vector<mien_requirement_id>{limit, speed}));
    EXPECT_TRUE(j.binding({j.cps[0]}, MIEN_BINDING_VIOLATED).empty());
    EXPECT_EQ(j.binding({j.cps[20]}, MIEN_BINDING_VIOLATED), (std::vector<mien_requirement_id>{limit}));
    EXPECT_EQ(j.binding({j.cps[20], j.cps[0], j.cps[20]}, MIEN_BINDING_ANY),
              (std::vector<mien_requirement_id>{limit, speed}));
    ASSERT_EQ(mien_set_posed(j.m, "face", 0), MIEN_OK);
    EXPECT_TRUE(j.binding({j.cps[20]}, MIEN_BINDING_ANY).empty());  // withdrawn: nothing binds
}

TEST(CpRequirements, BadArgumentsAreRefusedWithAMessage) {
    Jaw j;
    int32_t n = 0;
    mien_requirement_id out[1];
    const mien_cp_id unknown[] = {999999};
    EXPECT_EQ(mien_cp_requirements(j.m, unknown, 1, MIEN_BINDING_ANY, nullptr, 0, &n), MIEN_ERROR_NOT_FOUND);
    EXPECT_NE(std::string(mien_last_error()).find("999999"), std::string::npos);
    EXPECT_EQ(mien_cp_requirements(j.m, j.cps.data(), 1, 7, nullptr, 0, &n), MIEN_ERROR_INVALID_ARGUMENT);
    EXPECT_EQ(mien_cp_requirements(j.m, nullptr, 1, MIEN_BINDING_ANY, nullptr, 0, &n), MIEN_ERROR_INVALID_ARGUMENT);
    EXPECT_EQ(mien_cp_requirements(j.m, j.cps.data(), 1, MIEN_BINDING_ANY, out, 1, &n), MIEN_ERROR_BUFFER_TOO_SMALL);
    EXPECT_EQ(n, 2);
    EXPECT_EQ(mien_cp_requirements(nullptr, j.cps.data(), 1, MIEN_BINDING_ANY, nullptr, 0, &n),
              MIEN_ERROR_INVALID_ARGUMENT);
}

TEST(KeepViolationsFlag, ADragNextToACapturedPeakLeavesThePeakWithTheFlagOnly) {
    for (const bool keep : {false, true}) {
        Jaw j;
        mien_blocking_policy policy{MIEN_BLOCK_LOCAL | MIEN_BLOCK_KEEP_TIMING | (keep ? MIEN_BLOCK_KEEP_VIOLATIONS : 0u),
                                    24};
        const mien_cp_id grabbed[] = {j.cps[8]};
        const double t[] = {9}, v[] = {0.35};
        ASSERT_EQ(mien_change(j.m, grabbed, t, v, 1, &policy), MIEN_OK) << mien_last_error();
        double time = 0, value = 0;
        ASSERT_EQ(mien_cp_get(j.m, j.cps[20], &time, &value), MIEN_OK);
        EXPECT_NEAR(value, keep ? 0.9 : 0.7, 1e-9) << "keep violations " << keep;
    }
}

TEST(KeepViolationsFlag, UnknownFlagsAreStillRefused) {
    Jaw j;
    mien_blocking_policy policy{1u << 9, 24};
    mien_edit* edit = nullptr;
    const mien_cp_id grabbed[] = {j.cps[8]};
    EXPECT_EQ(mien_drag_begin(j.m, grabbed, 1, &policy, &edit), MIEN_ERROR_INVALID_ARGUMENT);
    EXPECT_EQ(edit, nullptr);
}

}  // namespace
