#include "core/feasibility.hpp"

#include <unordered_set>

namespace mien {

Feasibility::Feasibility(const Model& model)
    : model_(model), store_(model, DomainStore::Default::Base), propagator_(model) {}

ConstraintId Feasibility::propagate_all() {
    store_.reset(DomainStore::Default::Base);
    model_.journal().clear();
    store_.forget_trail();
    store_.set_trailing(false);
    failed_ = propagator_.run_all(store_);
    store_.set_trailing(true);
    computed_ = true;
    return failed_;
}

ConstraintId Feasibility::refresh() {
    auto& journal = model_.journal();
    if (!computed_ || failed_ != kNoConstraint || journal.overflowed) return propagate_all();
    if (!journal.loosened.empty()) {
        // Removing a constraint can only widen domains, and only in its connected part of the
        // constraint graph: reset that part to the variables' own domains and propagate it again.
        std::vector<VarId> stack(journal.loosened.begin(), journal.loosened.end());
        std::unordered_set<VarId> seen;
        while (!stack.empty()) {
            VarId v = stack.back();
            stack.pop_back();
            if (!seen.insert(v).second) continue;
            if (!model_.var(v).alive) continue;
            store_.init(v, model_.base_lo(v), model_.base_hi(v));
            for (ConstraintId c : model_.constraints_of(v)) {
                propagator_.enqueue(c);
                const ConstraintCore& k = model_.core(c);
                for (int i = 0; i < k.arity; ++i) stack.push_back(k.vars[i]);
            }
        }
    }
    for (ConstraintId c : journal.added)
        if (c < model_.constraint_count() && model_.core(c).alive()) propagator_.enqueue(c);
    journal.clear();
    failed_ = propagator_.run(store_);
    store_.forget_trail();
    return failed_;
}

}  // namespace mien
