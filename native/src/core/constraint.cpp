#include "core/constraint.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

namespace mien {

const char* to_string(ConstraintKind kind) {
    switch (kind) {
        case ConstraintKind::Range: return "range";
        case ConstraintKind::Difference: return "difference";
        case ConstraintKind::Ratio: return "ratio";
        case ConstraintKind::Quotient: return "quotient";
        case ConstraintKind::General: return "expression";
    }
    return "?";
}

namespace {

// a * e where a may be infinite and e >= 0: an infinite factor means "no bound" on that side,
// and inf * 0 is taken as that side's infinity (the half-plane constraint is vacuous).
double scale(double a, double e) {
    if (std::isinf(a)) return a;
    if (std::isinf(e)) return a == 0 ? 0 : (a > 0 ? kInf : -kInf);
    return a * e;
}

// The wedge W = {(d, e) : e in E (E >= 0), a*e <= d <= b*e}, with a <= b and either possibly
// infinite. Shrinks D and E to the bounding box of W inside D x E, exactly: the union over e of
// [a*e, b*e] is [min a*e, max b*e] since the interval moves continuously with e.
bool reduce_wedge(Interval& d, Interval& e, double a, double b) {
    if (d.empty() || e.empty()) return false;
    // d's projection.
    double dlo = std::isinf(a) ? -kInf : std::min(scale(a, e.lo), scale(a, e.hi));
    double dhi = std::isinf(b) ? kInf : std::max(scale(b, e.lo), scale(b, e.hi));
    Interval nd = d.meet({dlo, dhi});
    if (nd.empty()) return false;
    // e is feasible iff a*e <= d.hi and b*e >= d.lo.
    Interval ne = e;
    if (!std::isinf(a)) {
        if (a > 0) ne.hi = std::min(ne.hi, nd.hi / a);
        else if (a < 0) ne.lo = std::max(ne.lo, nd.hi / a);
        else if (nd.hi < 0) return false;
    }
    if (!std::isinf(b)) {
        if (b > 0) ne.lo = std::max(ne.lo, nd.lo / b);
        else if (b < 0) ne.hi = std::min(ne.hi, nd.lo / b);
        else if (nd.lo > 0) return false;
    }
    ne = e.meet(ne);
    if (ne.empty()) return false;
    // Recompute d on the narrowed e (e's narrowing can only tighten d's reachable range).
    dlo = std::isinf(a) ? -kInf : std::min(scale(a, ne.lo), scale(a, ne.hi));
    dhi = std::isinf(b) ? kInf : std::max(scale(b, ne.lo), scale(b, ne.hi));
    nd = nd.meet({dlo, dhi});
    if (nd.empty()) return false;
    d = nd;
    e = ne;
    return true;
}

Interval hull(Interval a, Interval b) {
    if (a.empty()) return b;
    if (b.empty()) return a;
    return {std::min(a.lo, b.lo), std::max(a.hi, b.hi)};
}

// Range of d / e over a box with e > 0 (corners), intersected with the allowed interval.
Interval quotient_range(Interval d, Interval e, Interval allowed) {
    auto q = [](double x, double y) { return std::isinf(y) ? 0.0 : x / y; };
    double c[4] = {q(d.lo, e.lo), q(d.lo, e.hi), q(d.hi, e.lo), q(d.hi, e.hi)};
    Interval r{*std::min_element(c, c + 4), *std::max_element(c, c + 4)};
    if (e.lo <= 0) r = Interval::all();
    return r.meet(allowed);
}

// x0 - x1 in D, exactly: x0 in x1 + D, x1 in x0 - D.
bool project_difference(Interval& x0, Interval& x1, Interval d) {
    x0 = x0.meet(interval_add(x1, d));
    if (x0.empty()) return false;
    x1 = x1.meet(interval_sub(x0, d));
    return !x1.empty();
}

// Exact projection of a small linear system by enumerating the vertices of
// box ∩ {g_k(x) >= 0}: a vertex has every coordinate at a bound except at most as many as there
// are active inequalities. Used for quotients whose variables repeat, e.g. (t2 - t1) / (t3 - t2).
struct Linear {
    double coef[4];
    double constant;  // g(x) = coef . x + constant >= 0
};

bool solve_small(int k, double m[3][4]) {  // Gaussian elimination on a k x (k+1) system
    for (int c = 0; c < k; ++c) {
        int p = c;
        for (int r = c + 1; r < k; ++r)
            if (std::fabs(m[r][c]) > std::fabs(m[p][c])) p = r;
        if (std::fabs(m[p][c]) < 1e-12) return false;
        for (int j = 0; j <= k; ++j) std::swap(m[c][j], m[p][j]);
        for (int r = 0; r < k; ++r) {
            if (r == c) continue;
            double f = m[r][c] / m[c][c];
            for (int j = c; j <= k; ++j) m[r][j] -= f * m[c][j];
        }
    }
    for (int c = 0; c < k; ++c) m[c][k] /= m[c][c];
    return true;
}

bool reduce_by_vertices(int n, Interval* box, const std::vector<Linear>& ineqs, Interval* out) {
    for (int i = 0; i < n; ++i)
        if (box[i].empty() || std::isinf(box[i].lo) || std::isinf(box[i].hi)) return true;  // leave unbounded boxes
    Interval found[4];
    for (int i = 0; i < n; ++i) found[i] = Interval::empty_set();
    const int m = static_cast<int>(ineqs.size());
    double x[4];
    auto feasible = [&]() {
        for (int i = 0; i < n; ++i) {
            double tol = 1e-9 * std::max(1.0, std::fabs(box[i].hi - box[i].lo));
            if (x[i] < box[i].lo - tol || x[i] > box[i].hi + tol) return false;
        }
        for (const Linear& g : ineqs) {
            double s = g.constant;
            double mag = std::fabs(g.constant);
            for (int i = 0; i < n; ++i) { s += g.coef[i] * x[i]; mag += std::fabs(g.coef[i] * x[i]); }
            if (s < -1e-9 * std::max(1.0, mag)) return false;
        }
        return true;
    };
    auto record = [&]() {
        for (int i = 0; i < n; ++i) {
            double v = std::clamp(x[i], box[i].lo, box[i].hi);
            found[i] = hull(found[i], Interval::point(v));
        }
    };
    // Choose the active inequalities (a subset), then as many free coordinates.
    for (int subset = 0; subset < (1 << m); ++subset) {
        int k = __builtin_popcount(static_cast<unsigned>(subset));
        if (k > n) continue;
        int active[3], a = 0;
        for (int j = 0; j < m; ++j)
            if (subset & (1 << j)) active[a++] = j;
        for (int freemask = 0; freemask < (1 << n); ++freemask) {
            if (__builtin_popcount(static_cast<unsigned>(freemask)) != k) continue;
            int fixed_count = n - k;
            for (int bounds = 0; bounds < (1 << fixed_count); ++bounds) {
                int b = 0;
                int free_idx[4], f = 0;
                for (int i = 0; i < n; ++i) {
                    if (freemask & (1 << i)) { free_idx[f++] = i; continue; }
                    x[i] = (bounds & (1 << b)) ? box[i].hi : box[i].lo;
                    ++b;
                }
                if (k > 0) {
                    double mat[3][4];
                    for (int r = 0; r < k; ++r) {
                        const Linear& g = ineqs[active[r]];
                        double rhs = -g.constant;
                        for (int i = 0; i < n; ++i)
                            if (!(freemask & (1 << i))) rhs -= g.coef[i] * x[i];
                        for (int c = 0; c < k; ++c) mat[r][c] = g.coef[free_idx[c]];
                        mat[r][k] = rhs;
                    }
                    if (!solve_small(k, mat)) continue;
                    for (int c = 0; c < k; ++c) x[free_idx[c]] = mat[c][k];
                }
                if (feasible()) record();
            }
        }
    }
    for (int i = 0; i < n; ++i) {
        if (found[i].empty()) return false;
        out[i] = box[i].meet(found[i]);
    }
    return true;
}

// The multiples of `step` in x, rounded inward as the grid rounds a domain (a bound a rounding
// error off a multiple keeps it); infinite bounds stay.
Interval on_step_multiples(Interval x, double step) {
    if (!(step > 0) || x.empty()) return x;
    const Grid grid(step);
    return {std::isinf(x.lo) ? x.lo : grid.value(grid.ceil_index(x.lo)),
            std::isinf(x.hi) ? x.hi : grid.value(grid.floor_index(x.hi))};
}

bool reduce_quotient_shared(const ConstraintCore& c, Interval* x, Interval* range, double gap) {
    // Unique variables and the coefficient of each in numerator (d) and denominator (e).
    VarId uniq[4];
    int n = 0;
    int slot_of[4];
    for (int s = 0; s < 4; ++s) {
        int found = -1;
        for (int u = 0; u < n; ++u)
            if (uniq[u] == c.vars[s]) found = u;
        if (found < 0) { uniq[n] = c.vars[s]; found = n++; }
        slot_of[s] = found;
    }
    Interval box[4];
    for (int u = 0; u < n; ++u) box[u] = Interval::all();
    for (int s = 0; s < 4; ++s) box[slot_of[s]] = box[slot_of[s]].meet(x[s]);
    double dc[4] = {0, 0, 0, 0}, ec[4] = {0, 0, 0, 0};
    dc[slot_of[0]] += 1; dc[slot_of[1]] -= 1;
    ec[slot_of[2]] += 1; ec[slot_of[3]] -= 1;
    std::vector<Linear> ineqs;
    Linear pos{};  // e - gap >= 0
    for (int u = 0; u < 4; ++u) pos.coef[u] = ec[u];
    pos.constant = -gap;
    ineqs.push_back(pos);
    if (!std::isinf(c.lo)) {  // d - lo*e >= 0
        Linear g{};
        for (int u = 0; u < 4; ++u) g.coef[u] = dc[u] - c.lo * ec[u];
        g.constant = 0;
        ineqs.push_back(g);
    }
    if (!std::isinf(c.hi)) {  // hi*e - d >= 0
        Linear g{};
        for (int u = 0; u < 4; ++u) g.coef[u] = c.hi * ec[u] - dc[u];
        g.constant = 0;
        ineqs.push_back(g);
    }
    Interval out[4];
    for (int u = 0; u < n; ++u) out[u] = box[u];
    if (!reduce_by_vertices(n, box, ineqs, out)) return false;
    for (int s = 0; s < 4; ++s) x[s] = out[slot_of[s]];
    Interval d = interval_sub(x[0], x[1]);
    Interval e = interval_sub(x[2], x[3]).meet({gap, kInf});
    if (range) *range = quotient_range(d, e, c.allowed());
    return true;
}

}  // namespace

ConstraintCore ConstraintCore::of(const Constraint& c) {
    ConstraintCore core;
    core.kind = c.kind;
    core.arity = c.arity;
    core.vars = c.vars;
    core.requirement = static_cast<int32_t>(c.requirement);
    core.lo = c.allowed.lo;
    core.hi = c.allowed.hi;
    core.flags = kDistinctVars;
    for (int i = 0; i < c.arity; ++i)
        for (int j = i + 1; j < c.arity; ++j)
            if (c.vars[i] == c.vars[j]) core.flags = 0;
    return core;
}

bool reduce_basic(const ConstraintCore& c, Interval* x, Interval* range, double gap) {
    const Interval I = c.allowed();
    switch (c.kind) {
        case ConstraintKind::Range: {
            x[0] = x[0].meet(I);
            if (range) *range = x[0];
            return !x[0].empty();
        }
        case ConstraintKind::Difference: {
            Interval d = interval_sub(x[0], x[1]).meet(I);
            if (d.empty()) return false;
            if (!project_difference(x[0], x[1], d)) return false;
            if (!range) return true;
            *range = interval_sub(x[0], x[1]).meet(I);
            return !range->empty();
        }
        case ConstraintKind::Ratio: {
            // y = x0, x = x1. For x >= 0: y in [a x, b x]; for x <= 0: y in [b x, a x].
            Interval y = x[0], den = x[1];
            Interval y_out = Interval::empty_set(), x_out = Interval::empty_set();
            if (den.hi >= 0) {  // the non-negative part: e = x
                Interval d = y, e = den.meet({0, kInf});
                if (reduce_wedge(d, e, I.lo, I.hi)) { y_out = hull(y_out, d); x_out = hull(x_out, e); }
            }
            if (den.lo <= 0) {  // the non-positive part: e = -x, y in [-b e, -a e]
                Interval d = y, e = Interval{-den.hi, -den.lo}.meet({0, kInf});
                if (reduce_wedge(d, e, -I.hi, -I.lo)) {
                    y_out = hull(y_out, d);
                    x_out = hull(x_out, Interval{-e.hi, -e.lo});
                }
            }
            if (y_out.empty() || x_out.empty()) return false;
            x[0] = y_out;
            x[1] = x_out;
            if (!range) return true;
            if (x[1].lo > 0) *range = quotient_range(x[0], x[1], I);
            else if (x[1].hi < 0) *range = quotient_range({-x[0].hi, -x[0].lo}, {-x[1].hi, -x[1].lo}, I);
            else *range = I;
            return true;
        }
        case ConstraintKind::Quotient: {
            if (!(c.flags & ConstraintCore::kDistinctVars)) return reduce_quotient_shared(c, x, range, gap);
            // The denominator is a difference of two times, so a multiple of the time step
            // (`gap`), and so is the numerator when it is one too (a duration ratio). Rounding
            // them so, and not only their times, ends at once what propagation would otherwise
            // shave a step per round (a gap that must lie strictly between two whole frames,
            // over times free across the whole time domain). They start on multiples (the times
            // are grid points): only what the wedge cuts is rounded, and then wedged again. A
            // few passes reach the common fixpoint in practice; left short of it, the times' own
            // rounding to the grid has the propagator come back.
            const bool time_numerator = (c.time_slots & 3u) == 3u;
            Interval d = interval_sub(x[0], x[1]);
            Interval e = interval_sub(x[2], x[3]).meet({gap, kInf});
            constexpr int kPasses = 8;
            for (int pass = 0;; ++pass) {
                const Interval d_before = d, e_before = e;
                if (!reduce_wedge(d, e, I.lo, I.hi)) return false;
                const bool e_cut = e.lo != e_before.lo || e.hi != e_before.hi;
                const bool d_cut = time_numerator && (d.lo != d_before.lo || d.hi != d_before.hi);
                if ((!e_cut && !d_cut) || pass == kPasses) break;
                const Interval e_rounded = e_cut ? on_step_multiples(e, gap) : e;
                const Interval d_rounded = d_cut ? on_step_multiples(d, gap) : d;
                if (d_rounded.empty() || e_rounded.empty()) return false;
                if (e_rounded.lo == e.lo && e_rounded.hi == e.hi && d_rounded.lo == d.lo && d_rounded.hi == d.hi) break;
                d = d_rounded;
                e = e_rounded;
            }
            if (!project_difference(x[0], x[1], d)) return false;
            if (!project_difference(x[2], x[3], e)) return false;
            if (range) *range = quotient_range(d, e, I);
            return true;
        }
        case ConstraintKind::General: return false;  // needs the expression: reduce_constraint
    }
    return false;
}

bool reduce_constraint(const Constraint& c, Interval* x, Interval& range, double gap) {
    switch (c.kind) {
        case ConstraintKind::General: {
            const Interval I = c.allowed;
            Interval slots[4];
            for (int i = 0; i < c.arity; ++i) slots[i] = x[i];
            // Slots that name the same variable must agree.
            for (int i = 0; i < c.arity; ++i)
                for (int j = 0; j < c.arity; ++j)
                    if (i != j && c.vars[i] == c.vars[j]) slots[i] = slots[i].meet(slots[j]);
            Interval allowed = I;
            if (!c.expr || !c.expr->reduce(slots, allowed)) return false;
            for (int i = 0; i < c.arity; ++i)
                for (int j = 0; j < c.arity; ++j)
                    if (i != j && c.vars[i] == c.vars[j]) slots[i] = slots[i].meet(slots[j]);
            for (int i = 0; i < c.arity; ++i) {
                if (slots[i].empty()) return false;
                x[i] = slots[i];
            }
            range = allowed;
            return true;
        }
        default: return reduce_basic(ConstraintCore::of(c), x, &range, gap);
    }
}

double Constraint::function_value(const double* x) const {
    switch (kind) {
        case ConstraintKind::Range: return x[0];
        case ConstraintKind::Difference: return x[0] - x[1];
        case ConstraintKind::Ratio: return x[1] == 0 ? std::nan("") : x[0] / x[1];
        case ConstraintKind::Quotient: {
            double e = x[2] - x[3];
            return e == 0 ? std::nan("") : (x[0] - x[1]) / e;
        }
        case ConstraintKind::General: return expr ? expr->evaluate(x) : std::nan("");
    }
    return std::nan("");
}

bool Constraint::satisfied(const double* x, double tolerance) const {
    auto within = [&](double value, Interval I) {
        double tol_lo = tolerance * std::max(1.0, std::isinf(I.lo) ? 0.0 : std::fabs(I.lo));
        double tol_hi = tolerance * std::max(1.0, std::isinf(I.hi) ? 0.0 : std::fabs(I.hi));
        return value >= I.lo - tol_lo && value <= I.hi + tol_hi;
    };
    switch (kind) {
        case ConstraintKind::Ratio: {
            // The linear reading, which is what propagation enforces (x1 = 0 forces x0 = 0).
            double y = x[0], den = x[1];
            double a = den >= 0 ? allowed.lo : allowed.hi;
            double b = den >= 0 ? allowed.hi : allowed.lo;
            double lo = std::isinf(a) ? -kInf : a * den;
            double hi = std::isinf(b) ? kInf : b * den;
            return within(y, {lo, hi});
        }
        case ConstraintKind::Quotient: {
            double d = x[0] - x[1], e = x[2] - x[3];
            if (!(e > 0)) return false;
            double lo = std::isinf(allowed.lo) ? -kInf : allowed.lo * e;
            double hi = std::isinf(allowed.hi) ? kInf : allowed.hi * e;
            return within(d, {lo, hi});
        }
        default: {
            double v = function_value(x);
            if (std::isnan(v)) return false;
            return within(v, allowed);
        }
    }
}

}  // namespace mien
