// Extended real intervals [lo, hi] (either end may be infinite), and the grids that
// discretise variable domains (paper 3.2: [p, p+q, ..., p+nq]).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

namespace mien {

inline constexpr double kInf = std::numeric_limits<double>::infinity();

struct Interval {
    double lo = -kInf;
    double hi = kInf;

    static constexpr Interval all() { return {-kInf, kInf}; }
    static constexpr Interval point(double x) { return {x, x}; }
    static constexpr Interval empty_set() { return {kInf, -kInf}; }

    bool empty() const { return !(lo <= hi); }
    bool contains(double x) const { return lo <= x && x <= hi; }
    bool contains(double x, double tolerance) const { return lo - tolerance <= x && x <= hi + tolerance; }
    Interval intersect(Interval o) const { return {std::max(lo, o.lo), std::min(hi, o.hi)}; }
    // Intersection that treats intervals a rounding error apart as touching: reductions
    // compute bounds in floating point, and a point solution such as 0.1 * 3 = 0.3 must not be
    // lost to the last bit.
    Interval meet(Interval o) const {
        Interval r = intersect(o);
        if (r.empty() && !std::isnan(r.lo) && !std::isnan(r.hi)) {
            const double scale = std::max({1.0, std::fabs(r.lo), std::fabs(r.hi)});
            if (std::isfinite(scale) && r.lo - r.hi <= 1e-9 * scale) {
                const double mid = 0.5 * (r.lo + r.hi);
                return {mid, mid};
            }
        }
        return r;
    }
    bool operator==(const Interval&) const = default;
};

// A grid {k * step : k integer}. Domains are stored as integer index ranges, which makes
// propagation terminate and comparisons exact.
struct Grid {
    double step = 1.0;
    double inverse = 1.0;  // 1 / step: index arithmetic multiplies instead of dividing

    Grid() = default;
    explicit Grid(double s) : step(s), inverse(1.0 / s) {}

    // Smallest grid index >= x (with a tolerance so that values computed in floating point
    // that are a rounding error away from a grid point count as that point). Infinities
    // clamp to the extreme indices (clamp_index sees them as out of range).
    int64_t ceil_index(double x) const { return clamp_index(x * inverse - kSnap, +1); }
    int64_t floor_index(double x) const { return clamp_index(x * inverse + kSnap, -1); }
    int64_t nearest_index(double x) const { return clamp_index(std::nearbyint(x * inverse)); }
    double value(int64_t index) const { return static_cast<double>(index) * step; }

    // Indices are kept well inside int64 so that sums of a few of them cannot overflow.
    static constexpr int64_t kMaxIndex = int64_t{1} << 52;
    static constexpr int64_t kMinIndex = -kMaxIndex;

private:
    static constexpr double kSnap = 1e-7;
    // Rounds q up (direction +1) or down (-1) to an index. Truncation plus a correction
    // instead of std::ceil/std::floor, which are library calls on baseline x86-64 and sit on
    // the propagation's hottest path.
    static int64_t clamp_index(double q, int direction) {
        if (!(q < static_cast<double>(kMaxIndex))) return kMaxIndex;  // also NaN
        if (q <= static_cast<double>(kMinIndex)) return kMinIndex;
        auto i = static_cast<int64_t>(q);  // toward zero
        const auto t = static_cast<double>(i);
        if (direction > 0 && t < q) ++i;
        if (direction < 0 && t > q) --i;
        return i;
    }
    static int64_t clamp_index(double r) {
        if (r >= static_cast<double>(kMaxIndex)) return kMaxIndex;
        if (r <= static_cast<double>(kMinIndex)) return kMinIndex;
        return static_cast<int64_t>(r);
    }
};

}  // namespace mien
