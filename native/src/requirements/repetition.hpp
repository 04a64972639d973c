// Repetition (paper 3.6): an expression inserted again and again over a range of frames (a
// blink every few seconds, a viseme cycle), each occurrence an expression action of its own
// with its own seed, and the spacing of consecutive occurrences itself a requirement (a local
// time difference between their first keys), so they stay valid when keys are moved later.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/conflict.hpp"
#include "core/edit.hpp"
#include "core/model.hpp"
#include "core/solver.hpp"
#include "requirements/state.hpp"

namespace mien {

struct RepeatSpec {
    std::string expression;
    double from = 0, to = 0;                  // frames: occurrences start within [from, to]
    double min_interval = 0, max_interval = 0;  // frames between consecutive starts
    Choice choice = Choice::Default;  // Default: every interval the middle one; Random: seeded
    uint64_t seed = 0;
    double intensity = 1;
    // Each occurrence first removes the keys of its channels within its span (per channel, from
    // its first to its last key there): a capture keyed on every frame makes room for it.
    bool replace_keys = false;
};

struct RepeatResult {
    std::vector<int64_t> actions;
    std::vector<RequirementId> spacing;  // between action i and i + 1
    std::vector<double> starts;
};

// Throws as insert_action does, naming the occurrence that could not be made valid.
RepeatResult repeat_expression(Model& model, RequirementsState& state, const RepeatSpec& spec, BlockingPolicy policy,
                               Conflict& conflict);

// The seed of occurrence `index` of a repetition seeded with `seed` (SplitMix64).
uint64_t occurrence_seed(uint64_t seed, uint64_t index);

}  // namespace mien
