// Native evaluation of Blender's Bezier segments (between-key check). Agreement with
// Blender's own evaluation is tested on scenes in tests/check (BlendTests).
#include <gtest/gtest.h>

#include <vector>

#include "check/bezier.hpp"

namespace mien {
namespace {

TEST(Bezier, HumpPeaksAtItsTop) {
    // Handles at a third and two thirds: x(s) is linear, y(s) = 3 s (1 - s) peaks 0.75 mid-way.
    BezierSegment g{0, 0, 10.0 / 3, 1, 20.0 / 3, 1, 10, 0};
    std::vector<double> frames, values;
    bezier_extremes(g, frames, values);
    ASSERT_EQ(frames.size(), 1u);
    EXPECT_NEAR(frames[0], 5, 1e-12);
    EXPECT_NEAR(values[0], 0.75, 1e-12);
    EXPECT_NEAR(bezier_value(g, 5), 0.75, 1e-12);
    EXPECT_NEAR(bezier_value(g, 2.5), 3 * 0.25 * 0.75, 1e-12);
}

TEST(Bezier, AsymmetricOvershootFindsTheExactPeak) {
    BezierSegment g{11, 0.9, 13, 1.2, 19.5, 1.15, 21, 0.9};
    std::vector<double> frames, values;
    bezier_extremes(g, frames, values);
    ASSERT_EQ(frames.size(), 1u);
    // The peak is the largest value of the curve: no frame between the keys is higher.
    double best = 0, best_t = 0;
    for (int i = 0; i <= 100000; ++i) {
        double t = 11 + 10.0 * i / 100000;
        double v = bezier_value(g, t);
        if (v > best) best = v, best_t = t;
    }
    EXPECT_NEAR(values[0], best, 1e-9);
    EXPECT_NEAR(frames[0], best_t, 1e-3);
    EXPECT_GT(values[0], 0.95);
    EXPECT_NE(frames[0], 16.0);  // not the middle: the handles differ
}

TEST(Bezier, SShapeHasAMaximumAndAMinimum) {
    BezierSegment g{0, 0.5, 4, 1.5, 6, -0.5, 10, 0.5};
    std::vector<double> frames, values;
    bezier_extremes(g, frames, values);
    ASSERT_EQ(frames.size(), 2u);
    EXPECT_LT(frames[0], frames[1]);
    EXPECT_GT(values[0], 0.5);
    EXPECT_LT(values[1], 0.5);
    EXPECT_NEAR(values[0] - 0.5, 0.5 - values[1], 1e-12);  // point-symmetric about the middle
}

TEST(Bezier, MonotoneAndFlatSegmentsHaveNoExtreme) {
    std::vector<double> frames, values;
    bezier_extremes({0, 0, 1, 0, 2, 1, 3, 1}, frames, values);        // auto-clamped ease in/out
    bezier_extremes({0, 0.5, 1, 0.5, 2, 0.5, 3, 0.5}, frames, values);  // level
    EXPECT_TRUE(frames.empty());
    EXPECT_EQ(bezier_value({0, 0.5, 1, 0.5, 2, 0.5, 3, 0.5}, 1.3), 0.5);
}

TEST(Bezier, HandlesLongerThanTheSegmentAreShortenedAsBlenderDoes) {
    // The left key's handle reaches 20 frames ahead over a 10-frame segment: scaled by 1/2.
    BezierSegment g{0, 0, 20, 2, 10, 0, 10, 0};
    BezierSegment c = corrected(g);
    EXPECT_DOUBLE_EQ(c.x1, 10);
    EXPECT_DOUBLE_EQ(c.y1, 1);
    EXPECT_DOUBLE_EQ(c.x2, 10);  // zero-length handle: unchanged
    std::vector<double> frames, values;
    bezier_extremes(g, frames, values);
    ASSERT_EQ(frames.size(), 1u);
    // Corrected control values 0, 1, 0, 0: y(s) = 3 s (1 - s)^2, whose top is at s = 1/3, 4/9.
    EXPECT_NEAR(values[0], 4.0 / 9, 1e-12);
    EXPECT_NEAR(bezier_value(g, frames[0]), values[0], 1e-9);
}

TEST(Bezier, FramesOfSeveralSegmentsStayIncreasing) {
    std::vector<double> frames, values;
    bezier_extremes({0, 0, 10.0 / 3, 1, 20.0 / 3, 1, 10, 0}, frames, values);
    bezier_extremes({10, 0, 40.0 / 3, 1, 50.0 / 3, 1, 20, 0}, frames, values);
    EXPECT_EQ(frames, (std::vector<double>{5, 15}));
}

}  // namespace
}  // namespace mien
