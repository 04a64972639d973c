// Bezier segments of Blender F-curves, evaluated natively for the between-key check:
// where a value requirement can fail between two keys, the curve's exact peaks.
//
// A segment runs from a key (x0, y0) through its right handle (x1, y1) and the next key's
// left handle (x2, y2) to that key (x3, y3). Blender first shortens a handle that reaches past
// the other key in time (BKE_fcurve_correct_bezpart), then, for a frame t, solves x(s) = t for
// the curve parameter s and returns y(s). With both handles inside [x0, x3] in time, x(s) is
// monotone, so the curve's extreme values between the keys are y at the roots of y'(s) = 0.
#pragma once

#include <vector>

namespace mien {

struct BezierSegment {
    double x0 = 0, y0 = 0;  // left key
    double x1 = 0, y1 = 0;  // left key's right handle
    double x2 = 0, y2 = 0;  // right key's left handle
    double x3 = 0, y3 = 0;  // right key
};

// Blender's handle correction: a handle longer in time than the segment is scaled down to it.
BezierSegment corrected(const BezierSegment& segment);

// The curve's value at frame t in [x0, x3], as Blender evaluates it (after correction).
double bezier_value(const BezierSegment& segment, double t);

// Appends the frame and value of every interior extreme of the (corrected) curve: the points
// strictly between the keys where it turns. Nothing for a flat or monotone segment.
void bezier_extremes(const BezierSegment& segment, std::vector<double>& frames, std::vector<double>& values);

}  // namespace mien
