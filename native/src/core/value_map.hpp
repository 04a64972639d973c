// The bilinear value map of copy and paste between channels of different profiles (paper 3.6):
// a value is mapped piecewise linearly so that the source channel's minimum, neutral and
// maximum land exactly on the target's.
#pragma once

namespace mien {

// A channel's value profile: its slider range and its rest value, min <= neutral <= max.
struct ChannelProfile {
    double min = 0, neutral = 0, max = 1;
};

// Throws Error(INVALID_ARGUMENT) naming `what` unless the numbers are finite and ordered.
void check_profile(const ChannelProfile& p, const char* what);

// The stretch of a value's side of the neutral from `from` to `to`: (to.max - to.neutral) /
// (from.max - from.neutral) above the neutral, the same with the minimums below it. A side of
// zero width in the source (a neutral at its minimum) has factor 0: nothing lies there to keep.
double side_factor(const ChannelProfile& from, const ChannelProfile& to, double value);

// neutral -> neutral, min -> min, max -> max, linear on each side of the neutral and
// non-decreasing throughout. Values outside the source range continue the line of their side.
double map_value(const ChannelProfile& from, const ChannelProfile& to, double value);

}  // namespace mien
