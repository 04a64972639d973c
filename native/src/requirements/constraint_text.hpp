// The constraint language of requirement and expression files: one constraint per string,
//   "R2.t - R1.t in [50ms, 300ms]", "(v1 - v0) / (t1 - t0) in [-10/s, 10/s]", "v <= 0.8",
//   "t1 - t0 >= 2f", "0 <= jaw.v <= 0.8", "browOuterUpRight.v / browOuterUpLeft.v in [0, 0.8]"
// Variables: `t`/`v` (the CP a per-CP template is applied to), `t0 v0 t1 v1 ...` (the CPs of a
// tuple by position) and `NAME.t`/`NAME.v` (a named CP). Quantities carry units: s, ms, f
// (frames) for times, /s, /ms, /f for rates; numbers without a unit are frames (times) or the
// shape key's own units (values). Intervals are closed; a side may be inf.
// Parsing is independent of the frame rate; compile() converts units with the model's fps.
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "core/requirement.hpp"

namespace mien {

// A parse or compile error at a character offset of the constraint text.
struct TextError {
    size_t offset = 0;
    std::string message;
};

enum class Unit : uint8_t { None, Frames, Seconds, Milliseconds };

struct Quantity {
    double x = 0;
    Unit unit = Unit::None;
    int dim = 0;  // 1 = time, -1 = per time, 0 = plain number
    bool has_unit() const { return unit != Unit::None; }
    // Given in s or ms: the same at every frame rate (frames and plain numbers are not).
    bool in_seconds() const { return unit == Unit::Seconds || unit == Unit::Milliseconds; }
    // The value in the engine's units (frames, per frame) at this frame rate.
    double in_frames(double fps) const;
};

struct VarRef {
    std::string name;   // NAME of NAME.t / NAME.v; empty for positional forms
    int position = -1;  // t0 / v3 ...; -1 for bare t/v and for named forms
    bool bare = false;  // `t` or `v`
    VarKind kind = VarKind::Value;
    size_t offset = 0;
};

struct TextNode {
    enum Kind : uint8_t { Number, Var, Add, Sub, Mul, Div, Neg } kind = Number;
    Quantity q;       // Number
    int32_t var = -1; // Var: index into ConstraintText::vars
    int32_t a = -1, b = -1;
    size_t offset = 0;
};

struct ConstraintText {
    std::string text;
    std::vector<TextNode> nodes;  // root is the last
    std::vector<VarRef> vars;     // every occurrence, in order
    Quantity lo, hi;              // the allowed interval (x = +-inf for open sides)
    size_t interval_offset = 0;   // where the comparison or the interval starts
    size_t lo_offset = 0, hi_offset = 0;  // where each bound is written (an open side: the comparison)
};

// Parse one constraint. Returns nullopt and fills `error` on failure.
std::optional<ConstraintText> parse_constraint(const std::string& text, TextError& error);
// Parse a quantity on its own ("120ms", "2s", "3f", "0.5", "inf"), e.g. for time ranges.
std::optional<Quantity> parse_quantity(const std::string& text, TextError& error);

// How compile() maps variables to the CPs of a template tuple.
struct CompileContext {
    double fps = 30;
    // Map an occurrence to a tuple position (index into the tuple's CPs). Return false with
    // a message if it names a CP that cannot exist in this scope.
    std::function<bool(const VarRef&, int& cp, std::string& message)> resolve;
    // Is t[a] - t[b] > 0 by construction (same channel, a after b)? Enables the exact
    // quotient reduction for (x - y) / (ta - tb); otherwise the general one is used.
    std::function<bool(int a, int b)> later;
    // Intensity scaling of value variables: an action at intensity s has values
    // n + s (v - n), so constraints on v are rewritten for the scaled values.
    double scale = 1.0;
    std::function<double(int cp)> neutral;  // required when scale != 1
};

// Compile to a core constraint pattern. Returns false and fills `error` on failure.
bool compile_constraint(const ConstraintText& c, const CompileContext& ctx, ConstraintPattern& out,
                        TextError& error);

}  // namespace mien
