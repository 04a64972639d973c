// The undo log's compact records: runs of consecutive constraints, a removed constraint as one
// record with its list positions packed, the records skipped for what rollback drops whole.
// Each model test fails a change at every one of its steps and compares the whole model with a
// copy taken before, then makes the same change on both, so that a free list or a variable's
// list taken back in another order shows too.
#include <gtest/gtest.h>

#include <fmt/format.h>
#include <functional>
#include <string>
#include <vector>

#include "core/error.hpp"
#include "core/undo_log.hpp"
#include "helpers.hpp"

namespace {

using namespace mien;
using namespace mien::testing;

std::string dump(const Model& m) {
    std::string o;
    for (ChannelId c = 0; c < m.channel_count(); ++c) {
        o += fmt::format("channel {}:", c);
        for (CpId id : m.channel(c).cps) o += fmt::format(" {}({},{})", id, m.cp(id).time_var, m.cp(id).value_var);
        o += "\n";
    }
    for (VarId v = 0; v < m.var_count(); ++v) {
        const Variable& x = m.var(v);
        o += fmt::format("var {} {} {} {} {}:", v, x.alive, x.cp, x.value, x.exact);
        for (ConstraintId k : m.constraints_of(v)) o += fmt::format(" {}", k);
        o += "\n";
    }
    for (ConstraintId k = 0; k < m.constraint_count(); ++k) {
        const ConstraintCore& c = m.core(k);
        // A dead slot shows only its flags (the rest is overwritten when it is reused).
        if (!c.alive()) {
            o += fmt::format("constraint {} dead {}\n", k, c.flags);
            continue;
        }
        const Constraint full = m.constraint(k);
        o += fmt::format("constraint {} {} {} {} {} ({} {} {} {}) r{} [{}, {}] [{}, {}]\n", k, c.flags,
                         static_cast<int>(c.kind), c.arity, c.time_slots, c.vars[0], c.vars[1], c.vars[2], c.vars[3],
                         c.requirement, c.lo, c.hi, full.allowed.lo, full.allowed.hi);
    }
    o += fmt::format("alive {}\n", m.alive_constraint_count());
    for (RequirementId r : m.live_requirements()) {
        const Requirement& req = m.requirement(r);
        o += fmt::format("requirement {} posed {}\n", r, req.posed);
        for (size_t slot = 0; slot < req.tuples.size(); ++slot)
            for (const auto [tuple, ids] : req.tuples[slot])
                o += fmt::format("  {}: {},{} -> {}\n", slot, tuple.first, tuple.second, fmt::join(ids, ","));
    }
    return o;
}

// Fails `change` (one model change) at its n-th step for n = 1, 2, ... until it succeeds:
// after each failure the model is as before, and the change then made on it and on a copy
// taken before gives the same model. Returns how many steps failed.
int fail_at_every_step(Model& m, const std::function<void(Model&)>& change) {
    int failures = 0;
    for (int64_t n = 1;; ++n) {
        const Model before = m;
        const std::string expected = dump(before);
        m.begin_change();
        m.inject_failure_after(n);
        try {
            change(m);
            m.inject_failure_after(0);
            m.keep_change();
            return failures;
        } catch (const Error&) {
            m.inject_failure_after(0);
            m.roll_back_change();
        }
        ++failures;
        EXPECT_EQ(dump(m), expected) << "after a failure at step " << n;
        Model again = before;
        for (Model* each : {&m, &again}) {
            each->begin_change();
            change(*each);
            each->keep_change();
        }
        EXPECT_EQ(dump(m), dump(again)) << "the change made again after a failure at step " << n;
        // Back to before, through the same log.
        m = before;
        if (::testing::Test::HasFailure()) return failures;
    }
}

struct Take {
    Model m;
    std::vector<ChannelId> channels;
    RequirementId range = -1, speed = -1, pair = -1;

    explicit Take(int keys) {
        for (int c = 0; c < 3; ++c) {
            channels.push_back(m.add_channel(fmt::format("ch{}", c), 0, 1, 0));
            std::vector<double> t, v;
            for (int j = 0; j < keys; ++j) {
                t.push_back(3.0 * j);
                v.push_back(0.4 + 0.1 * ((j + c) % 3));
            }
            m.set_cps(channels.back(), t, v);
        }
    }
    void pose_all() {
        range = each_channel(m, "range", TupleKind::EachCp, {}, ConstraintKind::Range, {V(0)}, {0, 0.95});
        speed = each_channel(m, "speed", TupleKind::Consecutive, {}, ConstraintKind::Quotient, {V(1), V(0), T(1), T(0)},
                             {-0.5, 0.5});
        pair = each_channel(m, "pair", TupleKind::Paired, {channels[0], channels[1]}, ConstraintKind::Difference,
                            {V(0), V(1)}, {-0.3, 0.3});
    }
    void set_posed(Model& into, bool posed) const {
        for (RequirementId r : {range, speed, pair}) into.set_posed(r, posed);
    }
    // The same on the take, as a change that succeeded (its records dropped).
    void set_posed_kept(bool posed) {
        m.begin_change();
        set_posed(m, posed);
        m.keep_change();
    }
};

TEST(UndoLog, RunsJoinConsecutiveConstraintsUpOrDownAndReplayNewestFirst) {
    UndoLog log;
    Model model;
    const UndoLog::Mark start = log.mark();
    for (uint32_t id = 10; id < 20; ++id) log.record_constraint(UndoLog::Op::Unlink, id, 3, 0);  // one run, up
    for (uint32_t id = 40; id > 30; --id) log.record_constraint(UndoLog::Op::FreeReused, id, 3, 1);  // one, down
    log.record_constraint(UndoLog::Op::FreeReused, 30, 1, 1);    // another mask: a new run
    log.record_constraint(UndoLog::Op::FreeReused, 28, 1, 1);    // a gap: a new run
    for (uint32_t id = 5; id < 9; ++id) log.record_constraint(UndoLog::Op::Reinstate, id, 0x0102FF00u + id, 0);
    EXPECT_EQ(log.record_count(), 5u);
    const UndoLog::Mark inner = log.mark();
    log.record_constraint(UndoLog::Op::Reinstate, 9, 0x0102FF09u, 0);  // continues, but after a mark
    EXPECT_EQ(log.record_count(), 6u);

    std::vector<std::string> replayed;
    auto replay = [&](const UndoLog::Record& r) {
        EXPECT_EQ(r.index, 1);
        replayed.push_back(fmt::format("{} {} {:x} {}", static_cast<int>(r.op), r.a, r.b, r.position));
    };
    log.undo_to(inner, model, replay);
    EXPECT_EQ(replayed, std::vector<std::string>{"4 9 102ff09 0"});
    replayed.clear();
    log.undo_to(start, model, replay);
    std::vector<std::string> expected;
    for (uint32_t id = 8; id >= 5; --id) expected.push_back(fmt::format("4 {} {:x} 0", id, 0x0102FF00u + id));
    expected.push_back("3 28 1 1");
    expected.push_back("3 30 1 1");
    for (uint32_t id = 31; id <= 40; ++id) expected.push_back(fmt::format("3 {} 3 1", id));
    for (uint32_t id = 19; id >= 10; --id) expected.push_back(fmt::format("2 {} 3 0", id));
    EXPECT_EQ(replayed, expected);
    EXPECT_EQ(log.record_count(), 0u);
}

TEST(UndoLog, AWithdrawalFailedAtEachStepLeavesTheModelAsItWas) {
    Take take(30);
    take.pose_all();
    // Ids ascending, as first posed.
    EXPECT_GT(fail_at_every_step(take.m, [&](Model& m) { take.set_posed(m, false); }), 150);
    // Posed again from the free list: ids descending.
    take.set_posed_kept(true);
    EXPECT_GT(fail_at_every_step(take.m, [&](Model& m) { take.set_posed(m, false); }), 150);
}

TEST(UndoLog, APoseFailedAtEachStepLeavesTheModelAsItWas) {
    Take take(30);
    take.pose_all();
    take.set_posed_kept(false);
    // In slots freed before the change.
    EXPECT_GT(fail_at_every_step(take.m, [&](Model& m) { take.set_posed(m, true); }), 150);
}

TEST(UndoLog, ANewRequirementFailedAtEachStepLeavesTheModelAsItWas) {
    Take take(30);
    // Appended constraints on variables that existed before.
    EXPECT_GT(fail_at_every_step(take.m, [&](Model& m) {
                  each_channel(m, "speed", TupleKind::Consecutive, {}, ConstraintKind::Quotient, {V(1), V(0), T(1), T(0)},
                               {-0.5, 0.5});
              }),
              80);
}

TEST(UndoLog, KeysLoadedFailedAtEachStepLeaveTheModelAsItWas) {
    Take take(10);
    take.pose_all();
    // New variables under posed requirements: the constraints on them alone need no record.
    const ChannelId added = take.m.add_channel("added", 0, 1, 0);
    EXPECT_GT(fail_at_every_step(take.m,
                                 [&](Model& m) {
                                     m.set_cps(added, std::vector<double>{0, 3, 6, 9, 12},
                                               std::vector<double>{0.1, 0.2, 0.3, 0.2, 0.1});
                                     m.insert_cp(take.channels[0], 4, 0.5);
                                 }),
              10);
    // Keys replaced: their constraints freed and their slots reused in the same change.
    EXPECT_GT(fail_at_every_step(take.m,
                                 [&](Model& m) {
                                     m.set_cps(take.channels[1], std::vector<double>{0, 6, 9, 15},
                                               std::vector<double>{0.5, 0.5, 0.6, 0.6});
                                 }),
              10);
}

TEST(UndoLog, AWithdrawalAndAPoseInOneChangeFailedAtEachStepLeaveTheModelAsItWas) {
    Take take(20);
    take.pose_all();
    const RequirementId other =
        each_channel(take.m, "other", TupleKind::EachCp, {}, ConstraintKind::Range, {V(0)}, {0.05, 0.9});
    take.m.set_posed(other, false);
    // The pose reuses the slots the withdrawal freed in the same change.
    EXPECT_GT(fail_at_every_step(take.m,
                                 [&](Model& m) {
                                     m.set_posed(take.speed, false);
                                     m.set_posed(other, true);
                                     m.set_posed(take.range, false);
                                 }),
              80);
}

TEST(UndoLog, AKeyInMoreListEntriesThanAByteNamesIsTakenBackExactly) {
    Take take(4);
    take.pose_all();
    const CpId key = take.m.channel(take.channels[0]).cps[1];
    std::vector<RequirementId> locals;
    for (int i = 0; i < 300; ++i)
        locals.push_back(fixed(take.m, fmt::format("hold{}", i), {key}, ConstraintKind::Range, {V(0)}, {0, 1}));
    ASSERT_GT(take.m.constraints_of(take.m.cp(key).value_var).size(), 300u);
    EXPECT_GT(fail_at_every_step(take.m,
                                 [&](Model& m) {
                                     for (RequirementId r : locals) m.set_posed(r, false);
                                     take.set_posed(m, false);
                                 }),
              300);
}

TEST(UndoLog, AnInnerChangeTakenBackLeavesTheOuterOnesRecords) {
    Take take(20);
    take.pose_all();
    const std::string start = dump(take.m);
    take.m.begin_change();
    each_channel(take.m, "low", TupleKind::EachCp, {}, ConstraintKind::Range, {V(0)}, {0.05, 1});
    const std::string outer = dump(take.m);
    // The same kind of constraints, on the next ids.
    take.m.begin_change();
    each_channel(take.m, "high", TupleKind::EachCp, {}, ConstraintKind::Range, {V(0)}, {0, 0.9});
    take.m.roll_back_change();
    EXPECT_EQ(dump(take.m), outer);
    take.m.roll_back_change();
    EXPECT_EQ(dump(take.m), start);
}

}  // namespace
