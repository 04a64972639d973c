// An F-curve as the host stores it (keys, Bezier handles, the interpolation of each segment)
// turned into the between-key samples the checker reads: the exact extremes of its
// Bezier segments (check/bezier.hpp) merged with the values the host evaluated itself (easing
// modes, F-modified curves). Used by mien_check_curves; mien-check sends its exports there.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>

#include "check/state.hpp"

namespace mien {

struct CurveView {
    std::span<const double> co;              // 2 n: frame, value of each key
    std::span<const double> handle_left;     // 2 n, or empty when no segment is Bezier
    std::span<const double> handle_right;    // 2 n, or empty when no segment is Bezier
    std::span<const int32_t> interpolation;  // n (MIEN_INTERP_*), or empty: no segment evaluated here
    std::span<const double> samples;         // 2 m: frame, value evaluated by the host
    size_t keys() const { return co.size() / 2; }
};

// Checks what mien_check_curves documents (except the comparison with the model's CPs):
// lengths, finite numbers, keys and sample frames strictly increasing, interpolation >= 0,
// handles present and pointing into every Bezier segment. Throws Error
// (MIEN_ERROR_INVALID_ARGUMENT) with "<what>: <the key or sample and what is wrong>".
void validate_curve(const CurveView& curve, const std::string& what);

// The between-key samples of a valid curve: the interior extremes of each Bezier segment and
// the host's samples, by frame, frames strictly increasing (of two at one frame, the smaller
// value is kept). Empty when the curve has neither.
CheckSamples curve_samples(const CurveView& curve);

}  // namespace mien
