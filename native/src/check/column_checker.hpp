// Checking a take held as columns (check/take_columns.hpp) without building its keys into the
// engine's model: each posed requirement's template is evaluated directly over the columns,
// tuple by tuple, as Model::expand would make its constraints, and the report is the one
// check_model gives on the model with the keys (same records, same order, same counts).
//
// `model` holds the take's channels and the loaded requirements, and of the take's keys only
// `named`, the keys local requirements name (check/local_keys.hpp), set in that order: the
// requirements are read from it, the keys from the columns. A key's CP id in the report is the
// one the engine gives it when all the channels' keys are set in channel order on an empty
// model (channel * rows + row). Templates over CPs the model does not hold as named keys
// (expression actions) need the engine: column_check_unsupported says so, and the caller
// checks that take with the engine.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "check/checker.hpp"
#include "check/local_keys.hpp"
#include "check/take_columns.hpp"

namespace mien {

// Why the take cannot be checked on columns ("" when it can): a template over CPs that are not
// named keys, or a model whose channels and keys are not the take's (`named`, in CP id order).
std::string column_check_unsupported(const Model& model, const TakeColumns& take, const std::vector<ColumnKey>& named);

struct ColumnCheck {
    CheckReport report;
    // Per requirement slot: the constraints its template makes on the take (what the engine's
    // constraints_of_requirement counts).
    std::vector<size_t> constraints;
};

// Precondition: column_check_unsupported(model, take, named) is empty.
ColumnCheck check_columns(const Model& model, const TakeColumns& take, const std::vector<ColumnKey>& named,
                          const CheckOptions& options = {});

}  // namespace mien
