#include "core/bindings.hpp"

#include <algorithm>
#include <fmt/format.h>

#include "core/error.hpp"
#include "mien/mien.h"

namespace mien {

std::vector<RequirementId> requirements_binding(const Model& model, std::span<const CpId> cps, Binding which) {
    std::vector<RequirementId> out;
    for (CpId id : cps) {
        if (!model.valid_cp(id)) fail(MIEN_ERROR_NOT_FOUND, fmt::format("no control point with id {}", id));
        const ControlPoint& p = model.cp(id);
        for (VarId v : {p.time_var, p.value_var})
            for (ConstraintId c : model.constraints_of(v)) {
                const Constraint& k = model.constraint(c);
                if (k.requirement == kBuiltinOrdering) continue;
                if (which == Binding::Violated) {
                    double x[4];
                    for (int i = 0; i < k.arity; ++i) x[i] = model.var(k.vars[i]).exact;
                    if (k.satisfied(x, kBrokenTolerance)) continue;
                }
                out.push_back(k.requirement);
            }
    }
    std::sort(out.begin(), out.end());
    out.erase(std::unique(out.begin(), out.end()), out.end());
    return out;
}

}  // namespace mien
