// The feasible interval of every variable under all posed constraints (Reduce_Domains(D, C, C)),
// kept up to date incrementally: added constraints and CPs are propagated from where they
// touch; removed or loosened ones reset and re-propagate only their connected part of the
// constraint graph (the paper leaves this open in 4.1). The C ABI keeps one per model for
// mien_model_propagate and mien_channel_get_feasible; refresh() reads the model's journal,
// which nothing else consumes.
#pragma once

#include <vector>

#include "core/domain_store.hpp"
#include "core/model.hpp"
#include "core/propagator.hpp"

namespace mien {

class Feasibility {
public:
    explicit Feasibility(const Model& model);

    // From scratch. Returns the constraint that emptied a domain, or kNoConstraint.
    ConstraintId propagate_all();
    // Forget everything (the model was replaced wholesale, e.g. by a rollback).
    void invalidate() { computed_ = false; }
    // Bring the intervals up to date with the model's journal of changes since the last call.
    ConstraintId refresh();

    Interval interval(VarId v) const { return store_.interval(v); }
    bool consistent() const { return failed_ == kNoConstraint; }
    ConstraintId failed() const { return failed_; }
    const PropagationStats& stats() const { return propagator_.stats(); }

private:
    const Model& model_;
    DomainStore store_;
    Propagator propagator_;
    ConstraintId failed_ = kNoConstraint;
    bool computed_ = false;
};

}  // namespace mien
