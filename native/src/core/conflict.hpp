// Why a change has no acceptable repair: the conflict reported to the user, the minimal
// conflicting subset of requirements behind it, and the texts that name keys and requirements.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/model.hpp"

namespace mien {

// Why an edit or a requirement has no acceptable repair.
struct Conflict {
    std::string message;
    std::vector<RequirementId> requirements;  // a minimal conflicting subset
    std::vector<CpId> cps;                    // the CPs the change set
    bool involves_change = false;             // the user's change / blocking is part of it
};

// Budget for the small searches that test subsets of requirements.
inline constexpr int64_t kExplainBudget = 2000;

// A minimal subset of requirements that has no solution with the set variables at the given
// values, the free variables free and every other variable blocked at its current value
// (deletion filtering over requirements). The built-in ordering always takes part. Empty if
// the problem is solvable with every requirement.
std::vector<RequirementId> minimal_conflict(const Model& model, const std::vector<std::pair<VarId, int64_t>>& set_values,
                                            const std::vector<VarId>& free_vars, int64_t budget);

// No result holds exactly: the conflict names the constraint's requirement and the protected
// value next to it.
Conflict inexact_conflict(const Model& model, ConstraintId c);

// "'name' key at frame t", and requirement labels joined by "; ", for conflict messages.
std::string describe_cp(const Model& m, CpId id);
std::string join_requirements(const Model& m, const std::vector<RequirementId>& ids);

}  // namespace mien
