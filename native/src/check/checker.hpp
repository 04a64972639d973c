// Checking an animation against its posed requirements: every alive constraint of
// every posed requirement is evaluated at the CPs' actual values (Variable::exact, not the
// grid); keys outside a channel's slider range are reported even without a requirement (Blender
// clamps them on playback); sampled curve values between keys are checked against the
// value-range requirements of their channel (Bezier overshoot): one record per key interval,
// at its worst sample, and only where the curve leaves the range further than the two keys
// around it do (a curve that is out of range no further than a key is reported at the key).
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "check/state.hpp"
#include "core/interval.hpp"
#include "core/model.hpp"

namespace mien {

enum class ViolationKind : uint8_t {
    Constraint,   // a posed constraint is violated at the keys
    SliderRange,  // a key lies outside its channel's [value_min, value_max]
    BetweenKeys,  // a sampled curve value between two keys leaves a value range
    Gap,          // no key for longer than the take's largest allowed gap (tracking lost)
};
const char* to_string(ViolationKind kind);

// The name under which slider-range records are reported (source physical: the paper counts
// "limitations of the rendering to be used" as physical limitations).
inline constexpr const char* kSliderRangeName = "slider range";
// The name under which gap records are reported when no requirement file sets max_gap.
inline constexpr const char* kMaxGapName = "max gap";

struct Violation {
    ViolationKind kind = ViolationKind::Constraint;
    RequirementId requirement = -1;  // -1 for slider-range records
    std::string name, source, set, scope;
    std::string constraint;  // constraint kind ("range", "difference", ...), or "slider"
    std::string measure;     // what `measured` is: "value", "time", "speed" (per frame), "value difference", ...
    std::string origin;      // requirement file (or text) and line
    int line = 0;
    std::vector<std::string> channels;  // in the order the constraint refers to them
    std::vector<double> frames;         // distinct CP times, ascending; the peak for between-keys
    std::vector<CpId> cps;              // in the order the constraint refers to them
    double measured = 0;                // constraint function value (NaN if undefined), key or peak value
    Interval allowed;
    Interval between = Interval::empty_set();  // between-keys: the two key times around the peak
};

// A stretch of a take without keys longer than allowed: the frames of the keys on both sides.
struct TakeGap {
    double from = 0, to = 0;
};

struct CheckOptions {
    bool slider_range = true;  // report keys outside their channel's slider range
    // Where the take has no keys (tracking lost): each one is reported (allowed: up to
    // max_gap frames), and constraints that measure a rate (values over times, such as
    // speeds) are not evaluated across it: the keys on its two sides are not motion.
    std::vector<TakeGap> gaps;
    double max_gap = kInf;           // frames
    std::string gap_name = kMaxGapName;
    std::string gap_origin;          // the requirement file that set max_gap, if one did
    int gap_line = 0;
};

struct CheckReport {
    std::vector<Violation> violations;  // sorted by frame, then requirement, then channel (stable)
    size_t checked = 0;                 // constraints evaluated at keys
    size_t keys = 0;                    // keys checked against slider ranges
    size_t samples = 0;                 // between-key samples checked
    size_t across_gaps = 0;             // rate constraints not evaluated because they span a gap
};

// Check the model's current animation. `state` may be null (no between-key samples).
CheckReport check_model(const Model& model, const CheckState* state, const CheckOptions& options = {});

// What a constraint's function measures, from its kind and the kinds of its variables:
// "value", "time", "value difference", "time difference", "value ratio", "speed" (value change
// per frame), "duration ratio", "expression".
std::string measure_of(const Model& model, const Constraint& c);
// The same from a constraint kind and the kinds of its variables, slot by slot.
std::string measure_of(ConstraintKind kind, const VarKind* slots);

// The tolerance of every check (relative to max(1, |bound|)); see checker.cpp.
inline constexpr double kCheckTolerance = 1e-6;

// The requirement's name, source, set, scope and origin copied into a record.
void fill_requirement(const Model& model, RequirementId id, Violation& v);
// The slider-range fields of a record of channel `ch` (its range and names).
void fill_slider(const Channel& ch, Violation& v);
// Whether a gap lies within [first, last] (gaps in time order): a constraint over times and
// values of CPs there measures a rate across it.
bool spans_gap(const std::vector<TakeGap>& gaps, double first, double last);
// One record per gap of `options` appended to the report.
void check_gaps(const CheckOptions& options, CheckReport& report);
// The report's order: by frame, then requirement, then channel (stable).
void sort_violations(std::vector<Violation>& violations);

// The report as the JSON documented at mien_check_json; each record also names the unit of
// its measured value and bounds ("frames", "per frame", "" for values), and speeds carry
// their values per second (at `fps`) as well.
std::string report_json(const CheckReport& report, double fps = 0);

}  // namespace mien
