// What requirement files say to the checker: the take-wide max_gap, and constraints that are
// undefined for every animation (a divisor that is always 0), which are errors in the file.
#include <gtest/gtest.h>

#include <string>

#include "capi/handle.hpp"
#include "mien/mien.h"
#include "requirements/state.hpp"

namespace mien {
namespace {

struct Model30 {
    mien_model* m = nullptr;
    Model30() {
        mien_model_options o;
        mien_model_options_default(&o);
        o.fps = 30;
        EXPECT_EQ(mien_model_create(&o, &m), MIEN_OK);
        mien_channel_id id = 0;
        EXPECT_EQ(mien_channel_add(m, "JawOpen", 0, 1, 0, &id), MIEN_OK);
    }
    ~Model30() { mien_model_destroy(m); }
    std::string load_error(const std::string& text) {
        if (mien_requirements_load_string(m, text.c_str(), "r.toml") == MIEN_OK) return "";
        return mien_last_error();
    }
};

std::string req(const std::string& constraint) {
    return "[[requirement]]\nname = \"x\"\nconstraint = \"" + constraint + "\"\n";
}

TEST(CheckRequirements, DivisionByZeroIsAParseError) {
    Model30 model;
    const std::string why = "division by zero: this divisor is 0 whatever the keys, so the constraint is undefined everywhere";
    // The column is the divisor's (its operator when it is a difference or product).
    EXPECT_EQ(model.load_error(req("v / 0 <= 1")), "r.toml:3:19: " + why + " (in \"v / 0 <= 1\")");
    EXPECT_EQ(model.load_error(req("(v1 - v0) / (t1 - t1) in [-1, 1]")),
              "r.toml:3:31: " + why + " (in \"(v1 - v0) / (t1 - t1) in [-1, 1]\")");
    EXPECT_EQ(model.load_error(req("v / (2 * (t - t)) <= 1")), "r.toml:3:22: " + why + " (in \"v / (2 * (t - t)) <= 1\")");
    EXPECT_EQ(model.load_error(req("v / (1 - 1) <= 1")), "r.toml:3:22: " + why + " (in \"v / (1 - 1) <= 1\")");
    // Divisors that can be 0 for some keys only are fine: the checker reports those keys.
    EXPECT_EQ(model.load_error(req("(v1 - v0) / (t1 - t0) in [-1, 1]")), "");
    EXPECT_EQ(model.load_error("[[requirement]]\nname = \"y\"\nconstraint = \"v / (v - 0.5) <= 4\"\n"), "");
    EXPECT_EQ(model.load_error("[[requirement]]\nname = \"z\"\nconstraint = \"v / 2 <= 0.4\"\n"), "");
}

TEST(CheckRequirements, MaxGapIsReadInFrames) {
    Model30 model;
    EXPECT_EQ(model.load_error("max_gap = \"250ms\"\n" + req("v <= 1")), "");
    ASSERT_EQ(model.m->requirements->texts.size(), 1u);
    EXPECT_DOUBLE_EQ(model.m->requirements->texts[0].max_gap.value(), 7.5);
    EXPECT_EQ(model.m->requirements->texts[0].max_gap_line, 1);
    EXPECT_EQ(model.load_error("max_gap = \"0s\"\n"), "r.toml:1:11: 'max_gap' must be a positive time, such as \"100ms\"");
    EXPECT_EQ(model.load_error("max_gap = \"3/s\"\n"), "r.toml:1:11: 'max_gap' must be a time (s, ms or f), not a rate");
}

}  // namespace
}  // namespace mien
