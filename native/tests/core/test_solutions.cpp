// Solutions and repairs hold on the keys' exact values (off the value grid), and whole takes
// are solved in time linear in their length.
#include <gtest/gtest.h>

#include <cmath>

#include "core/domain_store.hpp"
#include "core/model.hpp"
#include "core/propagator.hpp"
#include "core/repair.hpp"
#include "helpers.hpp"
#include "mien/mien.h"

using namespace mien;
using namespace mien::testing;

namespace {

RequirementId speed_limit(Model& m, ChannelId c, double per_frame) {
    return each_channel(m, "speed", TupleKind::Consecutive, {c}, ConstraintKind::Quotient,
                        {V(1), V(0), T(1), T(0)}, {-per_frame, per_frame});
}

}  // namespace

// A capture's values lie between grid points (value grid 1e-4). The search reasons with the
// nearest points: key 0 (0.12346) counts as 0.1235, so key 1 goes down to 0.1235 + 0.5 = 0.6235.
// Left at 0.12346, key 0 would make that a speed of 0.50004 > 0.5; it must move to its point.
TEST(Solutions, KeysLeftInPlaceNextToABoundGoOntoTheGridSoEveryConstraintHoldsExactly) {
    Model m;
    ChannelId c = m.add_channel("jawOpen", 0, 1, 0);
    auto cps = m.set_cps(c, std::vector<double>{0, 1, 2}, std::vector<double>{0.12346, 0.9, 0.90003});
    speed_limit(m, c, 0.5);
    Conflict conflict;
    auto edit = solve_model(m, Choice::Best, 0, conflict);
    ASSERT_TRUE(edit);
    edit->commit();
    EXPECT_TRUE(all_satisfied(m));
    EXPECT_DOUBLE_EQ(m.cp_value(cps[0]), 0.1235);  // moved by 4e-6, less than half a step
    EXPECT_DOUBLE_EQ(m.cp_value(cps[1]), 0.6235);
    EXPECT_DOUBLE_EQ(m.cp_value(cps[2]), 0.90003);  // its constraints hold as it is: untouched
}

// Sparse keys (one every 3 frames) and a search in time order: every choice raises the lower
// bound of every later key of the channel. With the search's propagation horizon the solution
// still satisfies everything and leaves a good take exactly as it is.
TEST(Solutions, ALongSparseTakeIsSolvedAndAGoodOneKept) {
    Model m;
    ChannelId c = m.add_channel("jawOpen", 0, 1, 0);
    const int n = 3000;  // 6000 variables: beyond the default horizon of 2048
    std::vector<double> t(n), v(n);
    for (int j = 0; j < n; ++j) {
        t[j] = 3.0 * j;
        v[j] = std::round((0.5 + 0.4 * std::sin(0.3 * j)) * 1e4) / 1e4;
    }
    v[n / 2] = 1.0;  // a jump the speed limit does not allow
    auto cps = m.set_cps(c, t, v);
    speed_limit(m, c, 0.1);
    Conflict conflict;
    auto edit = solve_model(m, Choice::Best, 0, conflict);
    ASSERT_TRUE(edit);
    auto changes = edit->changes();
    edit->commit();
    EXPECT_TRUE(all_satisfied(m));
    // Only keys around the jump move.
    ASSERT_FALSE(changes.empty());
    for (const CpChange& change : changes) {
        const int32_t j = m.index_in_channel(change.cp);
        EXPECT_LT(std::abs(j - n / 2), 5) << "key " << j << " moved";
    }
    EXPECT_DOUBLE_EQ(m.cp_time(cps[0]), 0);
    EXPECT_DOUBLE_EQ(m.cp_time(cps[n - 1]), 3.0 * (n - 1));
}

// The same in a drag: key 1 is dragged to 0.6235, exactly the limit above key 0 as the
// search sees it (0.1235). Key 0, free and left in place, goes onto that grid point.
TEST(Solutions, ADragToTheLimitLeavesEveryConstraintHoldingExactly) {
    Model m;
    ChannelId c = m.add_channel("jawOpen", 0, 1, 0);
    auto cps = m.set_cps(c, std::vector<double>{0, 1, 2}, std::vector<double>{0.12346, 0.3, 0.5});
    speed_limit(m, c, 0.5);
    Edit edit(m, {cps[1]}, {MIEN_BLOCK_LOCAL, 10});
    const double t[] = {1}, v[] = {0.6235};
    ASSERT_TRUE(edit.update(t, v, true, nullptr));
    edit.commit();
    EXPECT_TRUE(all_satisfied(m));
    EXPECT_DOUBLE_EQ(m.cp_value(cps[0]), 0.1235);
    EXPECT_DOUBLE_EQ(m.cp_value(cps[1]), 0.6235);
    EXPECT_DOUBLE_EQ(m.cp_value(cps[2]), 0.5);
}

// A key the repair must not move (kept: Left to Right from frame 2) at 0.09997, between grid
// points: the search sees 0.1 and would put key 2 at 0.1 + 0.4 = 0.5, a speed of 0.40003 from
// the real 0.09997. Key 2 goes one step lower, which puts key 3 (0.9, 0.4 above key 2) one step
// lower too: the search runs again with key 2 kept below 0.5 and propagates that to key 3.
TEST(Solutions, ARepairNextToAKeptKeyBetweenGridPointsHoldsExactly) {
    Model m;
    ChannelId c = m.add_channel("jawOpen", 0, 1, 0);
    auto cps = m.set_cps(c, std::vector<double>{0, 1, 2, 3}, std::vector<double>{0.0, 0.09997, 0.9, 0.9});
    speed_limit(m, c, 0.4);
    Conflict conflict;
    auto edit = solve_model(m, Choice::Best, 0, conflict, {m.cp(cps[0]).time_var, m.cp(cps[0]).value_var,
                                                          m.cp(cps[1]).time_var, m.cp(cps[1]).value_var});
    ASSERT_TRUE(edit);
    edit->commit();
    EXPECT_TRUE(all_satisfied(m));
    EXPECT_EQ(m.cp_value(cps[1]), 0.09997);  // kept: exactly as it was
    EXPECT_DOUBLE_EQ(m.cp_value(cps[2]), 0.4999);
    EXPECT_DOUBLE_EQ(m.cp_value(cps[3]), 0.8999);
}

// Under the local policy the keys outside the window block, at their exact values (and keep
// timing holds every time, so the speed limit is a bound on the value alone). Key 1 is
// dragged up as far as the speed limit from blocked key 0 (0.49997) lets it. The search sees
// 0.5 and allows 0.9, which is 0.40003 above the real key: the drag stops at 0.8999. Dragged
// to 0.9 without stopping at the boundary, the edit refuses and names the requirement.
TEST(Solutions, ADragNextToABlockedKeyBetweenGridPointsStopsWhereItHoldsExactly) {
    Model m;
    ChannelId c = m.add_channel("jawOpen", 0, 1, 0);
    auto cps = m.set_cps(c, std::vector<double>{0, 10, 20}, std::vector<double>{0.49997, 0.6, 0.9});
    speed_limit(m, c, 0.04);  // 0.4 over the 10 frames between keys
    const Model before = m;
    {
        Edit edit(m, {cps[1]}, {MIEN_BLOCK_LOCAL | MIEN_BLOCK_KEEP_TIMING, 5});  // keys 0 and 2 block
        const double t[] = {10}, v[] = {1.0};
        double reached = -1;
        ASSERT_TRUE(edit.update(t, v, true, &reached));
        EXPECT_LT(reached, 1.0);
        edit.commit();
        EXPECT_TRUE(all_satisfied(m));
        EXPECT_EQ(m.cp_value(cps[0]), 0.49997);
        EXPECT_DOUBLE_EQ(m.cp_value(cps[1]), 0.8999);
        EXPECT_EQ(m.cp_value(cps[2]), 0.9);
    }
    m = before;
    Edit edit(m, {cps[1]}, {MIEN_BLOCK_LOCAL | MIEN_BLOCK_KEEP_TIMING, 5});
    const double t[] = {10}, v[] = {0.8999};
    EXPECT_TRUE(edit.update(t, v, false, nullptr));
    const double edge[] = {0.9};
    EXPECT_FALSE(edit.update(t, edge, false, nullptr));
    EXPECT_NE(edit.conflict().message.find("speed"), std::string::npos) << edit.conflict().message;
    EXPECT_NE(edit.conflict().message.find("0.49997"), std::string::npos) << edit.conflict().message;
    ASSERT_TRUE(edit.has_result());  // the last good position is still the edit's result
    edit.commit();
    EXPECT_DOUBLE_EQ(m.cp_value(cps[1]), 0.8999);
}

// A typed value beyond the band is clamped to its edge (mien_change). The band is the grid's
// view: key 1's time cannot move (keys on frames 9 and 11), and with blocked key 0 at 0.49997
// the grid allows up to 0.9, while exactly only 0.8999 and below meet the speed limit. The
// typed 1.0 lands on the exact edge.
TEST(Solutions, AValueTypedBeyondTheBandLandsOnItsExactEdge) {
    Model m;
    ChannelId c = m.add_channel("jawOpen", 0, 1, 0);
    auto cps = m.set_cps(c, std::vector<double>{9, 10, 11}, std::vector<double>{0.49997, 0.6, 0.9});
    speed_limit(m, c, 0.4);
    Edit edit(m, {cps[1]}, {MIEN_BLOCK_LOCAL, 0.5});  // keys 0 and 2 block
    EXPECT_DOUBLE_EQ(edit.bands()[0].value.hi, 0.9);
    const double t[] = {10}, v[] = {1.0};
    ASSERT_TRUE(edit.update(t, v, false, nullptr)) << edit.conflict().message;
    edit.commit();
    EXPECT_TRUE(all_satisfied(m));
    EXPECT_DOUBLE_EQ(m.cp_value(cps[1]), 0.8999);
    EXPECT_EQ(m.cp_value(cps[0]), 0.49997);
}

// Two keys whose gap a duration ratio puts strictly between two whole frames, over times free
// across the whole time domain (+-1e6 frames): propagation proves it impossible at once, where
// rounding only the times shaved a frame a round, a million rounds.
TEST(Solutions, ADurationBetweenTwoWholeFramesIsRuledOutAtOnce) {
    Model m;
    ChannelId a = m.add_channel("mouthSmileLeft", 0, 1, 0);
    ChannelId b = m.add_channel("jawOpen", 0, 1, 0);
    auto left = m.set_cps(a, std::vector<double>{0, 20}, std::vector<double>{0.5, 0.5});
    auto jaw = m.set_cps(b, std::vector<double>{51, 60}, std::vector<double>{0.5, 0.5});
    fixed(m, "duration ratio", {left[0], left[1], jaw[0], jaw[1]}, ConstraintKind::Quotient,
          {T(1), T(0), T(3), T(2)}, {3.79, 3.89});
    DomainStore store(m, DomainStore::Default::Base);
    Propagator propagator(m);
    ASSERT_EQ(propagator.run_all(store), kNoConstraint);
    const VarId t0 = m.cp(left[0]).time_var, t1 = m.cp(left[1]).time_var;
    const Grid& frames = m.grid(VarKind::Time);
    ASSERT_TRUE(store.narrow(t0, frames.nearest_index(16), frames.nearest_index(16)));
    ASSERT_TRUE(store.narrow(t1, frames.nearest_index(20), frames.nearest_index(20)));
    propagator.enqueue_var(t0);
    propagator.enqueue_var(t1);
    const uint64_t before = propagator.stats().reductions;
    EXPECT_NE(propagator.run(store), kNoConstraint);  // 4 / [3.79, 3.89] is 1.03 to 1.06 frames
    EXPECT_LT(propagator.stats().reductions - before, 100u);
}
