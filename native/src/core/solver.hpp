// Find_Solution (paper 3.3-3.4): extend a partial instantiation to a complete one by choosing
// a variable, choosing a value, and propagating. Propagation alone does not rule out dead ends
// once ratio or speed constraints form cycles, so choices are undone on failure: the search
// branches on the preferred value, then on the two sides of it (the two halves of the one side
// when the value is at an end of its domain), which is complete on the grid.
#pragma once

#include <cstdint>
#include <random>
#include <vector>

#include "core/domain_store.hpp"
#include "core/propagator.hpp"

namespace mien {

enum class Choice : uint8_t { Default, Random, Best };

struct SolveRequest {
    Choice choice = Choice::Default;
    uint64_t seed = 0;
    int64_t budget = 200000;  // choice points before giving up
    // Variables to instantiate, most important first (the order is the variable choice).
    std::vector<VarId> order;
    // Preferred grid index per variable in `order` (Default/Best); ignored for Random.
    std::vector<int64_t> preferred;
    // How many places of `order` ahead of the variable being chosen propagation reaches
    // (Propagator::set_horizon): keeps a search in time order linear in the take's length.
    // The answer does not depend on it (only how early a dead end shows); 0 is unlimited.
    uint32_t horizon = 2048;
};

enum class SolveStatus : uint8_t { Solved, NoSolution, GaveUp };

struct SolveResult {
    SolveStatus status = SolveStatus::NoSolution;
    ConstraintId failed = kNoConstraint;  // a constraint that failed last, for explanations
    int64_t nodes = 0;
};

// Instantiates every variable of request.order in `store` (which must already be propagated
// to a fixpoint). On success every listed variable is a point in the store; on failure the
// store is undone to the state it was given in.
SolveResult find_solution(const Model& model, DomainStore& store, Propagator& propagator,
                          const SolveRequest& request);

}  // namespace mien
