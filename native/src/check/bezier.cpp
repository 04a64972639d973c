#include "check/bezier.hpp"

#include <cfloat>
#include <cmath>

namespace mien {

namespace {

// Power-basis coefficients of one coordinate: p(s) = c0 + c1 s + c2 s^2 + c3 s^3.
struct Cubic {
    double c0, c1, c2, c3;
    Cubic(double p0, double p1, double p2, double p3)
        : c0(p0), c1(3 * (p1 - p0)), c2(3 * (p0 - 2 * p1 + p2)), c3(p3 - p0 + 3 * (p1 - p2)) {}
    double at(double s) const { return c0 + s * (c1 + s * (c2 + s * c3)); }
};

// Blender returns the key's value when the key, both handles and the next key are level.
bool flat(const BezierSegment& g) {
    return std::fabs(g.y0 - g.y3) < FLT_EPSILON && std::fabs(g.y1 - g.y2) < FLT_EPSILON &&
           std::fabs(g.y2 - g.y3) < FLT_EPSILON;
}

}  // namespace

BezierSegment corrected(const BezierSegment& segment) {
    BezierSegment g = segment;
    const double h1x = g.x0 - g.x1, h1y = g.y0 - g.y1;
    const double h2x = g.x3 - g.x2, h2y = g.y3 - g.y2;
    const double len = g.x3 - g.x0;
    const double len1 = std::fabs(h1x), len2 = std::fabs(h2x);
    if (len1 + len2 == 0) return g;
    if (len1 > len) {
        double fac = len / len1;
        g.x1 = g.x0 - fac * h1x;
        g.y1 = g.y0 - fac * h1y;
    }
    if (len2 > len) {
        double fac = len / len2;
        g.x2 = g.x3 - fac * h2x;
        g.y2 = g.y3 - fac * h2y;
    }
    return g;
}

double bezier_value(const BezierSegment& segment, double t) {
    if (flat(segment)) return segment.y0;
    BezierSegment g = corrected(segment);
    Cubic x(g.x0, g.x1, g.x2, g.x3), y(g.y0, g.y1, g.y2, g.y3);
    if (t <= g.x0) return g.y0;
    if (t >= g.x3) return g.y3;
    // x(s) is monotone on [0, 1]: bisect for x(s) = t.
    double lo = 0, hi = 1;
    for (int i = 0; i < 64; ++i) {
        double mid = 0.5 * (lo + hi);
        (x.at(mid) < t ? lo : hi) = mid;
    }
    return y.at(0.5 * (lo + hi));
}

void bezier_extremes(const BezierSegment& segment, std::vector<double>& frames, std::vector<double>& values) {
    if (flat(segment)) return;
    BezierSegment g = corrected(segment);
    Cubic x(g.x0, g.x1, g.x2, g.x3), y(g.y0, g.y1, g.y2, g.y3);
    // y'(s) = a s^2 + b s + c.
    const double a = 3 * y.c3, b = 2 * y.c2, c = y.c1;
    double roots[2];
    int n = 0;
    const double scale = std::fabs(a) + std::fabs(b) + std::fabs(c);
    if (scale == 0) return;
    if (std::fabs(a) <= 1e-12 * scale) {
        if (b != 0) roots[n++] = -c / b;
    } else {
        double d = b * b - 4 * a * c;
        if (d < 0) return;  // y' keeps its sign: monotone
        double q = -0.5 * (b + std::copysign(std::sqrt(d), b));
        roots[n++] = q / a;
        if (q != 0) roots[n++] = c / q;
    }
    if (n == 2 && roots[1] < roots[0]) std::swap(roots[0], roots[1]);
    constexpr double kEnd = 1e-9;  // the keys themselves are checked as keys
    for (int i = 0; i < n; ++i) {
        double s = roots[i];
        if (!(s > kEnd && s < 1 - kEnd)) continue;
        double t = x.at(s);
        if (!(t > g.x0 && t < g.x3)) continue;
        if (!frames.empty() && !(t > frames.back())) continue;  // keep frames strictly increasing
        frames.push_back(t);
        values.push_back(y.at(s));
    }
}

}  // namespace mien
