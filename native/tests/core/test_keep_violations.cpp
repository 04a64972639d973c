// Repairing what an edit breaks, not what was broken before it (MIEN_BLOCK_KEEP_VIOLATIONS),
// and listing the requirements that bind keys (requirements_binding).
#include <gtest/gtest.h>

#include <cmath>

#include "core/bindings.hpp"
#include "core/edit.hpp"
#include "core/error.hpp"
#include "helpers.hpp"
#include "mien/mien.h"

namespace mien {
namespace {

using testing::T;
using testing::V;

// A captured jaw, one key per frame, with a peak above the posed limit of 0.7 (frames 12-30
// reach 0.94) a few frames after the key that is dragged.
struct CapturedPeak {
    Model m;
    ChannelId jaw = m.add_channel("jawOpen", 0, 1, 0);
    std::vector<CpId> cps;
    RequirementId limit, speed;
    explicit CapturedPeak(double max_speed = 0.8) {
        std::vector<double> times, values;
        for (int f = 0; f <= 40; ++f) {
            times.push_back(f);
            const double peak = f >= 12 && f <= 30 ? 0.94 - 0.002 * std::abs(f - 21) : 0.3;
            values.push_back(peak);
        }
        cps = m.set_cps(jaw, times, values);
        limit = testing::each_channel(m, "jaw limit", TupleKind::EachCp, {jaw}, ConstraintKind::Range, {V(0)},
                                      {0.0, 0.7});
        speed = testing::each_channel(m, "jaw speed", TupleKind::Consecutive, {jaw}, ConstraintKind::Quotient,
                                      {V(1), V(0), T(1), T(0)}, {-max_speed, max_speed});
    }
    std::vector<CpId> peak() const { return {cps.begin() + 12, cps.begin() + 31}; }
};

TEST(KeepViolations, WithoutItADragNextToACapturedPeakFlattensThePeak) {
    CapturedPeak c;
    Edit edit(c.m, {c.cps[8]}, {MIEN_BLOCK_LOCAL | MIEN_BLOCK_KEEP_TIMING, 24});
    ASSERT_TRUE(edit.grab_ok()) << edit.conflict().message;
    const double t[] = {8}, v[] = {0.35};
    ASSERT_TRUE(edit.update(t, v, false, nullptr)) << edit.conflict().message;
    size_t flattened = 0;
    for (const CpChange& ch : edit.changes())
        if (ch.cp != c.cps[8]) {
            EXPECT_LE(ch.value, 0.7 + 1e-9);
            ++flattened;
        }
    EXPECT_EQ(flattened, 19u);  // every key of the peak, to the limit
}

TEST(KeepViolations, WithItTheDragMovesOnlyWhatItBreaksAndThePeakStays) {
    CapturedPeak c;
    Edit edit(c.m, {c.cps[8]}, {MIEN_BLOCK_LOCAL | MIEN_BLOCK_KEEP_TIMING | MIEN_BLOCK_KEEP_VIOLATIONS, 24});
    ASSERT_TRUE(edit.grab_ok()) << edit.conflict().message;
    const double t[] = {8}, v[] = {0.35};
    ASSERT_TRUE(edit.update(t, v, false, nullptr)) << edit.conflict().message;
    const auto changes = edit.changes();
    ASSERT_EQ(changes.size(), 1u);
    EXPECT_EQ(changes[0].cp, c.cps[8]);
    EXPECT_DOUBLE_EQ(changes[0].value, 0.35);
    edit.commit();
    EXPECT_NEAR(c.m.cp_value(c.cps[21]), 0.94, 1e-9);
    // the violation left is listed, and only the limit is broken there
    const auto peak = c.peak();
    EXPECT_EQ(requirements_binding(c.m, peak, Binding::Violated), (std::vector<RequirementId>{c.limit}));
    EXPECT_EQ(requirements_binding(c.m, peak, Binding::Any), (std::vector<RequirementId>{c.limit, c.speed}));
}

TEST(KeepViolations, WhatTheEditBreaksIsStillRepaired) {
    CapturedPeak c(0.2);  // the capture's rise into the peak (0.62 in a frame) breaks this too
    // key 5 up to 0.9 breaks the limit (refused: it is the set key's own constraint) ...
    Edit high(c.m, {c.cps[5]}, {MIEN_BLOCK_LOCAL | MIEN_BLOCK_KEEP_VIOLATIONS, 24});
    ASSERT_TRUE(high.grab_ok());
    EXPECT_LE(high.bands()[0].value.hi, 0.7 + 1e-9);
    // ... and to 0.7 it breaks the speed limit towards its neighbours, which are repaired
    const double t[] = {5}, v[] = {0.7};
    Edit edit(c.m, {c.cps[5]}, {MIEN_BLOCK_LOCAL | MIEN_BLOCK_KEEP_TIMING | MIEN_BLOCK_KEEP_VIOLATIONS, 24});
    ASSERT_TRUE(edit.update(t, v, false, nullptr)) << edit.conflict().message;
    edit.commit();
    EXPECT_DOUBLE_EQ(c.m.cp_value(c.cps[5]), 0.7);
    for (int f = 1; f <= 10; ++f)
        EXPECT_LE(std::fabs(c.m.cp_value(c.cps[f]) - c.m.cp_value(c.cps[f - 1])), 0.2 + 1e-9) << "frame " << f;
    EXPECT_GT(c.m.cp_value(c.cps[4]), 0.3);  // neighbours moved to meet the speed limit
    EXPECT_NEAR(c.m.cp_value(c.cps[12]), 0.922, 1e-9);  // the old rise is left as it was
}

TEST(KeepViolations, AGrabThatAnOldViolationWouldRefuseSucceedsWithIt) {
    // a requirement between a key far away (blocking) and one near the grabbed key that no
    // value of the near key can meet: the grab is refused unless old violations are kept
    CapturedPeak c;
    testing::fixed(c.m, "jaw follows", {c.cps[40], c.cps[9]}, ConstraintKind::Difference, {V(0), V(1)}, {0.5, 0.6});
    Edit refused(c.m, {c.cps[8]}, {MIEN_BLOCK_LOCAL, 10});
    EXPECT_FALSE(refused.grab_ok());
    EXPECT_EQ(refused.conflict().reason, ConflictReason::AlreadyViolated);
    EXPECT_NE(refused.conflict().message.find("Keep Violations"), std::string::npos) << refused.conflict().message;
    Edit edit(c.m, {c.cps[8]}, {MIEN_BLOCK_LOCAL | MIEN_BLOCK_KEEP_VIOLATIONS, 10});
    EXPECT_TRUE(edit.grab_ok()) << edit.conflict().message;
}

TEST(KeepViolations, AKeyOnABoundAsBlenderStoresItIsNoViolation) {
    // 0.3 comes back from Blender's float32 as 0.30000001: a step of 0.3 to the held key at 20
    // then reads 1e-8 too long, and must still bind the drag
    Model m;
    ChannelId jaw = m.add_channel("jawOpen", 0, 1, 0);
    const double stored = static_cast<double>(0.3f);
    auto cps = m.set_cps(jaw, std::vector<double>{0, 10, 20}, std::vector<double>{0.0, stored, 0.0});
    testing::each_channel(m, "jaw step", TupleKind::Consecutive, {jaw}, ConstraintKind::Difference, {V(1), V(0)},
                          {-0.3, 0.3});
    Edit edit(m, {cps[0]}, {MIEN_BLOCK_LOCAL | MIEN_BLOCK_KEEP_TIMING | MIEN_BLOCK_KEEP_VIOLATIONS, 12});
    ASSERT_TRUE(edit.grab_ok()) << edit.conflict().message;
    EXPECT_LE(edit.bands()[0].value.hi, 0.6 + 1e-4);  // 20 held at 0 keeps 10 <= 0.3, so 0 <= 0.6
    EXPECT_TRUE(requirements_binding(m, cps, Binding::Violated).empty());
}

TEST(Bindings, UnknownCpsAreRefused) {
    CapturedPeak c;
    const CpId bad[] = {c.m.cp_id_limit() + 5};
    EXPECT_THROW(requirements_binding(c.m, bad, Binding::Any), Error);
}

}  // namespace
}  // namespace mien
