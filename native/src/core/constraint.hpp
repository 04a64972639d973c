// The constraint types of the paper's Table 1 and the general monotone constraint, each with
// its inverse reduction function (Definition 2).
#pragma once

#include <array>
#include <cstdint>
#include <string>

#include "core/expr.hpp"
#include "core/interval.hpp"

namespace mien {

using VarId = uint32_t;
using ConstraintId = uint32_t;
using RequirementId = int64_t;

inline constexpr ConstraintId kNoConstraint = UINT32_MAX;
inline constexpr RequirementId kBuiltinOrdering = -1;  // the implicit ordering of a channel's CPs
// A constraint counts as broken by an animation beyond this (Constraint::satisfied's tolerance):
// keys come back from Blender as float32, so a key put exactly on a bound reads 1e-8 past it.
inline constexpr double kBrokenTolerance = 1e-6;

enum class ConstraintKind : uint8_t {
    Range,        // x0 in I                                   (Ia, Ib)
    Difference,   // x0 - x1 in I                              (IIa, IIb, ordering)
    Ratio,        // x0 / x1 in I, read as x0 in I * x1         (IV); x1 = 0 forces x0 = 0
    Quotient,     // (x0 - x1) / (x2 - x3) in I, x2 - x3 > 0   (III, V)
    General,      // expr(x0..x3) in I                         (monotone, HC4)
};

const char* to_string(ConstraintKind kind);

struct Constraint {
    ConstraintKind kind = ConstraintKind::Range;
    uint8_t arity = 0;
    bool alive = true;  // beside the other bytes: one per constraint, 64 bytes in all
    std::array<VarId, 4> vars{};
    Interval allowed;  // I
    ExprPtr expr;      // General only; its slots are vars[0..arity)
    RequirementId requirement = kBuiltinOrdering;

    // Value of the constraint function at a point (x given per slot). NaN if undefined.
    double function_value(const double* x) const;
    // Does the point satisfy the constraint, allowing `tolerance` on the function value
    // (relative to max(1, |bound|))?
    bool satisfied(const double* x, double tolerance = 1e-9) const;
};

// What propagation reads of a constraint, packed into 40 bytes. A full propagation reduces
// every constraint, and the memory it streams, not the arithmetic, is what limits its speed.
// The model keeps one per constraint, beside the Constraint itself.
struct ConstraintCore {
    enum Flag : uint8_t {
        kAlive = 1,
        // A Range, or a Difference of two distinct variables on one grid, read on grid
        // indices: x0 in [lo, hi] or x0 - x1 in [lo, hi]. Exact (a difference of grid points is
        // a multiple of the step) and much cheaper to reduce.
        kOnGrid = 2,
        kDistinctVars = 4,  // no variable occurs in two slots
    };
    ConstraintKind kind = ConstraintKind::Range;
    uint8_t arity = 0;
    uint8_t flags = 0;
    uint8_t time_slots = 0;  // bit i set: slot i is a time variable (it selects the slot's grid)
    std::array<VarId, 4> vars{};
    // The requirement it came from, for explanations (propagation does not read it; it fills
    // what would be padding before the bounds).
    int32_t requirement = static_cast<int32_t>(kBuiltinOrdering);
    // The allowed interval; on the grid, its bounds as grid indices (|index| <= 2^52, which a
    // double holds exactly).
    double lo = -kInf, hi = kInf;

    // The core of a constraint read on real values: not alive, not on the grid, no time slots
    // (the model completes those when it adds the constraint).
    static ConstraintCore of(const Constraint& c);

    // The core of a live constraint as propagation on grids reads it: alive, its time slots
    // marked, and a range or a difference of two variables on one grid read on grid indices.
    // is_time(v) says whether variable v is a time, grid_of(v) gives its grid.
    template <class IsTime, class GridOf>
    static ConstraintCore on_grids(const Constraint& c, IsTime&& is_time, GridOf&& grid_of) {
        ConstraintCore core = of(c);
        core.flags |= kAlive;
        for (int i = 0; i < c.arity; ++i)
            if (is_time(c.vars[i])) core.time_slots |= static_cast<uint8_t>(1u << i);
        const bool same_grid = c.arity == 2 && c.vars[0] != c.vars[1] && is_time(c.vars[0]) == is_time(c.vars[1]);
        if (c.kind == ConstraintKind::Range || (c.kind == ConstraintKind::Difference && same_grid)) {
            const Grid& g = grid_of(c.vars[0]);
            core.flags |= kOnGrid;
            core.lo = static_cast<double>(g.ceil_index(c.allowed.lo));
            core.hi = static_cast<double>(g.floor_index(c.allowed.hi));
        }
        return core;
    }

    bool alive() const { return flags & kAlive; }
    bool on_grid() const { return flags & kOnGrid; }
    bool unary_on_grid() const { return on_grid() && arity == 1; }
    Interval allowed() const { return {lo, hi}; }
};

static_assert(sizeof(ConstraintCore) == 40);

// The reduction of a basic kind (every kind but General) from its core alone, as
// reduce_constraint below; `range` may be null when the caller does not need it.
bool reduce_basic(const ConstraintCore& c, Interval* x, Interval* range, double positive_gap);

// Inverse reduction: shrink the boxes of the constraint's variables to the projection of the
// constraint's solution set inside the box (exact for every basic kind). `x` holds the
// current intervals per slot; on return the reduced ones. `range` receives the reduced
// domain of the constraint function itself. Returns false if the solution set is empty.
// `positive_gap` is the smallest allowed value of a Quotient denominator (one time step).
bool reduce_constraint(const Constraint& c, Interval* x, Interval& range, double positive_gap);

}  // namespace mien
