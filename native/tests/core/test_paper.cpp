// The paper's worked examples, with expected results derived by hand in the comments.
#include <gtest/gtest.h>

#include "core/feasibility.hpp"
#include "core/model.hpp"
#include "core/repair.hpp"
#include "helpers.hpp"
#include "mien/mien.h"

using namespace mien;
using namespace mien::testing;

namespace {

// Table 2: two channels (1 = right, 2 = left Zygomatic major), 4 CPs each; times in ms, values 0-10.
struct Smile {
    Model m;
    ChannelId right, left;
    std::vector<CpId> r, l;  // r[j], l[j]: CP j+1

    explicit Smile(std::vector<double> rt = {1000, 1100, 1300, 1500}, std::vector<double> rv = {0, 8, 8, 0},
                   std::vector<double> lt = {1000, 1100, 1300, 1500}, std::vector<double> lv = {0, 8, 8, 0})
        : m(options()) {
        right = m.add_channel("zygomatic_right", 0, 10, 0);
        left = m.add_channel("zygomatic_left", 0, 10, 0);
        r = m.set_cps(right, rt, rv);
        l = m.set_cps(left, lt, lv);
        auto c = [&](const std::string& name, std::vector<CpId> cps, ConstraintKind k, std::vector<Slot> s, Interval i) {
            fixed(m, name, std::move(cps), k, std::move(s), i);
        };
        using K = ConstraintKind;
        for (int ch = 0; ch < 2; ++ch) {
            const auto& p = ch == 0 ? r : l;
            const std::string n = ch == 0 ? "a" : "b";
            for (int j = 0; j < 4; ++j) c("0a" + n, {p[j]}, K::Range, {T(0)}, {0, 30000});
            c("1" + n, {p[1], p[0]}, K::Difference, {T(0), T(1)}, {50, 300});
            c("2" + n, {p[2], p[1]}, K::Difference, {T(0), T(1)}, {100, 400});
            c("3" + n, {p[3], p[2]}, K::Difference, {T(0), T(1)}, ch == 0 ? Interval{100, 300} : Interval{100, 400});
            c("6" + n, {p[0]}, K::Range, {V(0)}, {0, 0});
            c("7" + n, {p[3]}, K::Range, {V(0)}, {0, 0});
            c("8" + n, {p[1]}, K::Range, {V(0)}, {7, 10});
            c("9" + n, {p[2], p[1]}, K::Difference, {V(0), V(1)}, {-1, 1});
        }
        c("4a", {r[0], l[0]}, K::Difference, {T(0), T(1)}, {0, 0});
        c("4b", {r[3], l[3]}, K::Difference, {T(0), T(1)}, {0, 0});
        c("5a", {r[1], l[1]}, K::Difference, {T(0), T(1)}, {-50, 50});
        c("5b", {r[2], l[2]}, K::Difference, {T(0), T(1)}, {-50, 50});
        c("10", {r[2], r[3]}, K::Difference, {V(0), V(1)}, {5, 8});
    }
    static ModelOptions options() {
        ModelOptions o;
        o.time_step = 1;     // 1 ms grid
        o.value_step = 0.01;
        o.time_min = 0;
        o.time_max = 30000;
        return o;
    }
    Interval t(const std::vector<CpId>& ch, int j, const Feasibility& f) const { return f.interval(m.cp(ch[j]).time_var); }
    Interval v(const std::vector<CpId>& ch, int j, const Feasibility& f) const { return f.interval(m.cp(ch[j]).value_var); }
};

void expect_interval(Interval got, double lo, double hi) {
    EXPECT_NEAR(got.lo, lo, 1e-9) << "interval [" << got.lo << ", " << got.hi << "]";
    EXPECT_NEAR(got.hi, hi, 1e-9) << "interval [" << got.lo << ", " << got.hi << "]";
}

}  // namespace

TEST(PaperSmile, PropagationFromStartTime) {
    Smile s;
    // Fix the start of the smile at 1000 ms (a local requirement on t1 of the right channel).
    fixed(s.m, "start", {s.r[0]}, ConstraintKind::Range, {T(0)}, {1000, 1000});
    Feasibility f(s.m);
    ASSERT_EQ(f.propagate_all(), kNoConstraint);
    // (4a) t1 equal: both start at 1000. (1a,b): t2 in [1050, 1300]. (2a,b): t3 in [1150, 1700].
    // (3a) t4(right) in [1250, 2000]; (3b) t4(left) in [1250, 2100] narrowed by (4b) to [1250, 2000].
    expect_interval(s.t(s.r, 0, f), 1000, 1000);
    expect_interval(s.t(s.l, 0, f), 1000, 1000);
    expect_interval(s.t(s.r, 1, f), 1050, 1300);
    expect_interval(s.t(s.l, 1, f), 1050, 1300);
    expect_interval(s.t(s.r, 2, f), 1150, 1700);
    expect_interval(s.t(s.l, 2, f), 1150, 1700);
    expect_interval(s.t(s.r, 3, f), 1250, 2000);
    expect_interval(s.t(s.l, 3, f), 1250, 2000);
    // Values: v1 = v4 = 0; v2 in [7, 10]; (9) v3 in [6, 10]; (10) v3(right) - 0 in [5, 8] gives
    // v3(right) in [6, 8] and back through (9a) v2(right) in [7, 9].
    expect_interval(s.v(s.r, 0, f), 0, 0);
    expect_interval(s.v(s.r, 3, f), 0, 0);
    expect_interval(s.v(s.r, 1, f), 7, 9);
    expect_interval(s.v(s.r, 2, f), 6, 8);
    expect_interval(s.v(s.l, 1, f), 7, 10);
    expect_interval(s.v(s.l, 2, f), 6, 10);
}

TEST(PaperSmile, Figure4ActionsAreSolutions) {
    // Two smile actions of different length and intensity (the shapes of Figure 4).
    Smile short_smile({1000, 1100, 1250, 1400}, {0, 8, 7.5, 0}, {1000, 1120, 1230, 1400}, {0, 8.5, 8, 0});
    EXPECT_TRUE(all_satisfied(short_smile.m));
    Smile long_smile({500, 800, 1200, 1500}, {0, 9, 8, 0}, {500, 780, 1180, 1500}, {0, 10, 9.2, 0});
    EXPECT_TRUE(all_satisfied(long_smile.m));
    // And one that is not: release too short on the right (t3 - t2 = 50 < 100).
    Smile bad({1000, 1100, 1150, 1400}, {0, 8, 8, 0}, {1000, 1100, 1300, 1400}, {0, 8, 8, 0});
    EXPECT_FALSE(all_satisfied(bad.m));
}

TEST(PaperSmile, RepairUnderEachPolicy) {
    // Move the right smile's apex (CP 2) from 1100 to 1290 ms. (5a) needs the left apex within
    // 50 ms: left t2 >= 1240. (2b) then needs left t3 >= 1340, i.e. the left release must move.
    auto setup = [] { return Smile(); };
    {
        // Local, 300 ms window: the left CPs 2 and 3 are free, so the repair moves them.
        Smile s = setup();
        Edit e(s.m, {s.r[1]}, {MIEN_BLOCK_LOCAL, 300});
        ASSERT_TRUE(e.grab_ok());
        double t[] = {1290}, v[] = {8};
        ASSERT_TRUE(e.update(t, v, false, nullptr));
        e.commit();
        EXPECT_TRUE(all_satisfied(s.m));
        EXPECT_DOUBLE_EQ(s.m.cp_time(s.r[1]), 1290);
        EXPECT_DOUBLE_EQ(s.m.cp_time(s.l[1]), 1240);  // closest to its old 1100
        EXPECT_DOUBLE_EQ(s.m.cp_time(s.l[0]), 1000);  // start unchanged
    }
    {
        // Keep timing: every other time variable is blocking, so the left apex cannot follow:
        // the grabbed CP's band is limited to 1100 + 50 = 1150 by (5a).
        Smile s = setup();
        Edit e(s.m, {s.r[1]}, {MIEN_BLOCK_KEEP_TIMING, 0});
        ASSERT_TRUE(e.grab_ok());
        EXPECT_DOUBLE_EQ(e.bands()[0].time.hi, 1150);
        double t[] = {1290}, v[] = {8};
        ASSERT_TRUE(e.update(t, v, true, nullptr));  // clamped to the band edge
        e.commit();
        EXPECT_DOUBLE_EQ(s.m.cp_time(s.r[1]), 1150);
        EXPECT_TRUE(all_satisfied(s.m));
    }
    {
        // Keep timing forbids moving the grabbed CP's time too; a value change is fine.
        Smile s = setup();
        double t[] = {1100}, v[] = {9};
        Edit e(s.m, {s.r[1]}, {MIEN_BLOCK_KEEP_TIMING, 0});
        ASSERT_TRUE(e.update(t, v, false, nullptr));
        e.commit();
        EXPECT_DOUBLE_EQ(s.m.cp_value(s.r[1]), 9);
        // (10) v3(right) in [5, 8], (9a) |v3 - v2| <= 1: v3 was 8 and may stay.
        EXPECT_DOUBLE_EQ(s.m.cp_value(s.r[2]), 8);
    }
    {
        // Keep values: every other value is blocking (v3 = 8), so the apex may go to [7, 9] only.
        Smile s = setup();
        Edit e(s.m, {s.r[1]}, {MIEN_BLOCK_KEEP_VALUES, 0});
        EXPECT_DOUBLE_EQ(e.bands()[0].value.lo, 7);
        EXPECT_DOUBLE_EQ(e.bands()[0].value.hi, 9);
    }
    {
        // Local with a small window (50 ms): only the left apex (same time) is free; the right
        // release at 1300 is blocking, so (2a) caps the apex at 1200. The update clamps there.
        Smile s = setup();
        Edit e(s.m, {s.r[1]}, {MIEN_BLOCK_LOCAL, 50});
        double t[] = {1290}, v[] = {8};
        EXPECT_DOUBLE_EQ(e.bands()[0].time.lo, 1050);
        EXPECT_DOUBLE_EQ(e.bands()[0].time.hi, 1200);
        ASSERT_TRUE(e.update(t, v, false, nullptr));
        e.commit();
        EXPECT_DOUBLE_EQ(s.m.cp_time(s.r[1]), 1200);
        EXPECT_TRUE(all_satisfied(s.m));
    }
    {
        // Left to right: CPs before the changed one are blocking (the left start stays), the
        // later ones follow.
        Smile s = setup();
        Edit e(s.m, {s.r[2]}, {MIEN_BLOCK_LEFT_TO_RIGHT, 0});
        // (2a) with the apex blocked at 1100 caps the release at 1500.
        EXPECT_DOUBLE_EQ(e.bands()[0].time.hi, 1500);
        double t[] = {1450}, v[] = {8};
        ASSERT_TRUE(e.update(t, v, false, nullptr));
        auto statuses = e.statuses();
        e.commit();
        EXPECT_TRUE(all_satisfied(s.m));
        EXPECT_DOUBLE_EQ(s.m.cp_time(s.r[2]), 1450);
        EXPECT_DOUBLE_EQ(s.m.cp_time(s.r[1]), 1100);  // before: blocked
        EXPECT_DOUBLE_EQ(s.m.cp_time(s.r[3]), 1550);  // (3a) needs t4 >= 1550, closest to 1500
        EXPECT_DOUBLE_EQ(s.m.cp_time(s.l[3]), 1550);  // (4b)
        EXPECT_DOUBLE_EQ(s.m.cp_time(s.l[2]), 1400);  // (5b) needs >= 1400
        for (const auto& st : statuses)
            if (st.cp == s.r[0] || st.cp == s.r[1]) EXPECT_EQ(st.time, VarStatus::Blocking);
    }
}

TEST(PaperSmile, FailedRepairLeavesModelIdenticalAndExplains) {
    Smile s;
    Edit e(s.m, {s.r[1]}, {MIEN_BLOCK_LOCAL | MIEN_BLOCK_KEEP_TIMING, 100});
    // Ask for value 10 on the right apex: band is [7, 9] (v3 <= 8 and |v3 - v2| <= 1).
    EXPECT_DOUBLE_EQ(e.bands()[0].value.lo, 7);
    EXPECT_DOUBLE_EQ(e.bands()[0].value.hi, 9);
    // Two CPs jointly infeasible: grab both right apex and release, set v2 = 7, v3 = 8.5 (ok) vs
    // v2 = 7, v3 = 5.5 (|v3 - v2| = 1.5 > 1): the bands allow each but not both.
    Model before = s.m;
    Edit both(s.m, {s.r[1], s.r[2]}, {MIEN_BLOCK_LOCAL | MIEN_BLOCK_KEEP_TIMING, 100});
    double t[] = {1100, 1300}, v[] = {9, 6};
    EXPECT_FALSE(both.update(t, v, false, nullptr));
    EXPECT_NE(both.conflict().message.find("9a"), std::string::npos) << both.conflict().message;
    ASSERT_EQ(both.conflict().requirements.size(), 1u);
    for (size_t i = 0; i < s.m.var_count(); ++i) {
        EXPECT_EQ(s.m.var(static_cast<VarId>(i)).value, before.var(static_cast<VarId>(i)).value);
        EXPECT_EQ(s.m.var(static_cast<VarId>(i)).exact, before.var(static_cast<VarId>(i)).exact);
    }
}

TEST(PaperExample2, SymmetryAddsCpsAndPairs) {
    ModelOptions o;
    Model m(o);
    ChannelId a = m.add_channel("browOuterUpLeft", 0, 1, 0);
    ChannelId b = m.add_channel("browOuterUpRight", 0, 1, 0);
    m.set_cps(a, std::vector<double>{10, 20, 30}, std::vector<double>{0, 0.5, 0});
    m.set_cps(b, std::vector<double>{10, 30}, std::vector<double>{0, 0});
    RequirementId id = coupled(m, "brows symmetric", a, b,
                               {pattern(ConstraintKind::Difference, {T(0), T(1)}, {0, 0}),
                                pattern(ConstraintKind::Difference, {V(0), V(1)}, {0, 0})},
                               true);
    // The right brow gained a CP at frame 20 (value interpolated: 0), so both have 3.
    ASSERT_EQ(m.channel(b).cps.size(), 3u);
    EXPECT_DOUBLE_EQ(m.cp_time(m.channel(b).cps[1]), 20);
    EXPECT_EQ(m.constraints_of_requirement(id).size(), 6u);  // 3 pairs x (time, value)
    // The animation violates the value pairing at frame 20; the best solution repairs it.
    Conflict conflict;
    auto edit = solve_model(m, Choice::Best, 0, conflict);
    edit->commit();
    EXPECT_TRUE(all_satisfied(m));
    EXPECT_DOUBLE_EQ(m.cp_value(m.channel(a).cps[1]), m.cp_value(m.channel(b).cps[1]));
    // Inserting a CP into one channel inserts its partner; deleting removes both.
    CpId added = m.insert_cp(a, 25, 0.2);
    EXPECT_EQ(m.channel(b).cps.size(), 4u);
    EXPECT_EQ(m.constraints_of_requirement(id).size(), 8u);
    m.remove_cp(added);
    EXPECT_EQ(m.channel(a).cps.size(), 3u);
    EXPECT_EQ(m.channel(b).cps.size(), 3u);
    EXPECT_EQ(m.constraints_of_requirement(id).size(), 6u);
}

TEST(PaperFigure5, InsertionReplacesOrderingAndTemplates) {
    Model m;
    ChannelId c = m.add_channel("jawOpen", 0, 1, 0);
    auto ids = m.set_cps(c, std::vector<double>{0, 10}, std::vector<double>{0, 0});
    RequirementId gap = each_channel(m, "gap", TupleKind::Consecutive, {c}, ConstraintKind::Difference, {T(1), T(0)},
                                     {2, kInf});
    ASSERT_EQ(m.constraints_of_requirement(gap).size(), 1u);
    CpId r = m.insert_cp(c, 5, 0.3);
    auto cs = m.constraints_of_requirement(gap);
    ASSERT_EQ(cs.size(), 2u);  // P-R and R-Q replace P-Q
    auto has = [&](VarId x, VarId y) {
        for (ConstraintId k : cs)
            if (m.constraint(k).vars[0] == x && m.constraint(k).vars[1] == y) return true;
        return false;
    };
    EXPECT_TRUE(has(m.cp(r).time_var, m.cp(ids[0]).time_var));
    EXPECT_TRUE(has(m.cp(ids[1]).time_var, m.cp(r).time_var));
    m.remove_cp(r);
    EXPECT_EQ(m.constraints_of_requirement(gap).size(), 1u);
}

TEST(PaperFigure8, InsertionRegion) {
    // Neighbouring CPs at least 200 ms apart, speed in [-1, 1] per 100 ms (0.01 per ms).
    ModelOptions o;
    o.time_min = 0;
    o.time_max = 10000;
    o.value_step = 0.01;
    Model m(o);
    ChannelId c = m.add_channel("p", -10, 10, 0);
    m.set_cps(c, std::vector<double>{0, 1000}, std::vector<double>{0, 0});
    each_channel(m, "gap", TupleKind::Consecutive, {c}, ConstraintKind::Difference, {T(1), T(0)}, {200, kInf});
    each_channel(m, "speed", TupleKind::Consecutive, {c}, ConstraintKind::Quotient, {V(1), V(0), T(1), T(0)},
                 {-0.01, 0.01});
    auto region = insertion_region(m, c, 0, 1000);
    // Light grey: t in [200, 800], |v| <= 0.01 * min(t, 1000 - t).
    for (const auto& [t, v, exact] : region) {
        EXPECT_TRUE(exact) << "t=" << t;
        if (t < 200 || t > 800) {
            EXPECT_TRUE(v.empty()) << "t=" << t;
        } else {
            double h = 0.01 * std::min(t, 1000 - t);
            EXPECT_NEAR(v.lo, -h, 1e-9) << "t=" << t;
            EXPECT_NEAR(v.hi, h, 1e-9) << "t=" << t;
        }
    }
    // Insert R at 400: between P and R a CP fits only at 200 (the dark grey region).
    m.insert_cp(c, 400, 0);
    auto left = insertion_region(m, c, 1, 399);
    int feasible = 0;
    for (const auto& [t, v, exact] : left)
        if (!v.empty()) {
            ++feasible;
            EXPECT_DOUBLE_EQ(t, 200);
            EXPECT_NEAR(v.hi, 2, 1e-9);
        }
    EXPECT_EQ(feasible, 1);
    auto right = insertion_region(m, c, 401, 999);
    for (const auto& [t, v, exact] : right) EXPECT_EQ(!v.empty(), t >= 600 && t <= 800) << "t=" << t;
}
