// What a refused edit tells the person: the kind of refusal, a minimal non-empty set of
// requirements with the keys each binds, and what to try, in words that do not depend on the
// blocking policy's internals.
#include <gtest/gtest.h>

#include "core/conflict.hpp"
#include "core/edit.hpp"
#include "core/expr.hpp"
#include "helpers.hpp"
#include "mien/mien.h"

namespace mien {
namespace {

using testing::fixed;
using testing::V;

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

// Two smile keys tied by left - right = 0.2. Each key's band allows 0.6, but not both at once:
// a drag of the two together to 0.6 reaches the search and is refused.
struct TiedSmiles {
    Model m;
    ChannelId left = m.add_channel("mouthSmileLeft", 0, 1, 0);
    ChannelId right = m.add_channel("mouthSmileRight", 0, 1, 0);
    CpId l = m.set_cps(left, std::vector<double>{10, 40}, std::vector<double>{0.4, 0})[0];
    CpId r = m.set_cps(right, std::vector<double>{10, 40}, std::vector<double>{0.2, 0})[0];
    RequirementId offset = fixed(m, "smile offset", {l, r}, ConstraintKind::Difference, {V(0), V(1)}, {0.2, 0.2});
};

TEST(Explanations, ARefusalWithNothingBlockedNamesTheRequirementAndItsKeys) {
    TiedSmiles s;
    Edit edit(s.m, {s.l, s.r}, {0, 0});
    ASSERT_TRUE(edit.grab_ok());
    ASSERT_GE(edit.bands()[0].value.hi, 0.6);
    ASSERT_LE(edit.bands()[1].value.lo, 0.6);
    const double t[] = {10, 10}, v[] = {0.6, 0.6};
    ASSERT_FALSE(edit.update(t, v, false, nullptr));
    const Conflict& c = edit.conflict();
    EXPECT_EQ(c.reason, ConflictReason::NoRepair);
    EXPECT_EQ(c.requirements, (std::vector<RequirementId>{s.offset}));
    ASSERT_EQ(c.bound_cps.size(), 1u);
    EXPECT_EQ(c.bound_cps[0], (std::vector<CpId>{s.l, s.r}));
    EXPECT_TRUE(contains(c.message, "'mouthSmileLeft' key at frame 10, 'mouthSmileRight' key at frame 10 cannot go "
                                    "there: smile offset (animator, set 'test') cannot all hold"))
        << c.message;
    EXPECT_TRUE(contains(c.message, "whatever the other keys do")) << c.message;
    EXPECT_TRUE(contains(c.message, "withdrawing the set 'test'")) << c.message;
    EXPECT_FALSE(contains(c.message, "blocking")) << c.message;
}

TEST(Explanations, ARefusalUnderAPolicySaysWhatStaysAndWhatToRelease) {
    TiedSmiles s;
    Edit edit(s.m, {s.l, s.r}, {MIEN_BLOCK_LOCAL | MIEN_BLOCK_KEEP_TIMING, 24});
    const double t[] = {10, 10}, v[] = {0.6, 0.6};
    ASSERT_FALSE(edit.update(t, v, false, nullptr));
    const Conflict& c = edit.conflict();
    EXPECT_EQ(c.reason, ConflictReason::NoRepair);
    EXPECT_EQ(c.requirements, (std::vector<RequirementId>{s.offset}));
    EXPECT_TRUE(contains(c.message, "while keys more than 24 frames away and every key's timing stay as they are"))
        << c.message;
    EXPECT_TRUE(contains(c.message, "a wider local window (now 24 frames)")) << c.message;
    EXPECT_TRUE(contains(c.message, "switching off Keep Timing")) << c.message;
}

// A search that runs out of budget is not a proof: the refusal says so, with nothing blamed.
TEST(Explanations, AnExhaustedSearchIsReportedAsSuchNotAsAConflict) {
    // Two speed-limited channels, B at half of A on every key: dragging A's last key back past
    // its neighbour and down moves times and values of both together, and the search must try
    // and fail before it finds how.
    auto build = [](Model& m) {
        ChannelId a = m.add_channel("mouthSmileLeft", 0, 1, 0);
        ChannelId b = m.add_channel("mouthSmileRight", 0, 1, 0);
        const std::vector<double> times = {0, 10, 20, 30, 40}, va = {0.15, 0.12, 0.21, 0.18, 0.26};
        std::vector<double> vb;
        for (double x : va) vb.push_back(x / 2);
        auto cps = m.set_cps(a, times, va);
        m.set_cps(b, times, vb);
        testing::each_channel(m, "smile speed", TupleKind::Consecutive, {a, b}, ConstraintKind::Quotient,
                              {V(1), V(0), testing::T(1), testing::T(0)}, {-0.03, 0.03});
        testing::coupled(m, "half smile", a, b, {testing::pattern(ConstraintKind::Ratio, {V(1), V(0)}, {0.5, 0.5})});
        return cps[4];
    };
    const double t[] = {25}, v[] = {0.05};
    ModelOptions tight;
    tight.search_budget = 1;
    Model m(tight);
    const CpId key = build(m);
    Edit edit(m, {key}, {0, 0});
    ASSERT_FALSE(edit.update(t, v, false, nullptr)) << "one failure allowed cannot find the repair";
    EXPECT_EQ(edit.conflict().reason, ConflictReason::SearchBudget) << edit.conflict().message;
    EXPECT_TRUE(contains(edit.conflict().message, "within the search budget (1 steps); one may exist"))
        << edit.conflict().message;
    EXPECT_TRUE(contains(edit.conflict().message, "a smaller move")) << edit.conflict().message;

    Model roomy;  // the same drag with the default budget is repaired
    const CpId same = build(roomy);
    Edit again(roomy, {same}, {0, 0});
    ASSERT_TRUE(again.update(t, v, false, nullptr)) << again.conflict().message;
    again.commit();
    EXPECT_TRUE(testing::all_satisfied(roomy));
}

// Keys kept at their times make speed limits exact to propagate: a drag that only needs
// values to follow is repaired at once even with free times, however long the chain.
TEST(Explanations, AValueDragAlongASpeedLimitedChainIsRepairedWithNothingBlocked) {
    for (int n : {6, 8, 12, 30}) {
        for (double target : {0.6, 0.8, 0.9}) {
            Model m;
            ChannelId c = m.add_channel("jawOpen", 0, 1, 0);
            std::vector<double> times, values;
            for (int i = 0; i < n; ++i) {
                times.push_back(10.0 * i);
                values.push_back(0.1);
            }
            auto cps = m.set_cps(c, times, values);
            testing::each_channel(m, "jaw speed", TupleKind::Consecutive, {c}, ConstraintKind::Quotient,
                                  {V(1), V(0), testing::T(1), testing::T(0)}, {-0.02, 0.02});
            Edit edit(m, {cps[n / 2]}, {0, 0});
            const double t[] = {10.0 * (n / 2)}, v[] = {target};
            ASSERT_TRUE(edit.update(t, v, false, nullptr)) << n << " keys, to " << target << ": "
                                                            << edit.conflict().message;
            edit.commit();
            EXPECT_TRUE(testing::all_satisfied(m));
            EXPECT_DOUBLE_EQ(m.cp_value(cps[n / 2]), target);
        }
    }
}

// Two keys with left + right = 1 and right / left = 1: each constraint alone leaves the whole
// of [0, 1]; together only 0.5. The band shows what a repair can reach, so a drag clamped to
// its edge is repaired, not refused.
TEST(Bands, AreShavedWherePropagationAloneLeavesThemWide) {
    Model m;
    ChannelId left = m.add_channel("mouthSmileLeft", 0, 1, 0);
    ChannelId right = m.add_channel("mouthSmileRight", 0, 1, 0);
    const CpId l = m.set_cps(left, std::vector<double>{10}, std::vector<double>{0.5})[0];
    const CpId r = m.set_cps(right, std::vector<double>{10}, std::vector<double>{0.5})[0];
    auto sum = std::make_shared<Expr>();
    sum->binary(ExprOp::Add, sum->variable(0), sum->variable(1));
    ConstraintPattern p = testing::pattern(ConstraintKind::General, {V(0), V(1)}, {1, 1});
    p.expr = sum;
    RequirementInfo info;
    info.name = "smile sum";
    info.set = "test";
    Template t;
    t.tuples = TupleKind::Fixed;
    t.cps = {l, r};
    t.patterns.push_back(p);
    m.add_requirement(info, t);
    fixed(m, "smile ratio", {r, l}, ConstraintKind::Ratio, {V(0), V(1)}, {1, 1});

    Edit edit(m, {l}, {0, 0}, Bands::Shaved);
    ASSERT_TRUE(edit.grab_ok());
    EXPECT_NEAR(edit.bands()[0].value.lo, 0.5, 1e-4);
    EXPECT_NEAR(edit.bands()[0].value.hi, 0.5, 1e-4);
    const double at[] = {10}, up[] = {1.0};
    ASSERT_TRUE(edit.update(at, up, false, nullptr)) << "clamped to the band: " << edit.conflict().message;
    edit.commit();
    EXPECT_TRUE(testing::all_satisfied(m));
}

}  // namespace
}  // namespace mien
