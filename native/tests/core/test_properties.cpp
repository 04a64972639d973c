// Property tests on random small problems, checked against brute force on the grid:
// propagation is sound (never removes a value of some solution), search is complete,
// solutions and repairs satisfy every constraint, blocking variables never move, and a repair
// exists whenever brute force finds one.
#include <gtest/gtest.h>

#include <functional>
#include <random>

#include "core/error.hpp"
#include "core/feasibility.hpp"
#include "core/model.hpp"
#include "core/repair.hpp"
#include "core/solver.hpp"
#include "helpers.hpp"
#include "mien/mien.h"

using namespace mien;
using namespace mien::testing;

namespace {

constexpr int kTimeMax = 4;   // time grid 0..4
constexpr int kValueMax = 3;  // value grid 0..3

struct Problem {
    Model m;
    std::vector<CpId> cps;  // A0, A1 (channel A), B0 (channel B)
    std::vector<VarId> vars;

    Problem() : m(options()) {}
    static ModelOptions options() {
        ModelOptions o;
        o.time_step = 1;
        o.value_step = 1;
        o.time_min = 0;
        o.time_max = kTimeMax;
        return o;
    }
};

Interval random_interval(std::mt19937_64& rng, double lo, double hi) {
    std::uniform_real_distribution<double> u(lo, hi);
    double a = std::round(u(rng) * 2) / 2, b = std::round(u(rng) * 2) / 2;
    if (a > b) std::swap(a, b);
    std::bernoulli_distribution open(0.15);
    if (open(rng)) a = -kInf;
    else if (open(rng)) b = kInf;
    return {a, b};
}

// start: the CPs' times and values, in the order of Problem::vars (A0 t, v, A1 t, v, B0 t, v).
Problem make_problem(uint64_t seed, const std::array<double, 6>& start = {0, 0, 2, 1, 1, 2}) {
    std::mt19937_64 rng(seed);
    Problem p;
    ChannelId a = p.m.add_channel("A", 0, kValueMax, 0);
    ChannelId b = p.m.add_channel("B", 0, kValueMax, 0);
    auto ia = p.m.set_cps(a, std::vector<double>{start[0], start[2]}, std::vector<double>{start[1], start[3]});
    auto ib = p.m.set_cps(b, std::vector<double>{start[4]}, std::vector<double>{start[5]});
    p.cps = {ia[0], ia[1], ib[0]};
    for (CpId id : p.cps) {
        p.vars.push_back(p.m.cp(id).time_var);
        p.vars.push_back(p.m.cp(id).value_var);
    }
    std::uniform_int_distribution<int> kind_of(0, 6), cp_of(0, 2), count(1, 4);
    const int n = count(rng);
    for (int k = 0; k < n; ++k) {
        const std::string name = "r" + std::to_string(k);
        int c0 = cp_of(rng), c1 = cp_of(rng);
        while (c1 == c0) c1 = cp_of(rng);
        switch (kind_of(rng)) {
            case 0:
                fixed(p.m, name, {p.cps[c0]}, ConstraintKind::Range, {T(0)}, random_interval(rng, 0, kTimeMax));
                break;
            case 1:
                fixed(p.m, name, {p.cps[c0]}, ConstraintKind::Range, {V(0)}, random_interval(rng, 0, kValueMax));
                break;
            case 2:
                fixed(p.m, name, {p.cps[c0], p.cps[c1]}, ConstraintKind::Difference, {T(0), T(1)},
                      random_interval(rng, -kTimeMax, kTimeMax));
                break;
            case 3:
                fixed(p.m, name, {p.cps[c0], p.cps[c1]}, ConstraintKind::Difference, {V(0), V(1)},
                      random_interval(rng, -kValueMax, kValueMax));
                break;
            case 4: {
                Interval I = random_interval(rng, 0, 3);
                if (std::isinf(I.lo)) I.lo = 0;
                fixed(p.m, name, {p.cps[c0], p.cps[c1]}, ConstraintKind::Ratio, {V(0), V(1)}, I);
                break;
            }
            case 5:  // speed between A's two CPs
                fixed(p.m, name, {p.cps[0], p.cps[1]}, ConstraintKind::Quotient, {V(1), V(0), T(1), T(0)},
                      random_interval(rng, -2, 2));
                break;
            case 6: {  // duration ratio with a shared variable: (tB - tA0) / (tA1 - tA0)
                Interval I = random_interval(rng, 0, 2);
                fixed(p.m, name, {p.cps[2], p.cps[0], p.cps[1]}, ConstraintKind::Quotient, {T(0), T(1), T(2), T(1)},
                      I);
                break;
            }
        }
    }
    return p;
}

// Every grid assignment of the six variables (with the given ones pinned) that satisfies all.
std::vector<std::array<int64_t, 6>> brute_force(const Model& m, const std::vector<VarId>& vars,
                                                const std::vector<std::pair<VarId, int64_t>>& pinned = {}) {
    std::vector<std::array<int64_t, 6>> out;
    std::array<int64_t, 6> x{};
    std::vector<ConstraintId> alive;
    for (ConstraintId c = 0; c < m.constraint_count(); ++c)
        if (m.constraint(c).alive) alive.push_back(c);
    auto value_of = [&](VarId v) {
        for (size_t i = 0; i < vars.size(); ++i)
            if (vars[i] == v) return static_cast<double>(x[i]);
        return m.var(v).exact;
    };
    std::function<void(size_t)> rec = [&](size_t i) {
        if (i == vars.size()) {
            for (ConstraintId c : alive) {
                const Constraint& k = m.constraint(c);
                double xs[4];
                for (int j = 0; j < k.arity; ++j) xs[j] = value_of(k.vars[j]);
                if (!k.satisfied(xs, 1e-9)) return;
            }
            out.push_back(x);
            return;
        }
        const int hi = m.var(vars[i]).kind == VarKind::Time ? kTimeMax : kValueMax;
        for (const auto& [v, value] : pinned)
            if (v == vars[i]) {
                x[i] = value;
                rec(i + 1);
                return;
            }
        for (int k = 0; k <= hi; ++k) {
            x[i] = k;
            rec(i + 1);
        }
    };
    rec(0);
    return out;
}

std::string describe(const Model& m) {
    std::string out;
    for (ConstraintId c = 0; c < m.constraint_count(); ++c) {
        const Constraint& k = m.constraint(c);
        if (!k.alive) continue;
        out += std::string(to_string(k.kind)) + "(";
        for (int i = 0; i < k.arity; ++i) {
            const Variable& v = m.var(k.vars[i]);
            out += (v.kind == VarKind::Time ? "t" : "v") + std::to_string(v.cp) + "=" + std::to_string(v.exact) + " ";
        }
        out += ") in [" + std::to_string(k.allowed.lo) + ", " + std::to_string(k.allowed.hi) + "]" +
               (k.satisfied([&] {
                    static double x[4];
                    for (int i = 0; i < k.arity; ++i) x[i] = m.var(k.vars[i]).exact;
                    return x;
                }())
                    ? ""
                    : "  VIOLATED") +
               "\n";
    }
    return out;
}

// A random drag of one of a problem's CPs: the policy, and where the mouse goes (rng draws
// in this order: CP, policy flags, window, then time and value).
struct RandomDrag {
    CpId grabbed;
    BlockingPolicy policy;
    double time, value;
};

RandomDrag random_drag(const Problem& p, std::mt19937_64& rng) {
    static const uint32_t policies[] = {MIEN_BLOCK_LOCAL, MIEN_BLOCK_LEFT_TO_RIGHT, MIEN_BLOCK_KEEP_TIMING,
                                        MIEN_BLOCK_KEEP_VALUES, MIEN_BLOCK_LOCAL | MIEN_BLOCK_KEEP_TIMING, 0};
    RandomDrag d;
    d.grabbed = p.cps[rng() % 3];
    d.policy.flags = policies[rng() % 6];
    d.policy.window = static_cast<double>(rng() % 4);
    d.time = static_cast<double>(rng() % (kTimeMax + 1));
    d.value = static_cast<double>(rng() % (kValueMax + 1));
    return d;
}

// The drag's target held in the grabbed CP's band: where update() puts the set variables.
std::pair<double, double> clamped_target(const Edit& edit, const RandomDrag& d) {
    const Band band = edit.bands()[0];
    return {std::clamp(d.time, band.time.lo, band.time.hi), std::clamp(d.value, band.value.lo, band.value.hi)};
}

// update() to the drag's target. The model must not change before commit, and a refusal must
// say why.
bool drag_to(Edit& edit, const Model& m, const Model& before, const RandomDrag& d) {
    const double t[] = {d.time}, v[] = {d.value};
    const bool ok = edit.update(t, v, false, nullptr);
    for (size_t i = 0; i < m.var_count(); ++i) {
        EXPECT_EQ(m.var(static_cast<VarId>(i)).value, before.var(static_cast<VarId>(i)).value);
        EXPECT_EQ(m.var(static_cast<VarId>(i)).exact, before.var(static_cast<VarId>(i)).exact);
    }
    if (!ok) EXPECT_FALSE(edit.conflict().message.empty());
    return ok;
}

}  // namespace

TEST(Properties, PropagationIsSoundAndSearchComplete) {
    int solvable = 0, unsolvable = 0;
    for (uint64_t seed = 1; seed <= 1500; ++seed) {
        Problem p = make_problem(seed);
        auto solutions = brute_force(p.m, p.vars);
        Feasibility f(p.m);
        ConstraintId failed = f.propagate_all();
        if (failed != kNoConstraint) {
            EXPECT_TRUE(solutions.empty()) << "seed " << seed << ": propagation failed but brute force found solutions";
            ++unsolvable;
            continue;
        }
        for (const auto& s : solutions)
            for (size_t i = 0; i < p.vars.size(); ++i) {
                Interval d = f.interval(p.vars[i]);
                ASSERT_TRUE(d.contains(static_cast<double>(s[i])))
                    << "seed " << seed << ": propagation removed value " << s[i] << " of var " << i;
            }
        for (Choice choice : {Choice::Default, Choice::Random, Choice::Best}) {
            Conflict conflict;
            try {
                Model copy = p.m;
                auto edit = solve_model(copy, choice, seed, conflict);
                ASSERT_FALSE(solutions.empty()) << "seed " << seed << ": solved a problem without solutions\n" << describe(copy);
                edit->commit();
                EXPECT_TRUE(all_satisfied(copy)) << "seed " << seed << "\n" << describe(copy);
            } catch (const Error& e) {
                ASSERT_EQ(e.status(), MIEN_ERROR_CONFLICT) << e.what();
                EXPECT_TRUE(solutions.empty()) << "seed " << seed << ": search missed a solution: " << e.what();
            }
        }
        (solutions.empty() ? unsolvable : solvable)++;
    }
    // The generator must produce both kinds, or the test proves little.
    EXPECT_GT(solvable, 300);
    EXPECT_GT(unsolvable, 100);
}

// The search with the shortest propagation horizon (one variable ahead): it must still find a
// solution exactly when one exists, and what it finds must satisfy every constraint.
TEST(Properties, SearchWithAShortHorizonIsStillSoundAndComplete) {
    int solved = 0;
    for (uint64_t seed = 1; seed <= 1500; ++seed) {
        Problem p = make_problem(seed);
        auto solutions = brute_force(p.m, p.vars);
        DomainStore store(p.m, DomainStore::Default::Base);
        Propagator propagator(p.m);
        if (propagator.run_all(store) != kNoConstraint) continue;  // the test above covers this
        for (Choice choice : {Choice::Default, Choice::Random, Choice::Best}) {
            SolveRequest request;
            request.choice = choice;
            request.seed = seed;
            request.horizon = 1;
            request.order = p.vars;
            for (VarId v : p.vars) request.preferred.push_back(p.m.var(v).value);
            const size_t mark = store.mark();
            SolveResult result = find_solution(p.m, store, propagator, request);
            ASSERT_NE(result.status, SolveStatus::GaveUp) << "seed " << seed;
            ASSERT_EQ(result.status == SolveStatus::Solved, !solutions.empty()) << "seed " << seed << "\n" << describe(p.m);
            if (result.status != SolveStatus::Solved) continue;
            ++solved;
            std::vector<std::pair<VarId, int64_t>> values;
            for (VarId v : p.vars) values.push_back({v, store.lo(v)});
            Model copy = p.m;
            Edit::from_assignment(copy, values)->commit();
            EXPECT_TRUE(all_satisfied(copy)) << "seed " << seed << "\n" << describe(copy);
            store.undo(mark);
        }
    }
    EXPECT_GT(solved, 300);
}

TEST(Properties, RepairsSatisfyBlockedStayAndExistWhenPossible) {
    int repaired = 0, refused = 0;
    for (uint64_t seed = 1; seed <= 2500; ++seed) {
        Problem p = make_problem(seed);
        auto solutions = brute_force(p.m, p.vars);
        if (solutions.empty()) continue;
        std::mt19937_64 rng(seed * 7919);
        const auto& start = solutions[rng() % solutions.size()];
        for (size_t i = 0; i < p.vars.size(); ++i) p.m.assign(p.vars[i], start[i]);
        for (ChannelId c = 0; c < p.m.channel_count(); ++c) p.m.resort_channel(c);
        ASSERT_TRUE(all_satisfied(p.m));
        const RandomDrag drag = random_drag(p, rng);
        const CpId grabbed = drag.grabbed;
        Model before = p.m;
        Edit edit(p.m, {grabbed}, drag.policy);
        ASSERT_TRUE(edit.grab_ok()) << "seed " << seed << ": a good animation must be grabbable";
        // The band holds the target's clamp; pin the set variables at the clamped target.
        const auto [ct, cv] = clamped_target(edit, drag);
        auto statuses = edit.statuses();
        std::vector<std::pair<VarId, int64_t>> pinned;
        std::vector<VarId> movable;
        for (const auto& st : statuses) {
            const ControlPoint& cp = p.m.cp(st.cp);
            if (st.time == VarStatus::Free || st.time == VarStatus::Frozen) movable.push_back(cp.time_var);
            if (st.value == VarStatus::Free || st.value == VarStatus::Frozen) movable.push_back(cp.value_var);
        }
        for (VarId var : p.vars) {
            if (var == p.m.cp(grabbed).time_var) pinned.push_back({var, static_cast<int64_t>(ct)});
            else if (var == p.m.cp(grabbed).value_var) pinned.push_back({var, static_cast<int64_t>(cv)});
            else if (std::find(movable.begin(), movable.end(), var) == movable.end())
                pinned.push_back({var, p.m.var(var).value});
        }
        const bool possible = !brute_force(p.m, p.vars, pinned).empty();
        const bool ok = drag_to(edit, p.m, before, drag);
        EXPECT_EQ(ok, possible) << "seed " << seed << ": repair " << (ok ? "found" : "missed") << " a solution";
        if (!ok) {
            ++refused;
            continue;
        }
        edit.commit();
        ++repaired;
        EXPECT_TRUE(all_satisfied(p.m)) << "seed " << seed;
        EXPECT_DOUBLE_EQ(p.m.cp_time(grabbed), ct) << "seed " << seed;
        EXPECT_DOUBLE_EQ(p.m.cp_value(grabbed), cv) << "seed " << seed;
        for (const auto& [var, value] : pinned) EXPECT_EQ(p.m.var(var).value, value) << "seed " << seed << ": a blocking variable moved";
    }
    EXPECT_GT(repaired, 500);
    EXPECT_GT(refused, 20);
}

// As above, with the values between grid points (a capture's): blocking variables keep those
// exact values, so a repair must meet every constraint with them exactly, not only on the
// grid points the search reasons on, or say there is none; and it must find one whenever the
// free variables have grid points that do.
TEST(Properties, RepairsNextToValuesBetweenGridPointsHoldExactly) {
    int repaired = 0, refused = 0, missed = 0;
    for (uint64_t seed = 1; seed <= 2500; ++seed) {
        auto solutions = brute_force(make_problem(seed).m, make_problem(seed).vars);
        if (solutions.empty()) continue;
        std::mt19937_64 rng(seed * 7919);
        const auto& grid_start = solutions[rng() % solutions.size()];
        std::array<double, 6> start;
        std::uniform_real_distribution<double> offset(-0.45, 0.45);
        for (size_t i = 0; i < 6; ++i) {
            start[i] = static_cast<double>(grid_start[i]);
            if (i % 2 == 1) start[i] = std::clamp(start[i] + offset(rng), 0.0, static_cast<double>(kValueMax));
        }
        Problem p = make_problem(seed, start);
        const RandomDrag drag = random_drag(p, rng);
        const CpId grabbed = drag.grabbed;
        Model before = p.m;
        Edit edit(p.m, {grabbed}, drag.policy);
        if (!edit.grab_ok()) continue;
        const auto [ct, cv] = clamped_target(edit, drag);
        // brute force over the set and free variables on their grid points, the blocking ones
        // at their exact values
        std::vector<VarId> searched;
        std::vector<std::pair<VarId, int64_t>> pinned;
        for (const auto& st : edit.statuses()) {
            const ControlPoint& cp = p.m.cp(st.cp);
            if (st.time != VarStatus::Blocking) searched.push_back(cp.time_var);
            if (st.value != VarStatus::Blocking) searched.push_back(cp.value_var);
            if (st.cp == grabbed && st.time == VarStatus::Set) pinned.push_back({cp.time_var, static_cast<int64_t>(ct)});
            if (st.cp == grabbed && st.value == VarStatus::Set) pinned.push_back({cp.value_var, static_cast<int64_t>(cv)});
        }
        const bool possible = !brute_force(p.m, searched, pinned).empty();
        const bool ok = drag_to(edit, p.m, before, drag);
        if (possible && !ok) ++missed;
        if (!ok) {
            ++refused;
            continue;
        }
        edit.commit();
        ++repaired;
        // every constraint of a set or free variable holds exactly (one of blocking variables
        // alone may have been broken before: a repair leaves those alone)
        for (ConstraintId c = 0; c < p.m.constraint_count(); ++c) {
            const Constraint& k = p.m.constraint(c);
            if (!k.alive) continue;
            double x[4];
            bool touched = false;
            for (int i = 0; i < k.arity; ++i) {
                x[i] = p.m.var(k.vars[i]).exact;
                touched = touched || std::find(searched.begin(), searched.end(), k.vars[i]) != searched.end();
            }
            EXPECT_TRUE(!touched || k.satisfied(x, 1e-9)) << "seed " << seed << "\n" << describe(p.m);
        }
        for (VarId var : p.vars)
            if (std::find(searched.begin(), searched.end(), var) == searched.end())
                EXPECT_EQ(p.m.var(var).exact, before.var(var).exact) << "seed " << seed << ": a blocking variable moved";
    }
    std::printf("repaired %d, refused %d, of them missed %d\n", repaired, refused, missed);
    EXPECT_EQ(missed, 0);
    EXPECT_GT(repaired, 500);
    EXPECT_GT(refused, 20);
}
