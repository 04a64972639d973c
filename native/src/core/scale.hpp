// Scaling a selection of keys in time and in value (paper 3.6), as a repair: the selected keys
// go to their scaled positions, the rest of the animation is repaired under the blocking
// policy, and every posed requirement holds after it (the selection's own expression
// constraints included), or nothing changes.
#pragma once

#include <vector>

#include "core/conflict.hpp"
#include "core/edit.hpp"
#include "core/model.hpp"

namespace mien {

struct ScaleSpec {
    double time_factor = 1, time_pivot = 0;    // t' = pivot + (t - pivot) * factor, factor > 0
    double value_factor = 1, value_pivot = 0;  // v' = pivot + (v - pivot) * factor
    bool value_around_neutral = false;  // each key's pivot is its channel's neutral
    // Uniform: every selected key goes exactly to its scaled place. Fit: only each channel's
    // first and last selected keys do; the keys between prefer their scaled places and are
    // repaired with the rest (so an expression stretched past its limits keeps its onset
    // inside them, as real smiles of different lengths do).
    bool fit = false;
};

// The spec with both factors moved `fraction` of the way from 1 (0: no change, 1: the spec).
ScaleSpec partial(const ScaleSpec& spec, double fraction);

// Scale and repair. With stop_at_boundary a spec that has no repair is approached from 1 as far
// as one exists (to 1/1024 of the way); returns the fraction reached (1: all of it). Throws
// Error(MIEN_ERROR_CONFLICT), `conflict` filled in, when not even a start exists.
double scale_selection(Model& model, const std::vector<CpId>& cps, const ScaleSpec& spec, BlockingPolicy policy,
                       bool stop_at_boundary, Conflict& conflict);

// The factors the selection may be scaled by, time and value separately (the other factor 1),
// as far as `limit` (and 1 / limit) each way, found as scale_selection finds a boundary. The model is not
// changed. A direction with no room at all has its bound at 1.
struct FactorRange {
    double time_lo = 1, time_hi = 1, value_lo = 1, value_hi = 1;
};
FactorRange scale_range(Model& model, const std::vector<CpId>& cps, const ScaleSpec& spec, BlockingPolicy policy,
                        double limit);

}  // namespace mien
