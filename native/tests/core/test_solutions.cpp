// Solutions and repairs hold on the keys' exact values (off the value grid), and whole takes
// are solved in time linear in their length.
#include <gtest/gtest.h>

#include <cmath>

#include "core/model.hpp"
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
