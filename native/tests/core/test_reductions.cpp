// Inverse reduction functions of each basic constraint type, with results derived by hand.
#include <gtest/gtest.h>

#include "core/constraint.hpp"

using namespace mien;

namespace {

Constraint make(ConstraintKind kind, int arity, Interval allowed) {
    Constraint c;
    c.kind = kind;
    c.arity = static_cast<uint8_t>(arity);
    for (int i = 0; i < arity; ++i) c.vars[i] = static_cast<VarId>(i);
    c.allowed = allowed;
    return c;
}

void expect_interval(Interval got, double lo, double hi) {
    EXPECT_NEAR(got.lo, lo, 1e-12);
    EXPECT_NEAR(got.hi, hi, 1e-12);
}

}  // namespace

TEST(Reduction, RangeIntersects) {
    Constraint c = make(ConstraintKind::Range, 1, {2, 5});
    Interval x[1] = {{0, 3}};
    Interval r;
    ASSERT_TRUE(reduce_constraint(c, x, r, 1));
    expect_interval(x[0], 2, 3);
    Interval y[1] = {{6, 7}};
    EXPECT_FALSE(reduce_constraint(c, y, r, 1));
}

TEST(Reduction, DifferenceIsExactProjection) {
    // x - y in [50, 300], x in [0, 1000], y = 1000 -> x empty; y in [0, 100] -> x in [50, 400].
    Constraint c = make(ConstraintKind::Difference, 2, {50, 300});
    Interval x[2] = {{0, 1000}, {0, 100}};
    Interval r;
    ASSERT_TRUE(reduce_constraint(c, x, r, 1));
    expect_interval(x[0], 50, 400);
    expect_interval(x[1], 0, 100);
    expect_interval(r, 50, 300);
    Interval z[2] = {{0, 10}, {100, 200}};
    EXPECT_FALSE(reduce_constraint(c, z, r, 1));
}

// Figure 7: y / x in [lo, hi] with 0 <= lo. Top row: the box is already tight; bottom row:
// the box shrinks; and a box the wedge misses entirely.
TEST(Reduction, RatioFigure7UnchangedWhenWedgeCoversBox) {
    Constraint c = make(ConstraintKind::Ratio, 2, {0.5, 2});  // x0 = y, x1 = x
    Interval x[2] = {{1, 2}, {1, 2}};                          // y/x ranges over [0.5, 2]
    Interval r;
    ASSERT_TRUE(reduce_constraint(c, x, r, 1));
    expect_interval(x[0], 1, 2);
    expect_interval(x[1], 1, 2);
    expect_interval(r, 0.5, 2);
}

TEST(Reduction, RatioFigure7ShrinksY) {
    // x in [1, 2], y in [0, 10], y/x in [1, 3] -> y in [1, 6], x unchanged; range [1, 3].
    Constraint c = make(ConstraintKind::Ratio, 2, {1, 3});
    Interval x[2] = {{0, 10}, {1, 2}};
    Interval r;
    ASSERT_TRUE(reduce_constraint(c, x, r, 1));
    expect_interval(x[0], 1, 6);
    expect_interval(x[1], 1, 2);
    expect_interval(r, 1, 3);
}

TEST(Reduction, RatioFigure7ShrinksX) {
    // x in [1, 4], y in [0, 2], y/x in [1, 3] -> x <= y <= 2 so x in [1, 2], y in [1, 2].
    Constraint c = make(ConstraintKind::Ratio, 2, {1, 3});
    Interval x[2] = {{0, 2}, {1, 4}};
    Interval r;
    ASSERT_TRUE(reduce_constraint(c, x, r, 1));
    expect_interval(x[0], 1, 2);
    expect_interval(x[1], 1, 2);
}

TEST(Reduction, RatioFigure7ShrinksBothCorners) {
    // x in [2, 6], y in [1, 3], y/x in [0.25, 1]: x <= 4y <= 12 keeps x; y >= x/4 >= 0.5, y <= x;
    // x >= y >= 1 with y <= 3: x in [2, 6] since 3 >= x/4 needs x <= 12. y in [1, 3].
    // Tighten instead with y/x in [0.75, 1]: y >= 0.75 x >= 1.5 -> y in [1.5, 3], x <= y/0.75 <= 4.
    Constraint c = make(ConstraintKind::Ratio, 2, {0.75, 1});
    Interval x[2] = {{1, 3}, {2, 6}};
    Interval r;
    ASSERT_TRUE(reduce_constraint(c, x, r, 1));
    expect_interval(x[0], 1.5, 3);
    expect_interval(x[1], 2, 4);
}

TEST(Reduction, RatioFigure7Empty) {
    // y/x at most 20/1 = 20 ... choose y in [10, 20], x in [1, 2], y/x in [1, 3] -> max 6 < 10: empty.
    Constraint c = make(ConstraintKind::Ratio, 2, {1, 3});
    Interval x[2] = {{10, 20}, {1, 2}};
    Interval r;
    EXPECT_FALSE(reduce_constraint(c, x, r, 1));
}

TEST(Reduction, RatioWithDenominatorThroughZero) {
    // y in [-4, 4], x in [-1, 2], y/x in [1, 2] (linear reading: x>=0: x<=y<=2x; x<=0: 2x<=y<=x).
    // Reachable y: x in [0,2] gives [0,4]; x in [-1,0] gives [-2,0]. So y in [-2, 4], x in [-1, 2].
    Constraint c = make(ConstraintKind::Ratio, 2, {1, 2});
    Interval x[2] = {{-4, 4}, {-1, 2}};
    Interval r;
    ASSERT_TRUE(reduce_constraint(c, x, r, 1));
    expect_interval(x[0], -2, 4);
    expect_interval(x[1], -1, 2);
}

TEST(Reduction, SpeedQuotient) {
    // (v1 - v0) / (t1 - t0) in [-0.1, 0.1], t0 = 0, t1 in [5, 10], v0 = 0, v1 in [0, 5]
    // -> v1 <= 0.1 * 10 = 1; t1 >= v1/0.1 has no effect since v1 may be 0.
    Constraint c = make(ConstraintKind::Quotient, 4, {-0.1, 0.1});
    Interval x[4] = {{0, 5}, {0, 0}, {5, 10}, {0, 0}};
    Interval r;
    ASSERT_TRUE(reduce_constraint(c, x, r, 1));
    expect_interval(x[0], 0, 1);
    expect_interval(x[2], 5, 10);
    // Now v1 >= 0.8 forces t1 >= 8.
    Interval y[4] = {{0.8, 5}, {0, 0}, {5, 10}, {0, 0}};
    ASSERT_TRUE(reduce_constraint(c, y, r, 1));
    expect_interval(y[0], 0.8, 1);
    expect_interval(y[2], 8, 10);
}

TEST(Reduction, DurationRatioWithSharedVariable) {
    // (t2 - t1) / (t1 - t0) in [1, 1] (equal durations), t0 = 0, t1 in [0, 10], t2 = 8:
    // t1 = 4 exactly.
    Constraint c = make(ConstraintKind::Quotient, 4, {1, 1});
    c.vars = {2, 1, 1, 0};
    Interval x[4] = {{8, 8}, {0, 10}, {0, 10}, {0, 0}};
    Interval r;
    ASSERT_TRUE(reduce_constraint(c, x, r, 1));
    expect_interval(x[1], 4, 4);
    expect_interval(x[2], 4, 4);
}

TEST(Reduction, DurationsOfADurationRatioAreWholeTimeSteps) {
    // (t1 - t0) / (t3 - t2) in [3.79, 3.89] with t1 - t0 = 4: t3 - t2 would lie in
    // [1.028, 1.055], where no difference of two frames lies, however wide t2 and t3 are.
    Constraint c = make(ConstraintKind::Quotient, 4, {3.79, 3.89});
    ConstraintCore core = ConstraintCore::of(c);
    core.time_slots = 0xF;
    Interval x[4] = {{20, 20}, {16, 16}, {-1e6, 1e6}, {-1e6, 1e6}};
    EXPECT_FALSE(reduce_basic(core, x, nullptr, 1));
    // With [3.9, 4.1] the durations are 1: t3 - t2 = 1 keeps both wide but possible.
    core.hi = 4.1;
    core.lo = 3.9;
    Interval y[4] = {{20, 20}, {16, 16}, {-1e6, 1e6}, {-1e6, 1e6}};
    ASSERT_TRUE(reduce_basic(core, y, nullptr, 1));
    expect_interval(y[2], -1e6 + 1, 1e6);
    expect_interval(y[3], -1e6, 1e6 - 1);
}

TEST(Reduction, ASpeedOverWholeFramesBoundsItsValuesByTheLastWholeFrame) {
    // (v1 - v0) / (t1 - t0) = 0.1, v1 in [0, 0.35], t1 in [0, 10], v0 = t0 = 0: t1 - t0 is a
    // whole number of frames from 1 to 3, so v1 lies in [0.1, 0.3]; the values' difference is
    // not rounded to frames.
    Constraint s = make(ConstraintKind::Quotient, 4, {0.1, 0.1});
    ConstraintCore speed = ConstraintCore::of(s);
    speed.time_slots = 0xC;
    Interval x[4] = {{0, 0.35}, {0, 0}, {0, 10}, {0, 0}};
    ASSERT_TRUE(reduce_basic(speed, x, nullptr, 1));
    expect_interval(x[0], 0.1, 0.3);
    expect_interval(x[2], 1, 3);
    // v1 - v0 = 0.25 needs 2.5 frames: none.
    Interval y[4] = {{0.25, 0.25}, {0, 0}, {0, 10}, {0, 0}};
    EXPECT_FALSE(reduce_basic(speed, y, nullptr, 1));
}

TEST(Reduction, GeneralExpressionHc4) {
    // v0 + 2 * v1 in [4, 4], v0 in [0, 10], v1 in [0, 10] -> v0 in [0, 4], v1 in [0, 2].
    auto e = std::make_shared<Expr>();
    int a = e->variable(0), b = e->variable(1), two = e->constant(2);
    int prod = e->binary(ExprOp::Mul, two, b);
    e->binary(ExprOp::Add, a, prod);
    Constraint c = make(ConstraintKind::General, 2, {4, 4});
    c.expr = e;
    Interval x[2] = {{0, 10}, {0, 10}};
    Interval r;
    ASSERT_TRUE(reduce_constraint(c, x, r, 1));
    expect_interval(x[0], 0, 4);
    expect_interval(x[1], 0, 2);
    double p[2] = {2, 1};
    EXPECT_TRUE(c.satisfied(p));
    double q[2] = {2, 2};
    EXPECT_FALSE(c.satisfied(q));
}

TEST(Reduction, PointSolutionsSurviveFloatingPoint) {
    // (v1 - v0) / (t1 - t0) = 0.1 with v1 = 0.3, v0 = 0, t1 - t0 = 3: 0.1 * 3 is 0.30000000000000004.
    Constraint c = make(ConstraintKind::Quotient, 4, {0.1, 0.1});
    Interval x[4] = {{0.3, 0.3}, {0, 0}, {3, 3}, {0, 0}};
    Interval r;
    EXPECT_TRUE(reduce_constraint(c, x, r, 1));
    Constraint d = make(ConstraintKind::Difference, 2, {0.3, 0.3});
    Interval y[2] = {{0.1 + 0.2, 0.1 + 0.2}, {0, 0}};
    EXPECT_TRUE(reduce_constraint(d, y, r, 1));
}
