// A failed call changes nothing: random sequences of every mutating call of the C ABI, with
// failures of every kind (bad arguments, conflicts, and a failure forced at the n-th constraint
// a call adds, as running out of memory there would), comparing the model's whole state after
// each failed call with its state before. The model takes a failed change back through its
// undo log, so this is what keeps that log honest.
#include <gtest/gtest.h>

#include <algorithm>
#include <fmt/format.h>
#include <limits>
#include <map>
#include <random>
#include <set>
#include <string>
#include <vector>

#include "capi/handle.hpp"
#include "core/domain_store.hpp"
#include "core/propagator.hpp"
#include "mien/mien.h"
#include "support/face_take.hpp"

namespace {

using namespace mien;

// A failed commit keeps its edit (mien.h): the caller cancels it.
mien_status commit_or_cancel(mien_edit* edit) {
    const mien_status status = mien_edit_commit(edit);
    if (status != MIEN_OK) mien_edit_cancel(edit);
    return status;
}

const auto& kChannels = test_data::kFaceChannels;
const char* const kFace = test_data::kFaceRequirements;

std::string extra_set(int n, double speed) {
    return fmt::format(R"(set = "extra{0}"
source = "storyboard"

[[requirement]]
name = "slow{0}"
scope = "channel"
channel = "{1}"
constraint = "(v1 - v0) / (t1 - t0) in [-{2}/s, {2}/s]"
)",
                       n, kChannels[n % 5], speed);
}

// Everything the model holds, in a stable order, ids included: a rollback
// must give back the same ids, not only an equivalent model.
std::string dump(mien_model* h) {
    const Model& m = h->model;
    std::string o;
    for (ChannelId c = 0; c < m.channel_count(); ++c) {
        const Channel& ch = m.channel(c);
        o += fmt::format("channel {} {} [{}, {}] {}:", c, ch.name, ch.value_min, ch.value_max, ch.neutral);
        for (CpId id : ch.cps)
            o += fmt::format(" {}({},{}|{},{})", id, m.cp(id).time_var, m.cp(id).value_var, m.cp_time(id), m.cp_value(id));
        o += "\n";
    }
    o += fmt::format("cp slots {}\n", m.cp_id_limit());
    for (VarId v = 0; v < m.var_count(); ++v) {
        const Variable& x = m.var(v);
        o += fmt::format("var {} {} cp{} {} {} [{}, {}] {}:", v, x.kind == VarKind::Time ? "t" : "v", x.cp, x.value,
                         x.exact, m.base_lo(v), m.base_hi(v), x.alive);
        for (ConstraintId k : m.constraints_of(v)) o += fmt::format(" {}", k);
        o += "\n";
    }
    for (ConstraintId k = 0; k < m.constraint_count(); ++k) {
        const Constraint& c = m.constraint(k);
        const ConstraintCore& core = m.core(k);
        if (!c.alive) {
            o += fmt::format("constraint {} dead {}\n", k, core.flags);
            continue;
        }
        o += fmt::format("constraint {} {} ({} {} {} {})/{} [{}, {}] r{} core {} {} {} {} {}\n", k, to_string(c.kind),
                         c.vars[0], c.vars[1], c.vars[2], c.vars[3], c.arity, c.allowed.lo, c.allowed.hi, c.requirement,
                         core.flags, core.time_slots, core.lo, core.hi, c.expr != nullptr);
    }
    o += fmt::format("alive constraints {}\n", m.alive_constraint_count());
    for (size_t r = 0; r < m.requirement_slots(); ++r) {
        const auto id = static_cast<RequirementId>(r);
        if (!m.requirement_alive(id)) {
            o += fmt::format("requirement {} removed\n", r);
            continue;
        }
        const Requirement& req = m.requirement(id);
        o += fmt::format("requirement {} {} posed {}\n", r, m.requirement_label(id), req.posed);
        std::vector<std::string> tuples;
        for (size_t slot = 0; slot < req.tuples.size(); ++slot)
            for (const auto [tuple, ids] : req.tuples[slot])
                tuples.push_back(fmt::format("  {}: {},{} -> {}", slot, tuple.first, tuple.second, fmt::join(ids, ",")));
        std::sort(tuples.begin(), tuples.end());
        for (const auto& t : tuples) o += t + "\n";
        // Which tables the model may follow one key at a time: a rollback gives that back too.
        for (size_t slot = 0; slot < req.tuples.size(); ++slot)
            o += fmt::format("  {} expanded at {}\n", slot, req.tuples[slot].expanded_at());
    }
    o += fmt::format("changed {}\n", fmt::join(m.changed_channels(), ","));
    o += fmt::format("live requirements {}\n", fmt::join(m.live_requirements(), ","));
    for (auto* json : {mien_state_json, mien_requirements_json, mien_actions_json}) {
        const char* out = nullptr;
        EXPECT_EQ(json(h, &out), MIEN_OK) << mien_last_error();
        o += out ? out : "(null)";
        o += "\n";
    }
    return o;
}

// The feasible intervals the model reports (kept up to date incrementally) against a
// propagation from scratch.
void expect_feasible_from_scratch(mien_model* h, const std::string& where) {
    const Model& m = h->model;
    DomainStore store(m, DomainStore::Default::Base);
    Propagator propagator(m);
    const bool consistent = propagator.run_all(store) == kNoConstraint;
    for (ChannelId c = 0; c < m.channel_count(); ++c) {
        const size_t n = m.channel(c).cps.size();
        std::vector<double> tlo(n), thi(n), vlo(n), vhi(n);
        const mien_status s =
            mien_channel_get_feasible(h, c, tlo.data(), thi.data(), vlo.data(), vhi.data(), static_cast<int32_t>(n));
        ASSERT_EQ(s == MIEN_OK, consistent) << where << ": " << mien_last_error();
        if (!consistent) return;
        for (size_t i = 0; i < n; ++i) {
            const ControlPoint& p = m.cp(m.channel(c).cps[i]);
            const Interval t = store.interval(p.time_var), v = store.interval(p.value_var);
            ASSERT_EQ(tlo[i], t.lo) << where << " channel " << c << " key " << i;
            ASSERT_EQ(thi[i], t.hi) << where << " channel " << c << " key " << i;
            ASSERT_EQ(vlo[i], v.lo) << where << " channel " << c << " key " << i;
            ASSERT_EQ(vhi[i], v.hi) << where << " channel " << c << " key " << i;
        }
    }
}

struct Session {
    Session() {
        mien_model_options options;
        mien_model_options_default(&options);
        options.time_min = -100;
        options.time_max = 400;
        EXPECT_EQ(mien_model_create(&options, &h), MIEN_OK);
        for (int c = 0; c < 5; ++c) {
            mien_channel_id id = -1;
            EXPECT_EQ(mien_channel_add(h, kChannels[c], 0, 1, 0, &id), MIEN_OK) << mien_last_error();
            std::vector<double> t, v;
            for (int i = 0; i <= 8; ++i) {
                t.push_back(i * 10.0);
                v.push_back(0.1 + 0.05 * ((i + c) % 3));
            }
            EXPECT_EQ(mien_channel_set_cps(h, id, t.data(), v.data(), 9, nullptr), MIEN_OK) << mien_last_error();
        }
        EXPECT_EQ(mien_expressions_load(h, MIEN_SOURCE_DIR "/expressions"), MIEN_OK) << mien_last_error();
        EXPECT_EQ(mien_requirements_load_string(h, kFace, "face.toml"), MIEN_OK) << mien_last_error();
    }
    ~Session() { mien_model_destroy(h); }
    mien_model* h = nullptr;
};

std::vector<mien_cp_id> all_cps(const Model& m) {
    std::vector<mien_cp_id> out;
    for (ChannelId c = 0; c < m.channel_count(); ++c)
        for (CpId id : m.channel(c).cps) out.push_back(id);
    return out;
}

struct Counts {
    std::map<std::string, int> ok, failed;
};

// One random call; returns its status. `what` names it for the failure message.
mien_status random_call(mien_model* h, std::mt19937_64& rng, std::string& what, int& extra_sets) {
    const Model& m = h->model;
    auto pick = [&](int n) { return static_cast<int>(rng() % static_cast<uint64_t>(n)); };
    auto unit = [&] { return std::uniform_real_distribution<double>(0, 1)(rng); };
    const std::vector<mien_cp_id> cps = all_cps(m);
    auto some_cp = [&]() -> mien_cp_id { return cps.empty() || pick(12) == 0 ? 100000 + pick(5) : cps[pick(static_cast<int>(cps.size()))]; };
    mien_blocking_policy policy{MIEN_BLOCK_LOCAL, 24.0};
    switch (pick(4)) {
        case 0: policy.flags = 0; break;
        case 1: policy.flags = MIEN_BLOCK_KEEP_VALUES; break;
        case 2: policy.flags = pick(5) == 0 ? 0x100u : MIEN_BLOCK_LEFT_TO_RIGHT; break;
        default: break;
    }
    switch (pick(16)) {
        case 0: case 1: {
            const int c = pick(5);
            const double t = pick(8) == 0 ? 10.0 * pick(9) : pick(120) - 10.0;  // sometimes on a key
            what = fmt::format("insert {}@{} flags {:x}", kChannels[c], t, policy.flags);
            mien_cp_id out = -1;
            return mien_cp_insert(h, c, t, unit(), &policy, &out);
        }
        case 2: case 3: {
            const mien_cp_id cp = some_cp();
            what = fmt::format("remove {} flags {:x}", cp, policy.flags);
            return mien_cp_remove(h, cp, &policy);
        }
        case 4: {
            const mien_cp_id cp = some_cp();
            const double nan = std::numeric_limits<double>::quiet_NaN();
            const double value = unit() * 1.2;
            what = fmt::format("change {} to {}", cp, value);
            return mien_change(h, &cp, &nan, &value, 1, &policy);
        }
        case 5: {
            mien_cp_id two[2] = {some_cp(), some_cp()};
            const double lo = unit() * 0.9;
            const int kind = pick(2) ? MIEN_LOCAL_VALUE_RANGE : MIEN_LOCAL_VALUE_DIFF;
            what = fmt::format("local {} on {},{} from {}", kind, two[0], two[1], lo);
            mien_requirement_id out = -1;
            return mien_local_add(h, "local", kind, two, kind == MIEN_LOCAL_VALUE_RANGE ? 1 : 2, lo, lo + 0.05,
                                  &policy, &out);
        }
        case 6: {
            if (pick(4) == 0) {
                what = "load a broken text";
                return mien_requirements_load_string(h, "set = \"bad\"\n[[requirement]]\nname = \"x\"\nconstraint = \"v <= \"\n",
                                                     "bad.toml");
            }
            const int n = extra_sets++;
            const double speed = pick(3) == 0 ? 0.3 : 3.0 + pick(6);  // a slow one cannot hold
            what = fmt::format("load extra{} speed {}", n, speed);
            const std::string origin = fmt::format("extra{}.toml", n);
            return mien_requirements_load_string(h, extra_set(n, speed).c_str(), origin.c_str());
        }
        case 7: {
            const std::string set = pick(3) == 0 ? "face" : fmt::format("extra{}", pick(std::max(1, extra_sets) + 1));
            const int posed = pick(2);
            what = fmt::format("pose {} {}", set, posed);
            return mien_set_posed(h, set.c_str(), posed);
        }
        case 8: {
            const auto id = static_cast<mien_requirement_id>(pick(static_cast<int>(m.requirement_slots()) + 2));
            if (pick(2)) {
                what = fmt::format("remove requirement {}", id);
                return mien_requirement_remove(h, id);
            }
            what = fmt::format("pose requirement {}", id);
            return mien_requirement_posed(h, id, pick(2));
        }
        case 9: {
            const int c = pick(5);
            std::vector<double> t, v;
            const int n = pick(12);
            for (int i = 0; i < n; ++i) {
                t.push_back(i * (5.0 + pick(3)));
                v.push_back(0.2 + 0.02 * pick(5));
            }
            if (n > 2 && pick(4) == 0) std::swap(t[0], t[1]);  // not increasing
            if (pick(2)) {
                what = fmt::format("set {} keys on {}", n, kChannels[c]);
                return mien_channel_set_cps(h, c, t.data(), v.data(), n, nullptr);
            }
            // The same keys on c and on up to two more channels in one call; a channel given
            // twice or one channel's keys out of order fail it whole.
            std::vector<mien_channel_id> channels{c};
            for (int more = pick(3); more > 0; --more) channels.push_back(pick(5));
            std::vector<float> keys;
            for (int i = 0; i < n; ++i) {
                keys.push_back(static_cast<float>(t[static_cast<size_t>(i)]));
                keys.push_back(static_cast<float>(v[static_cast<size_t>(i)]));
            }
            std::vector<const float*> pointers(channels.size(), keys.data());
            std::vector<int32_t> counts(channels.size(), n);
            std::vector<mien_cp_id> first(channels.size());
            what = fmt::format("set {} keys on {} channels from {}", n, channels.size(), kChannels[c]);
            return mien_channels_set_keys(h, static_cast<int32_t>(channels.size()), channels.data(), pointers.data(),
                                          counts.data(), first.data());
        }
        case 10: {
            const double start = pick(100) - 5.0;
            what = fmt::format("blink at {}", start);
            int64_t action = 0;
            return mien_expression_insert(h, pick(5) == 0 ? "no-such-expression" : "blink", start,
                                          pick(2) ? MIEN_CHOICE_DEFAULT : MIEN_CHOICE_RANDOM, rng(), 1.0, &policy, &action);
        }
        case 11: {
            const int64_t action = 1 + pick(6);
            what = fmt::format("remove action {}", action);
            return mien_action_remove(h, action);
        }
        case 12: {
            // A drag: grab one or two keys, move them, commit.
            std::vector<mien_cp_id> grabbed{some_cp()};
            if (pick(3) == 0) grabbed.push_back(some_cp());
            what = fmt::format("drag {} keys from {} flags {:x}", grabbed.size(), grabbed[0], policy.flags);
            mien_edit* edit = nullptr;
            const auto n = static_cast<int32_t>(grabbed.size());
            mien_status st = mien_drag_begin(h, grabbed.data(), n, &policy, &edit);
            if (st != MIEN_OK) return st;
            std::vector<double> times(grabbed.size(), std::numeric_limits<double>::quiet_NaN()), values;
            for (size_t i = 0; i < grabbed.size(); ++i) values.push_back(unit() * 1.1);
            st = mien_drag_update(edit, times.data(), values.data(), n, pick(2) ? MIEN_DRAG_STOP_AT_BOUNDARY : 0, nullptr);
            if (st != MIEN_OK) {
                mien_edit_cancel(edit);
                return st;
            }
            return commit_or_cancel(edit);
        }
        case 13: {
            // A whole-take solution, some of it kept; sometimes with flags a solution refuses.
            const uint32_t keep = pick(4) == 0 ? MIEN_BLOCK_LOCAL : pick(2) ? MIEN_BLOCK_KEEP_TIMING : 0;
            const mien_cp_id kept = some_cp();
            what = fmt::format("solve keeping {:x} and {}", keep, kept);
            mien_edit* edit = nullptr;
            const mien_status st = mien_solve_keeping(h, pick(3), rng(), keep, 0.0, &kept, 1, &edit);
            if (st != MIEN_OK) return st;
            return commit_or_cancel(edit);
        }
        case 14: {
            const char* source = pick(4) == 0 ? "no-such-source" : pick(2) ? "physical" : "storyboard";
            const int posed = pick(2);
            what = fmt::format("source {} {}", source, posed);
            return mien_source_posed(h, source, posed);
        }
        default: {
            if (pick(2)) {
                what = "restore a broken state";
                return mien_state_restore(h, "{\"mien_state\": 1, \"texts\": [{\"origin\": 3}]}");
            }
            what = "add a channel that exists";
            mien_channel_id out = -1;
            return mien_channel_add(h, "jawOpen", 0, 1, 0, &out);
        }
    }
}

TEST(Rollback, AFailedCallLeavesTheWholeModelAsItWas) {
    Counts counts;
    int failed_with_injection = 0;
    for (uint64_t seed = 1; seed <= 5; ++seed) {
        Session s;
        std::mt19937_64 rng(seed);
        int extra_sets = 0;
        for (int step = 0; step < 120; ++step) {
            const bool ask_feasible = rng() % 3 == 0;
            if (ask_feasible) expect_feasible_from_scratch(s.h, fmt::format("seed {} step {} before", seed, step));
            const std::string before = dump(s.h);
            const bool inject = rng() % 4 == 0;
            if (inject) s.h->model.inject_failure_after(1 + static_cast<int64_t>(rng() % 60));
            std::string what;
            const mien_status status = random_call(s.h, rng, what, extra_sets);
            s.h->model.inject_failure_after(0);
            const std::string where = fmt::format("seed {} step {}: {} -> {} ({})", seed, step, what, static_cast<int>(status),
                                                  status == MIEN_OK ? "" : mien_last_error());
            const std::string kind = what.substr(0, what.find(' '));
            if (status == MIEN_OK) {
                ++counts.ok[kind];
                continue;
            }
            ++counts.failed[kind];
            const bool injected = inject && std::string(mien_last_error()) == "injected failure";
            if (injected) ++failed_with_injection;
            else ASSERT_NE(status, MIEN_ERROR_INTERNAL) << where;
            const std::string after = dump(s.h);
            ASSERT_EQ(after, before) << where;
            if (ask_feasible) expect_feasible_from_scratch(s.h, where);
            if (HasFatalFailure()) return;
        }
    }
    // The sequences must reach the failures they are about, of each kind.
    for (const char* kind : {"insert", "remove", "change", "local", "load", "set", "blink", "drag", "solve"}) {
        EXPECT_GT(counts.ok[kind], 0) << kind;
        EXPECT_GT(counts.failed[kind], 0) << kind;
    }
    EXPECT_GT(failed_with_injection, 12);
    std::string summary;
    for (const auto& [kind, n] : counts.failed) summary += fmt::format(" {} {}/{}", kind, n, n + counts.ok[kind]);
    RecordProperty("failed_of_all", summary);
    std::cout << "failed / all calls:" << summary << "; injected failures " << failed_with_injection << "\n";
}

// Insertions and removals update templates next to the key only; what they leave must be what
// expanding every template again over the whole take gives.
TEST(Rollback, LocalTemplateUpdatesMatchAFullExpansion) {
    Session s;
    std::mt19937_64 rng(7);
    int extra_sets = 0;
    for (int step = 0; step < 400; ++step) {
        std::string what;
        const mien_status st = random_call(s.h, rng, what, extra_sets);
        const Model& mm = s.h->model;
        for (size_t r = 0; r < mm.requirement_slots(); ++r) {
            const auto id = static_cast<RequirementId>(r);
            if (!mm.requirement_alive(id)) continue;
            for (const auto& table : mm.requirement(id).tuples)
                for (const auto [tuple, ids] : table)
                    for (ConstraintId k : ids)
                        ASSERT_TRUE(mm.constraint(k).alive) << step << " " << what << " -> " << st << " " << mm.requirement_label(id) << " " << mien_last_error();
        }
    }
    const Model& m = s.h->model;
    int checked = 0;
    for (size_t r = 0; r < m.requirement_slots(); ++r) {
        const auto id = static_cast<RequirementId>(r);
        if (!m.requirement_alive(id) || !m.requirement(id).posed) continue;
        const Requirement& req = m.requirement(id);
        const Template& t = req.tmpl;
        if (t.tuples != TupleKind::EachCp && t.tuples != TupleKind::Consecutive) continue;
        // With a time range, membership follows a key's time only when the template is expanded
        // (a documented limit), so a repair that moved a key across the border may differ.
        if (t.time_range.lo != -kInf || t.time_range.hi != kInf) continue;
        std::set<std::vector<CpId>> expected, actual;
        for (ChannelId c = 0; c < m.channel_count(); ++c) {
            if (!t.channels.empty() && std::find(t.channels.begin(), t.channels.end(), c) == t.channels.end()) continue;
            const auto& list = m.channel(c).cps;
            auto in = [&](CpId p) { return t.time_range.contains(m.cp_time(p)); };
            for (size_t j = 0; j < list.size(); ++j) {
                if (t.tuples == TupleKind::EachCp && in(list[j])) expected.insert({list[j]});
                if (t.tuples == TupleKind::Consecutive && j + 1 < list.size() && in(list[j]) && in(list[j + 1]))
                    expected.insert({list[j], list[j + 1]});
            }
        }
        for (const auto& table : req.tuples)
            for (const auto [tuple, ids] : table) {
                if (tuple.second >= 0) actual.insert({tuple.first, tuple.second});
                else actual.insert({tuple.first});
                for (ConstraintId k : ids) EXPECT_TRUE(m.constraint(k).alive) << m.requirement_label(id);
            }
        EXPECT_EQ(actual, expected) << m.requirement_label(id);
        ++checked;
    }
    EXPECT_GE(checked, 2);
}

}  // namespace
