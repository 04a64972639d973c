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

Problem make_problem(uint64_t seed) {
    std::mt19937_64 rng(seed);
    Problem p;
    ChannelId a = p.m.add_channel("A", 0, kValueMax, 0);
    ChannelId b = p.m.add_channel("B", 0, kValueMax, 0);
    auto ia = p.m.set_cps(a, std::vector<double>{0, 2}, std::vector<double>{0, 1});
    auto ib = p.m.set_cps(b, std::vector<double>{1}, std::vector<double>{2});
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
    const uint32_t policies[] = {MIEN_BLOCK_LOCAL, MIEN_BLOCK_LEFT_TO_RIGHT, MIEN_BLOCK_KEEP_TIMING,
                                 MIEN_BLOCK_KEEP_VALUES, MIEN_BLOCK_LOCAL | MIEN_BLOCK_KEEP_TIMING, 0};
    for (uint64_t seed = 1; seed <= 2500; ++seed) {
        Problem p = make_problem(seed);
        auto solutions = brute_force(p.m, p.vars);
        if (solutions.empty()) continue;
        std::mt19937_64 rng(seed * 7919);
        const auto& start = solutions[rng() % solutions.size()];
        for (size_t i = 0; i < p.vars.size(); ++i) p.m.assign(p.vars[i], start[i]);
        for (ChannelId c = 0; c < p.m.channel_count(); ++c) p.m.resort_channel(c);
        ASSERT_TRUE(all_satisfied(p.m));
        const int which = static_cast<int>(rng() % 3);
        const CpId grabbed = p.cps[static_cast<size_t>(which)];
        BlockingPolicy policy{policies[rng() % 6], static_cast<double>(rng() % 4)};
        Model before = p.m;
        Edit edit(p.m, {grabbed}, policy);
        ASSERT_TRUE(edit.grab_ok()) << "seed " << seed << ": a good animation must be grabbable";
        const double t = static_cast<double>(rng() % (kTimeMax + 1)), v = static_cast<double>(rng() % (kValueMax + 1));
        double tt[] = {t}, vv[] = {v};
        // The band holds the target's clamp; pin the set variables at the clamped target.
        const Band band = edit.bands()[0];
        const double ct = std::clamp(t, band.time.lo, band.time.hi), cv = std::clamp(v, band.value.lo, band.value.hi);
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
        const bool ok = edit.update(tt, vv, false, nullptr);
        EXPECT_EQ(ok, possible) << "seed " << seed << ": repair " << (ok ? "found" : "missed") << " a solution";
        for (size_t i = 0; i < p.m.var_count(); ++i)  // nothing changes before commit
            ASSERT_EQ(p.m.var(static_cast<VarId>(i)).value, before.var(static_cast<VarId>(i)).value);
        if (!ok) {
            ++refused;
            EXPECT_FALSE(edit.conflict().message.empty());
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
