// Requirement files and expression files (TOML): parsing, mapping to core requirements and
// templates, and expression actions (paper 2.2-2.3, 3.4). Every error is an Error whose message
// starts with "origin:line:column: ". Functions that change the model may leave it half-changed
// when they throw; the C ABI wraps them in mien::transactional, which rolls back.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/model.hpp"
#include "core/repair.hpp"
#include "core/solver.hpp"
#include "requirements/constraint_text.hpp"
#include "requirements/state.hpp"

namespace mien {

// Load (or reload: a text with the same origin replaces the earlier one) a requirement file.
// `locals` (restoring a state) binds its local requirements, in file order, to saved CPs.
void load_requirements(Model& model, RequirementsState& state, const std::string& text, const std::string& origin,
                       const std::vector<LocalBinding>* locals = nullptr);
// Remove every requirement a loaded text produced, and the text.
void unload_requirements(Model& model, RequirementsState& state, const std::string& origin);

// Parse an expression file (no model needed).
ExpressionDef parse_expression(const std::string& text, const std::string& origin);
// Check that the expression can be solved at this model's frame rate and grid (default action,
// start fixed) and fill its duration range. Throws Error(PARSE) naming the failing constraint.
void prepare_expression(const ModelOptions& options, ExpressionDef& def);

// Constraints from elsewhere over the expression's CPs (expression rules of requirement files).
struct ExtraConstraints {
    const std::vector<PlacedConstraint>* constraints;
    const std::string* origin;
};

// A solved expression action: per CP (flattened order) its time relative to the start (frames)
// and its value at full intensity.
struct ActionSolution {
    std::vector<double> times, values;
};
// Solve the expression's own CSP in a scratch model. The value grid is the model's divided by
// the intensity, so scaled values land on the model's grid.
ActionSolution solve_expression(const ExpressionDef& def, const ModelOptions& options, Choice choice, uint64_t seed,
                                double intensity, const std::vector<ExtraConstraints>& extra);

// The expression's constraints over an action's CPs, scaled for the intensity (values of the
// action are neutral + intensity * (v - neutral)).
std::vector<ConstraintPattern> expression_patterns(const ExpressionDef& def, const std::vector<PlacedConstraint>& cs,
                                                   double fps, double intensity, const std::vector<double>& neutrals,
                                                   const std::string& origin);

// Insert an action: solve, insert CPs, add the Fixed requirement (scope Expression) and the
// matching expression rules, then settle the animation under the policy.
int64_t insert_action(Model& model, RequirementsState& state, const std::string& expression, double start,
                      Choice choice, uint64_t seed, double intensity, BlockingPolicy policy, Conflict& conflict);
// Bind an action to CPs that exist already (restore): adds its requirements, moves nothing.
void bind_action(Model& model, RequirementsState& state, ExpressionAction action);
void remove_action(Model& model, RequirementsState& state, int64_t id);

// Channels of an expression resolved through the rig map (throws NOT_FOUND naming the file).
std::vector<ChannelId> resolve_expression_channels(const Model& model, const RequirementsState& state,
                                                   const ExpressionDef& def);

// Local constraints (mien_local_add kinds). Adds the requirement, no repair.
RequirementId add_local(Model& model, RequirementsState& state, const std::string& name, int32_t kind,
                        const std::vector<CpId>& cps, double lo, double hi);

std::string format_position(const std::string& origin, int line, int column);

// How a CP reference ("jawOpen@48", "jawOpen@1.5s") is read. Its time as a frame: seconds
// count from `origin` (a take's first frame), frames are frames as shown.
double frame_of(const Quantity& q, double fps, double origin);
// How far from that time the key it names may lie: half a frame, or half the time grid when
// that is coarser (a capture's samples keep their own times, between frames).
double cp_reference_tolerance(const ModelOptions& options);

}  // namespace mien
