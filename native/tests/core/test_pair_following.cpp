// A pair template's table followed one key at a time (a key inserted or removed next to it)
// holds exactly what expanding the template afresh at each key gave before: the same random
// edits on two models, one with the one-key path off, leave the same keys, tuples and
// constraints after every edit, rolled-back changes and times moved between them included.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <sstream>
#include <string>

#include "core/error.hpp"
#include "core/model.hpp"
#include "helpers.hpp"

using namespace mien;
using namespace mien::testing;

namespace {

struct Twins {
    Model followed, reference;
    template <class F>
    void both(F&& f) {
        f(followed);
        f(reference);
    }
};

std::vector<ConstraintPattern> pair_patterns(bool tie_times) {
    std::vector<ConstraintPattern> out{pattern(ConstraintKind::Difference, {V(0), V(1)}, {-0.6, 0.6})};
    if (tie_times) out.push_back(pattern(ConstraintKind::Difference, {T(0), T(1)}, {0, 0}));
    return out;
}

// Everything the two paths could differ in, ids of constraints left out (the order in which
// freed ids are reused is not what is compared).
std::string describe(const Model& m) {
    std::ostringstream out;
    for (ChannelId c = 0; c < m.channel_count(); ++c) {
        out << "channel " << c << ":";
        for (CpId p : m.channel(c).cps) out << " " << p << "@" << m.var(m.cp(p).time_var).value << "=" << m.var(m.cp(p).value_var).value;
        out << "\n";
    }
    for (RequirementId id : m.live_requirements()) {
        const Requirement& r = m.requirement(id);
        out << "requirement " << id << (r.posed ? " posed" : " withdrawn") << "\n";
        for (size_t slot = 0; slot < r.tuples.size(); ++slot)
            for (const auto [key, list] : r.tuples[slot]) {
                out << "  " << slot << " (" << key.first << "," << key.second << ")";
                for (ConstraintId k : list) {
                    const Constraint c = m.constraint(k);
                    out << " [" << static_cast<int>(c.kind) << (c.alive ? "" : " dead");
                    for (int i = 0; i < c.arity; ++i) out << " " << c.vars[i];
                    out << " " << c.allowed.lo << " " << c.allowed.hi << "]";
                }
                out << "\n";
            }
    }
    out << "alive constraints " << m.alive_constraint_count() << "\n";
    return out.str();
}

// A time index strictly between the neighbours of the CP at `index` of channel c, other than
// its own; -1 when there is none.
int64_t free_time_between(const Model& m, ChannelId c, size_t index, std::mt19937_64& rng) {
    const auto& list = m.channel(c).cps;
    const int64_t lo = index > 0 ? m.var(m.cp(list[index - 1]).time_var).value + 1 : 0;
    const int64_t hi = index + 1 < list.size() ? m.var(m.cp(list[index + 1]).time_var).value - 1 : 120;
    const int64_t own = m.var(m.cp(list[index]).time_var).value;
    if (hi - lo < 1) return -1;
    int64_t t = std::uniform_int_distribution<int64_t>(lo, hi)(rng);
    return t == own ? (t == hi ? lo : t + 1) : t;
}

// The "step" template's table on channel c holds exactly its neighbouring CPs.
bool neighbours_are_tuples(const Model& m, ChannelId c) {
    for (RequirementId id : m.live_requirements()) {
        const Requirement& r = m.requirement(id);
        if (r.tmpl.tuples != TupleKind::Consecutive || !r.posed) continue;
        const auto& list = m.channel(c).cps;
        std::vector<TupleKey> expected, held;
        for (size_t j = 0; j + 1 < list.size(); ++j) expected.push_back({list[j], list[j + 1]});
        if (r.tuples.size() > static_cast<size_t>(c) + 1)
            for (const auto [key, ids] : r.tuples[static_cast<size_t>(c) + 1]) held.push_back(key);
        std::sort(expected.begin(), expected.end());
        if (held != expected) return false;
    }
    return true;
}

struct Tally {
    int edits = 0, followed = 0;  // key edits next to a fresh pair table, and those it followed
};

void run(uint64_t seed, Tally& tally) {
    std::mt19937_64 rng(seed);
    auto chance = [&](double p) { return std::bernoulli_distribution(p)(rng); };
    auto pick = [&](int n) { return std::uniform_int_distribution<int>(0, n - 1)(rng); };
    Twins w;
    w.reference.set_pairs_followed(false);
    std::vector<ChannelId> channels;
    for (const char* name : {"L", "R", "X"}) {
        ChannelId c = -1;
        w.both([&](Model& m) { c = m.add_channel(name, 0, 1, 0); });
        channels.push_back(c);
    }
    // Left and right keyed at mostly the same frames, some on one side only.
    for (ChannelId c : {channels[0], channels[1], channels[2]}) {
        std::vector<double> times, values;
        for (int f = 0; f <= 120; f += 4)
            if (c == channels[2] || !chance(0.1)) {
                times.push_back(f);
                values.push_back(0.1 + 0.8 * std::uniform_real_distribution<double>(0, 1)(rng));
            }
        w.both([&](Model& m) { m.set_cps(c, times, values); });
    }
    const bool align = chance(0.5), tie = chance(0.7), second_pair = chance(0.5);
    const Interval range = chance(0.4) ? Interval{30, 90} : Interval::all();
    w.both([&](Model& m) {
        coupled(m, "pair", channels[0], channels[1], pair_patterns(tie), align, range);
        if (second_pair) coupled(m, "pair", channels[1], channels[2], pair_patterns(true));
        each_channel(m, "range", TupleKind::EachCp, {}, ConstraintKind::Range, {V(0)}, {0, 1});
        each_channel(m, "step", TupleKind::Consecutive, {channels[0]}, ConstraintKind::Difference, {V(1), V(0)}, {-0.9, 0.9});
    });
    // The same draws for both models: decided first, then done on each.
    for (int step = 0; step < 400; ++step) {
        const int what = pick(20);
        const ChannelId c = channels[static_cast<size_t>(pick(3))];
        std::vector<std::string> errors(2);
        std::vector<uint64_t> stamps_before;
        for (RequirementId id : w.followed.live_requirements()) {
            const Requirement& r = w.followed.requirement(id);
            stamps_before.push_back(r.tuples.empty() ? 0 : r.tuples[0].expanded_at());
        }
        const size_t n = w.followed.channel(c).cps.size();
        const size_t index = n ? static_cast<size_t>(pick(static_cast<int>(n))) : 0;
        const int64_t moved = n ? free_time_between(w.followed, c, index, rng) : -1;
        const double time = std::uniform_int_distribution<int>(0, 120)(rng);
        const double value = std::uniform_real_distribution<double>(0.05, 0.95)(rng);
        const bool roll_back = chance(0.1);
        const RequirementId toggled = w.followed.live_requirements()[static_cast<size_t>(pick(static_cast<int>(w.followed.live_requirements().size())))];
        int slot = 0;
        w.both([&](Model& m) {
            auto& error = errors[static_cast<size_t>(slot++)];
            try {
                if (roll_back) m.begin_change();
                if (what < 8) {
                    m.insert_cp(c, time, value);
                } else if (what < 16) {
                    if (n) m.remove_cp(m.channel(c).cps[index]);
                } else if (what < 18) {
                    if (moved >= 0) m.assign(m.cp(m.channel(c).cps[index]).time_var, moved);
                } else if (what < 19) {
                    m.set_posed(toggled, !m.requirement(toggled).posed);
                } else {
                    m.set_auto_align(!m.auto_align());
                }
                if (roll_back) m.roll_back_change();
            } catch (const Error& e) {
                error = e.what();
                if (roll_back) m.roll_back_change();
            }
        });
        ASSERT_EQ(errors[0], errors[1]) << "seed " << seed << " step " << step;
        ASSERT_EQ(describe(w.followed), describe(w.reference)) << "seed " << seed << " step " << step << " edit " << what;
        ASSERT_TRUE(neighbours_are_tuples(w.followed, channels[0])) << "seed " << seed << " step " << step;
        if (what < 16 && !roll_back && errors[0].empty()) {
            size_t i = 0;
            for (RequirementId id : w.followed.live_requirements()) {
                const Requirement& r = w.followed.requirement(id);
                const uint64_t before = stamps_before[i++];
                if (r.tmpl.tuples != TupleKind::Paired || before == 0 || !r.posed) continue;
                ++tally.edits;
                tally.followed += !r.tuples.empty() && r.tuples[0].expanded_at() == before;
            }
        }
    }
}

}  // namespace

TEST(PairFollowing, OneKeyAtATimeGivesWhatAFreshExpansionGives) {
    Tally tally;
    for (uint64_t seed = 1; seed <= 40; ++seed) {
        run(seed, tally);
        if (HasFatalFailure()) return;
    }
    // The one-key path is what was tested: most edits next to a fresh table were followed.
    EXPECT_GT(tally.edits, 1000);  // about 180 a seed
    EXPECT_GT(tally.followed, tally.edits / 2) << tally.followed << " of " << tally.edits;
}

TEST(PairFollowing, AFollowedTableKeepsItsStampAndAMovedTimeEndsIt) {
    Model m;
    const ChannelId l = m.add_channel("L", 0, 1, 0), r = m.add_channel("R", 0, 1, 0);
    m.set_cps(l, std::vector<double>{0, 10, 20, 30}, std::vector<double>{0.1, 0.2, 0.3, 0.4});
    m.set_cps(r, std::vector<double>{0, 10, 20, 30}, std::vector<double>{0.1, 0.2, 0.3, 0.4});
    const RequirementId id = coupled(m, "pair", l, r, pair_patterns(true), true);
    const uint64_t stamp = m.requirement(id).tuples[0].expanded_at();
    ASSERT_NE(stamp, 0u);
    const CpId key = m.insert_cp(l, 15, 0.25);  // alignment inserts its partner on R
    EXPECT_EQ(m.channel(r).cps.size(), 5u);
    EXPECT_EQ(m.requirement(id).tuples[0].size(), 5u);
    EXPECT_EQ(m.requirement(id).tuples[0].expanded_at(), stamp);
    m.remove_cp(key);  // and the partner with it
    EXPECT_EQ(m.channel(r).cps.size(), 4u);
    EXPECT_EQ(m.requirement(id).tuples[0].size(), 4u);
    EXPECT_EQ(m.requirement(id).tuples[0].expanded_at(), stamp);
    // A time that moves in either channel: the next key expands the table afresh.
    m.assign(m.cp(m.channel(r).cps[1]).time_var, 11);
    m.insert_cp(l, 25, 0.35);
    EXPECT_NE(m.requirement(id).tuples[0].expanded_at(), stamp);
    // Pairs at other times (the index rule over equal counts): never followed.
    Model u;
    const ChannelId a = u.add_channel("A", 0, 1, 0), b = u.add_channel("B", 0, 1, 0);
    u.set_cps(a, std::vector<double>{0, 10}, std::vector<double>{0.1, 0.2});
    u.set_cps(b, std::vector<double>{0, 12}, std::vector<double>{0.1, 0.2});
    const RequirementId v = coupled(u, "pair", a, b, pair_patterns(false));
    EXPECT_EQ(u.requirement(v).tuples[0].size(), 2u);
    EXPECT_EQ(u.requirement(v).tuples[0].expanded_at(), 0u);
}

TEST(PairFollowing, AlignmentThatAddsKeysDuringARemovalLeavesNeighboursAsTheyAre) {
    // Left and right keyed at different frames, alignment off: nothing is paired (fewer keys
    // on the right, so pairs by time). With it on, removing one key expands the pair template
    // afresh, which aligns both sides: 40 keys inserted while the removal is under way, next
    // to the removed one too (the CP array grows meanwhile). The neighbour template of the
    // left channel then holds exactly its neighbours.
    Model m;
    const ChannelId l = m.add_channel("L", 0, 1, 0), r = m.add_channel("R", 0, 1, 0);
    std::vector<double> even, odd;
    for (int f = 0; f <= 40; f += 2) even.push_back(f);
    for (int f = 1; f <= 39; f += 2) odd.push_back(f);
    m.set_cps(l, even, std::vector<double>(even.size(), 0.5));
    m.set_cps(r, odd, std::vector<double>(odd.size(), 0.5));
    m.set_auto_align(false);
    coupled(m, "pair", l, r, pair_patterns(true), true);
    each_channel(m, "step", TupleKind::Consecutive, {l}, ConstraintKind::Difference, {V(1), V(0)}, {-0.9, 0.9});
    m.set_auto_align(true);
    m.remove_cp(m.channel(l).cps[10]);  // the key at frame 20
    ASSERT_EQ(m.channel(l).cps.size(), m.channel(r).cps.size());
    for (size_t i = 0; i < m.channel(l).cps.size(); ++i)
        EXPECT_EQ(m.cp_time(m.channel(l).cps[i]), m.cp_time(m.channel(r).cps[i]));
    EXPECT_EQ(m.channel(l).cps.size(), 40u);  // 0..40 but 20
    EXPECT_TRUE(neighbours_are_tuples(m, l));
}
