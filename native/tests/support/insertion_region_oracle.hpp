// The insertion region by brute force, for tests and benchmarks only: at each free time grid
// point, a copy of the whole model with the CP really inserted (its templates expanded on it),
// then propagation with the new CPs' values free and every other variable at its current
// value. What core/insertion_region.hpp must reproduce without copying the model.
#pragma once

#include <cmath>
#include <cstdint>
#include <unordered_set>
#include <utility>
#include <vector>

#include "core/domain_store.hpp"
#include "core/model.hpp"
#include "core/propagator.hpp"

namespace mien::testing {

// One entry per free time grid point in [t0, t1]: its time and value interval (empty if none).
// Throws what Model::insert_cp throws where the trial insertion fails.
inline std::vector<std::pair<double, Interval>> insertion_region_by_copies(const Model& model, ChannelId channel,
                                                                           double t0, double t1) {
    const Grid& tg = model.grid(VarKind::Time);
    const int64_t first = tg.ceil_index(t0), last = tg.floor_index(t1);
    std::vector<std::pair<double, Interval>> out;
    const auto& cps = model.channel(channel).cps;
    std::unordered_set<int64_t> occupied;
    for (CpId id : cps) occupied.insert(model.var(model.cp(id).time_var).value);
    const double neutral = model.channel(channel).neutral;
    for (int64_t t = first; t <= last; ++t) {
        if (occupied.count(t)) continue;
        Model trial = model;  // templates expand on the trial CP as they would on a real one
        const CpId first_new = trial.cp_id_limit();
        const CpId id = trial.insert_cp(channel, tg.value(t), neutral);
        // Every other CP is blocking; the new CP and any partners the insertion added (symmetry)
        // keep their time and take any value the constraints allow.
        DomainStore store(trial, DomainStore::Default::Current);
        Propagator propagator(trial);
        for (CpId q = first_new; q < trial.cp_id_limit(); ++q) {
            if (!trial.valid_cp(q)) continue;
            const VarId v = trial.cp(q).value_var;
            store.init(v, trial.base_lo(v), trial.base_hi(v));
            propagator.enqueue_var(v);
            propagator.enqueue_var(trial.cp(q).time_var);
        }
        const bool ok = propagator.run(store) == kNoConstraint;
        out.push_back({tg.value(t), ok ? store.interval(trial.cp(id).value_var) : Interval::empty_set()});
    }
    return out;
}

}  // namespace mien::testing
