// The insertion region against the brute-force one (a model copy with the CP really inserted,
// per grid point) on random small models: equal where it claims exactness, containing it
// elsewhere. Also: the model is not changed, and the errors.
#include <gtest/gtest.h>

#include <cstdio>
#include <memory>
#include <random>

#include "core/error.hpp"
#include "core/insertion_region.hpp"
#include "core/model.hpp"
#include "helpers.hpp"
#include "mien/mien.h"
#include "support/insertion_region_oracle.hpp"

using namespace mien;
using namespace mien::testing;

namespace {

constexpr double kTimeMax = 24;

ConstraintPattern expression_pattern(std::vector<Slot> slots, const std::shared_ptr<Expr>& expr, Interval allowed) {
    ConstraintPattern p = pattern(ConstraintKind::General, std::move(slots), allowed);
    p.expr = expr;
    return p;
}

RequirementId add_template(Model& m, const std::string& name, Template t) {
    RequirementInfo info;
    info.name = name;
    info.set = "test";
    info.scope = t.tuples == TupleKind::Paired ? Scope::Coupled : Scope::Channel;
    return m.add_requirement(info, std::move(t));
}

Interval random_bounds(std::mt19937_64& rng, double lo, double hi) {
    std::uniform_real_distribution<double> u(lo, hi);
    double a = u(rng), b = u(rng);
    if (a > b) std::swap(a, b);
    return {a, b};
}

// Three channels of up to six CPs, values often between grid points, and one to five
// requirements of the kinds the templates have.
Model random_model(uint64_t seed) {
    std::mt19937_64 rng(seed);
    ModelOptions o;
    o.time_min = 0;
    o.time_max = kTimeMax;
    o.value_step = std::array{0.25, 0.1, 0.05}[rng() % 3];
    o.min_gap = rng() % 3 == 0 ? 2 : 0;
    Model m(o);
    std::uniform_real_distribution<double> unit(0, 1);
    for (const char* name : {"A", "B", "C"}) {
        const ChannelId c = m.add_channel(name, 0, 1, 0);
        std::vector<double> times, values;
        for (int t = 0; t <= static_cast<int>(kTimeMax); ++t)
            if (rng() % 5 == 0) {
                times.push_back(t);
                const double v = unit(rng);
                values.push_back(rng() % 2 ? v : std::round(v / o.value_step) * o.value_step);
            }
        if (times.size() > 6) {
            times.resize(6);
            values.resize(6);
        }
        m.set_cps(c, times, values);
    }
    if (rng() % 4 == 0) m.set_auto_align(false);
    const int n = 1 + static_cast<int>(rng() % 5);
    for (int k = 0; k < n; ++k) {
        const std::string name = "r" + std::to_string(k);
        Template t;
        const ChannelId c0 = static_cast<ChannelId>(rng() % 3);
        const ChannelId c1 = (c0 + 1 + static_cast<ChannelId>(rng() % 2)) % 3;
        if (rng() % 4 == 0) t.time_range = {static_cast<double>(rng() % 10), 10 + static_cast<double>(rng() % 15)};
        switch (rng() % 9) {
            case 0:  // a range of values, on every channel or one
                t.tuples = TupleKind::EachCp;
                if (rng() % 2) t.channels = {c0};
                t.patterns.push_back(pattern(ConstraintKind::Range, {V(0)}, random_bounds(rng, 0, 1)));
                break;
            case 1:  // a speed limit
                t.tuples = TupleKind::Consecutive;
                t.patterns.push_back(pattern(ConstraintKind::Quotient, {V(1), V(0), T(1), T(0)},
                                             {-0.05 - 0.2 * unit(rng), 0.05 + 0.2 * unit(rng)}));
                break;
            case 2:  // keys at least some frames apart
                t.tuples = TupleKind::Consecutive;
                t.channels = {c0};
                t.patterns.push_back(pattern(ConstraintKind::Difference, {T(1), T(0)}, {1.0 + static_cast<double>(rng() % 4), kInf}));
                break;
            case 3:  // a change between neighbours
                t.tuples = TupleKind::Consecutive;
                t.patterns.push_back(pattern(ConstraintKind::Difference, {V(1), V(0)}, random_bounds(rng, -0.6, 0.6)));
                break;
            case 4:  // symmetry: aligned, same times, values close
                t.tuples = TupleKind::Paired;
                t.channels = {c0, c1};
                t.align = true;
                t.patterns.push_back(pattern(ConstraintKind::Difference, {T(0), T(1)}, {0, 0}));
                t.patterns.push_back(pattern(ConstraintKind::Difference, {V(0), V(1)}, {-0.1 - 0.2 * unit(rng), 0.1}));
                break;
            case 5:  // coupled, not aligned
                t.tuples = TupleKind::Paired;
                t.channels = {c0, c1};
                t.patterns.push_back(pattern(ConstraintKind::Difference, {V(0), V(1)}, random_bounds(rng, -0.5, 0.5)));
                break;
            case 6:  // a ratio between paired channels
                t.tuples = TupleKind::Paired;
                t.channels = {c0, c1};
                t.align = rng() % 2 == 0;
                t.patterns.push_back(pattern(ConstraintKind::Ratio, {V(0), V(1)}, {0.5 + unit(rng), 2 + unit(rng)}));
                break;
            case 7: {  // an expression: one of a key's value squared, or a pair's product
                auto e = std::make_shared<Expr>();
                t.tuples = rng() % 2 ? TupleKind::EachCp : TupleKind::Consecutive;
                if (t.tuples == TupleKind::EachCp) {
                    const int32_t x = e->variable(0);
                    e->binary(ExprOp::Add, e->binary(ExprOp::Mul, x, x), x);  // v^2 + v: twice the same
                    t.patterns.push_back(expression_pattern({V(0)}, e, random_bounds(rng, 0, 2)));
                } else {
                    e->binary(ExprOp::Mul, e->variable(0), e->variable(1));
                    t.patterns.push_back(expression_pattern({V(0), V(1)}, e, random_bounds(rng, 0, 1)));
                }
                break;
            }
            case 8: {  // a fixed tuple between two keys that exist (insertions leave it alone)
                const auto& cps = m.channel(c0).cps;
                if (cps.size() < 2) continue;
                fixed(m, name, {cps[0], cps[1]}, ConstraintKind::Difference, {V(1), V(0)}, random_bounds(rng, -1, 1));
                continue;
            }
        }
        add_template(m, name, std::move(t));
    }
    return m;
}

bool same(Interval a, Interval b) { return (a.empty() && b.empty()) || a == b; }
bool contains(Interval outer, Interval inner) { return inner.empty() || (outer.lo <= inner.lo && inner.hi <= outer.hi); }

}  // namespace

TEST(InsertionRegion, EqualsTheBruteForceWhereExactAndContainsItElsewhere) {
    int points = 0, feasible = 0, exact = 0, wider = 0, whole_domain = 0, inexact = 0, trial_failed = 0;
    for (uint64_t seed = 1; seed <= 700; ++seed) {
        const Model m = random_model(seed);
        for (ChannelId c = 0; c < m.channel_count(); ++c) {
            std::vector<std::pair<double, Interval>> expected;
            try {
                expected = insertion_region_by_copies(m, c, 0, kTimeMax);
            } catch (const Error&) {
                ++trial_failed;  // a real insertion fails here (channels to align that are not)
                continue;
            }
            const auto got = insertion_region(m, c, 0, kTimeMax);
            ASSERT_EQ(got.size(), expected.size()) << "seed " << seed << " channel " << c;
            for (size_t i = 0; i < got.size(); ++i) {
                const auto& [time, value] = expected[i];
                ASSERT_EQ(got[i].time, time);
                ++points;
                feasible += !value.empty();
                if (got[i].exact) {
                    ++exact;
                    EXPECT_TRUE(same(got[i].value, value))
                        << "seed " << seed << " channel " << c << " t=" << time << ": [" << got[i].value.lo << ", "
                        << got[i].value.hi << "] claimed exact, brute force [" << value.lo << ", " << value.hi << "]";
                } else {
                    ++inexact;
                    EXPECT_TRUE(contains(got[i].value, value))
                        << "seed " << seed << " channel " << c << " t=" << time << ": [" << got[i].value.lo << ", "
                        << got[i].value.hi << "] misses brute force's [" << value.lo << ", " << value.hi << "]";
                    wider += !same(got[i].value, value);
                    whole_domain += got[i].value == Interval{0, 1};  // the channels' domain
                }
            }
        }
    }
    std::printf("%d points (%d feasible): %d exact, %d outer approximations, of them %d strictly wider and %d "
                "the whole value domain; %d channels where a real insertion fails\n",
                points, feasible, exact, inexact, wider, whole_domain, trial_failed);
    // the generator must reach every case, or the comparison proves little
    EXPECT_GT(points, 30000);
    EXPECT_GT(feasible, 10000);
    EXPECT_GT(points - feasible, 5000);
    EXPECT_GT(inexact, 0);
    EXPECT_GT(exact, points * 95 / 100);
}

TEST(InsertionRegion, LeavesTheModelAsItWas) {
    const Model m = random_model(11);
    const size_t vars = m.var_count(), constraints = m.alive_constraint_count();
    const CpId cps = m.cp_id_limit();
    insertion_region(m, 0, 0, kTimeMax);
    EXPECT_EQ(m.var_count(), vars);
    EXPECT_EQ(m.alive_constraint_count(), constraints);
    EXPECT_EQ(m.cp_id_limit(), cps);
}

TEST(InsertionRegion, RefusesBadArguments) {
    const Model m = random_model(3);
    auto status_of = [&](ChannelId c, double t0, double t1) {
        try {
            insertion_region(m, c, t0, t1);
        } catch (const Error& e) {
            return e.status();
        }
        return MIEN_OK;
    };
    EXPECT_EQ(status_of(7, 0, 1), MIEN_ERROR_NOT_FOUND);
    EXPECT_EQ(status_of(0, 5, 1), MIEN_ERROR_INVALID_ARGUMENT);
    EXPECT_EQ(status_of(0, 0, kInf), MIEN_ERROR_INVALID_ARGUMENT);
    EXPECT_EQ(status_of(0, 0, 200001), MIEN_ERROR_INVALID_ARGUMENT);
    EXPECT_EQ(status_of(0, -5, 3), MIEN_ERROR_INVALID_ARGUMENT);  // before the time domain
    EXPECT_EQ(status_of(0, 0, 3), MIEN_OK);
}
