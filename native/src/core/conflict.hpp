// Why a change has no acceptable repair: the conflict reported to the user, the minimal
// conflicting subset of requirements behind it, and the texts that name keys and requirements.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "core/model.hpp"

namespace mien {

// What kind of refusal a conflict is: the caller may answer each differently.
enum class ConflictReason : uint8_t {
    NoRepair,         // no repair exists within the keys the blocking policy lets move
    SearchBudget,     // the search ran out of budget: a repair may exist
    Inexact,          // repairs exist on the grid, none holds exactly next to a protected value
    AlreadyViolated,  // the keys that must stay already break requirements, before any move
    NoSolution,       // the requirements have no solution together (solve, settle)
};
const char* to_string(ConflictReason reason);  // "no_repair", "search_budget", ...

// Why an edit or a requirement has no acceptable repair.
struct Conflict {
    std::string message;
    ConflictReason reason = ConflictReason::NoRepair;
    std::vector<RequirementId> requirements;  // a minimal conflicting subset
    // Per requirement (same order): the keys of the problem its constraints bind, so that a
    // person can find them.
    std::vector<std::vector<CpId>> bound_cps;
    std::vector<CpId> cps;                    // the CPs the change set
    bool involves_change = false;             // the user's change / blocking is part of it
};

// Budget for the small searches that test subsets of requirements.
inline constexpr int64_t kExplainBudget = 2000;

// A minimal subset of requirements that has no solution with the set variables at the given
// values, the free variables free and every other variable blocked at its current value
// (deletion filtering over requirements). The built-in ordering always takes part; when it
// alone leaves no solution, the subset is {kBuiltinOrdering}. Empty only if the problem may be
// solvable with every requirement (a solution was found, or the search gave up). Only the
// constraints `considered` accepts (all when empty) take part.
std::vector<RequirementId> minimal_conflict(const Model& model, const std::vector<std::pair<VarId, int64_t>>& set_values,
                                            const std::vector<VarId>& free_vars, int64_t budget,
                                            const std::function<bool(ConstraintId)>& considered = {});

// No result holds exactly: the conflict names the constraint's requirement and the protected
// value next to it.
Conflict inexact_conflict(const Model& model, ConstraintId c);

// The keys among `cps` that constraints of `requirement` bind (through their time or value).
std::vector<CpId> keys_bound_by(const Model& model, RequirementId requirement, const std::vector<CpId>& cps);

// "'name' key at frame t", and requirement labels joined by "; ", for conflict messages.
std::string describe_cp(const Model& m, CpId id);
std::string join_requirements(const Model& m, const std::vector<RequirementId>& ids);

}  // namespace mien
