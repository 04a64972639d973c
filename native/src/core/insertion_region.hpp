// The insertion region (paper Figure 8): where a new CP may go in a channel, every other CP
// blocking at its current value.
//
// At each free time grid point t the region is the value interval that propagation
// (Reduce_Domains) gives the new CP's value on the model with the CP inserted at t: its
// templates expanded on it as on a real insertion (the channel's ranges, the consecutive
// requirements towards its two neighbours, the built-in ordering, paired requirements by index
// or by shared time, `during` time ranges, and a partner CP inserted at t in the other channel
// of an aligning paired requirement, whose value is free as well). The model is neither
// changed nor copied: the constraints that insertion would create are built for a small
// problem over the new CPs and their neighbours, whose cost does not depend on the length of
// the take (binary searches aside).
//
// `exact` says the interval is the one propagation gives. It always is with one new CP: only
// its value can narrow, so the propagator's work list is replayed in the order the insertion
// adds the constraints, which also gives expressions (HC4, whose reductions are not idempotent
// and so depend on that order) their exact result. With a partner both values narrow, and the
// reductions are taken to a common fixpoint instead: exact for the basic kinds (range,
// difference, ratio, quotient: exact projections). Otherwise the interval is an outer
// approximation (it contains propagation's):
// - with a partner, an expression constraint not at its fixpoint where the basic kinds are:
//   each expression is then applied once, to the first box, and the basic kinds to their
//   fixpoint inside what that leaves;
// - with a partner, the two still narrowing each other after kMaxInsertionRounds rounds;
// - an aligning paired requirement whose channels are not aligned now (a real insertion would
//   insert CPs at other times too): the channel's whole value domain.
// An empty interval is always exact.
#pragma once

#include <vector>

#include "core/interval.hpp"
#include "core/model.hpp"

namespace mien {

inline constexpr int kMaxInsertionRounds = 64;

struct InsertionPoint {
    double time;     // a time grid point with no CP of the channel on it
    Interval value;  // empty where no CP fits
    bool exact;      // false: an outer approximation of that interval (see above)
};

// One entry per time grid point in [t0, t1] that the channel has no CP on, in time order.
// Throws Error(MIEN_ERROR_NOT_FOUND) for a channel that does not exist, and
// Error(MIEN_ERROR_INVALID_ARGUMENT) for a range that is not finite and ordered, spans more
// than 100000 grid points or holds a free grid point outside the model's time domain.
std::vector<InsertionPoint> insertion_region(const Model& model, ChannelId channel, double t0, double t1);

}  // namespace mien
