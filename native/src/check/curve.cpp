#include "check/curve.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <utility>
#include <vector>

#include "check/bezier.hpp"
#include "core/error.hpp"

namespace mien {

namespace {

[[noreturn]] void bad(const std::string& what, const std::string& problem) {
    fail(MIEN_ERROR_INVALID_ARGUMENT, what + ": " + problem);
}

bool is_bezier(const CurveView& c, size_t k) {
    return !c.interpolation.empty() && k + 1 < c.keys() && c.interpolation[k] == MIEN_INTERP_BEZIER;
}

}  // namespace

void validate_curve(const CurveView& c, const std::string& what) {
    const size_t n = c.keys();
    if (c.co.size() % 2 || c.samples.size() % 2) bad(what, "co and samples hold (frame, value) pairs: an even count");
    if (!c.interpolation.empty() && c.interpolation.size() != n)
        bad(what, fmt::format("{} interpolation values for {} keys", c.interpolation.size(), n));
    for (const auto& [h, name] : {std::pair{c.handle_left, "handle_left"}, std::pair{c.handle_right, "handle_right"}})
        if (!h.empty() && h.size() != 2 * n) bad(what, fmt::format("{} holds {} numbers for {} keys, not {}", name, h.size(), n, 2 * n));
    for (size_t i = 0; i < c.co.size(); ++i)
        if (!std::isfinite(c.co[i]))
            bad(what, fmt::format("key {}: its {} is not a finite number ({})", i / 2, i % 2 ? "value" : "frame", c.co[i]));
    for (size_t k = 1; k < n; ++k)
        if (!(c.co[2 * k] > c.co[2 * k - 2]))
            bad(what, fmt::format("key {} at frame {} is not after key {} at frame {}: keys must be in time order, "
                                  "at distinct frames",
                                  k, c.co[2 * k], k - 1, c.co[2 * k - 2]));
    for (size_t k = 0; k < c.interpolation.size(); ++k)
        if (c.interpolation[k] < 0)
            bad(what, fmt::format("key {}: interpolation {} is not one of Blender's (0 constant, 1 linear, 2 Bezier, "
                                  "3 and up easing)",
                                  k, c.interpolation[k]));
    bool bezier = false;
    for (size_t k = 0; k + 1 < n; ++k) bezier = bezier || is_bezier(c, k);
    if (bezier && (c.handle_left.empty() || c.handle_right.empty()))
        bad(what, "it has Bezier segments but no handles (handle_left and handle_right are needed)");
    auto finite = [&](std::span<const double> xs, const char* name) {
        for (size_t i = 0; i < xs.size(); ++i)
            if (!std::isfinite(xs[i]))
                bad(what, fmt::format("key {}: the {} of its {} is not a finite number ({})", i / 2, i % 2 ? "value" : "frame",
                                      name, xs[i]));
    };
    finite(c.handle_left, "left handle");
    finite(c.handle_right, "right handle");
    for (size_t k = 0; k + 1 < n; ++k) {
        if (!is_bezier(c, k)) continue;
        if (c.handle_right[2 * k] < c.co[2 * k])
            bad(what, fmt::format("key {}: its right handle at frame {} is before the key at frame {}: a Bezier "
                                  "handle must point into its segment",
                                  k, c.handle_right[2 * k], c.co[2 * k]));
        if (c.handle_left[2 * k + 2] > c.co[2 * k + 2])
            bad(what, fmt::format("key {}: its left handle at frame {} is after the key at frame {}: a Bezier "
                                  "handle must point into its segment",
                                  k + 1, c.handle_left[2 * k + 2], c.co[2 * k + 2]));
    }
    for (size_t i = 0; i < c.samples.size(); ++i)
        if (!std::isfinite(c.samples[i]))
            bad(what, fmt::format("sample {}: its {} is not a finite number ({})", i / 2, i % 2 ? "value" : "frame",
                                  c.samples[i]));
    for (size_t i = 2; i < c.samples.size(); i += 2)
        if (!(c.samples[i] > c.samples[i - 2]))
            bad(what, fmt::format("sample {} at frame {} is not after sample {} at frame {}: sample frames must be "
                                  "strictly increasing",
                                  i / 2, c.samples[i], i / 2 - 1, c.samples[i - 2]));
}

CheckSamples curve_samples(const CurveView& c) {
    std::vector<std::pair<double, double>> points;
    points.reserve(c.samples.size() / 2);
    for (size_t i = 0; i + 1 < c.samples.size(); i += 2) points.emplace_back(c.samples[i], c.samples[i + 1]);
    std::vector<double> frames, values;
    for (size_t k = 0; k + 1 < c.keys(); ++k) {
        if (!is_bezier(c, k)) continue;
        BezierSegment g{c.co[2 * k],           c.co[2 * k + 1],           c.handle_right[2 * k], c.handle_right[2 * k + 1],
                        c.handle_left[2 * k + 2], c.handle_left[2 * k + 3], c.co[2 * k + 2],       c.co[2 * k + 3]};
        frames.clear();
        values.clear();
        bezier_extremes(g, frames, values);
        for (size_t i = 0; i < frames.size(); ++i) points.emplace_back(frames[i], values[i]);
    }
    std::sort(points.begin(), points.end());
    CheckSamples out;
    for (const auto& [t, v] : points) {
        if (!out.times.empty() && !(t > out.times.back())) continue;
        out.times.push_back(t);
        out.values.push_back(v);
    }
    return out;
}

}  // namespace mien
