// The whole take solved at once (mien_solve): a complete solution of every requirement, the
// kept variables held where they are.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "core/edit.hpp"
#include "core/model.hpp"
#include "core/solver.hpp"

namespace mien {

// Find a complete solution for the whole model (mien_solve): every variable free except the
// `kept` ones, which keep their current values (a repair that leaves protected keys alone).
// Best keeps values closest to the current animation.
std::unique_ptr<Edit> solve_model(Model& model, Choice choice, uint64_t seed, Conflict& conflict,
                                  const std::vector<VarId>& kept = {});

}  // namespace mien
