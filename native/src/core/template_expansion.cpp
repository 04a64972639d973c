// A posed requirement's templates made into constraints, and kept so as keys come and go
// (paper 2.3): each CP of a channel, each pair of neighbours, or the CPs of two channels paired
// (symmetry, Example 2), within the template's time range. A key inserted or removed changes
// only the tuples next to it wherever that is exactly what expanding afresh gives; elsewhere
// the template is expanded again on its channel, which reuses the tuples it keeps.
#include <algorithm>
#include <span>
#include <vector>

#include "core/model.hpp"

namespace mien {

void Model::drop_broken_fixed_tuples() {
    // A fixed tuple (local constraints, an expression's action) is one requirement on those
    // CPs: once a constraint of it died with a CP, the rest goes too, and its dead ids (which
    // new constraints reuse) must not stay listed as its own.
    for (const RequirementId live : live_requirements_) {
        const Requirement& r = requirements_[static_cast<size_t>(live)];
        if (r.tmpl.tuples != TupleKind::Fixed || r.tuples.empty()) continue;
        erase_tuples_unless(live, 0, [&](size_t i) { return tuple_alive(r.tuples[0], i); });
    }
}

void Model::drop_dead_template_tuples(ChannelId c) {
    // The templates' tuples on a channel's dropped CPs: their constraints died, and their ids
    // are about to be reused by new constraints, which a later expansion would then remove.
    for (const RequirementId live : live_requirements_) {
        const auto i = static_cast<size_t>(live);
        const Template& t = requirements_[i].tmpl;
        if (!requirements_.holds(i) || t.tuples == TupleKind::Fixed || !template_covers(t, c)) continue;
        const size_t slot = t.tuples == TupleKind::Paired ? 0 : static_cast<size_t>(c) + 1;
        if (requirements_[i].tuples.size() <= slot) continue;
        const TupleTable& table = requirements_[i].tuples[slot];
        erase_tuples_unless(live, slot, [&](size_t j) { return tuple_alive(table, j); });
    }
}

bool Model::template_covers(const Template& t, ChannelId c) const {
    if (t.tuples == TupleKind::Fixed) {
        for (CpId id : t.cps)
            if (valid_cp(id) && cps_[static_cast<size_t>(id)].channel == c) return true;
        return false;
    }
    if (t.channels.empty()) return t.tuples != TupleKind::Paired;
    return std::find(t.channels.begin(), t.channels.end(), c) != t.channels.end();
}

void Model::expand(RequirementId id) {
    const Template& t = requirements_[static_cast<size_t>(id)].tmpl;
    if (t.tuples == TupleKind::Fixed || t.tuples == TupleKind::Paired) {
        expand_channel(id, -1);
        return;
    }
    if (t.channels.empty()) {
        for (ChannelId c = 0; c < channel_count(); ++c) expand_channel(id, c);
    } else {
        for (ChannelId c : t.channels) expand_channel(id, c);
    }
}

void Model::reexpand_templates_for(ChannelId c) {
    for (const RequirementId live : live_requirements_) {
        const auto i = static_cast<size_t>(live);
        if (!requirements_.holds(i) || !requirements_[i].posed) continue;
        const Template& t = requirements_[i].tmpl;
        if (t.tuples == TupleKind::Fixed) continue;  // fixed tuples do not follow insertions
        if (!template_covers(t, c)) continue;
        expand_channel(static_cast<RequirementId>(i), t.tuples == TupleKind::Paired ? -1 : c);
    }
}

double Model::value_at(ChannelId c, double time) const {
    const auto& list = channels_[c].cps;
    if (list.empty()) return channels_[c].neutral;
    auto it = std::lower_bound(list.begin(), list.end(), time, [&](CpId x, double tt) { return cp_time(x) < tt; });
    if (it == list.begin()) return cp_value(*it);
    if (it == list.end()) return cp_value(list.back());
    double t1 = cp_time(*it), t0 = cp_time(*(it - 1));
    double v1 = cp_value(*it), v0 = cp_value(*(it - 1));
    return t1 == t0 ? v0 : v0 + (v1 - v0) * (time - t0) / (t1 - t0);
}

bool Model::pair_table_whole(const Requirement& r) const {
    if (!pair_table_fresh(r)) return false;
    const size_t keys = keys_in_range(r.tmpl.channels[0], r.tmpl);
    return keys == keys_in_range(r.tmpl.channels[1], r.tmpl) && r.tuples[0].size() == keys;
}

size_t Model::keys_in_range(ChannelId c, const Template& t) const {
    const auto [first, last] = cps_in_time_range(c, t.time_range.lo, t.time_range.hi);
    return static_cast<size_t>(last - first);
}

bool Model::pair_table_fresh(const Requirement& r) const {
    if (!pairs_followed_ || r.tuples.empty()) return false;
    const uint64_t at = r.tuples[0].expanded_at();
    return at != 0 && at > time_changed_at_[static_cast<size_t>(r.tmpl.channels[0])] &&
           at > time_changed_at_[static_cast<size_t>(r.tmpl.channels[1])];
}

void Model::note_pair_expansion(RequirementId id) {
    TupleTable& table = requirements_[static_cast<size_t>(id)].tuples[0];
    bool same_times = true;
    for (const auto [pair, list] : table)
        same_times = same_times && vars_[cp(pair.first).time_var].value == vars_[cp(pair.second).time_var].value;
    const uint64_t stamp = same_times ? ++stamp_clock_ : 0;
    if (logs_requirement(id))
        on_undo([id, old = table.expanded_at()](Model& m) { m.requirements_[static_cast<size_t>(id)].tuples[0].set_expanded_at(old); });
    table.set_expanded_at(stamp);
}

bool Model::reexpand_pair_next_to(RequirementId id, ChannelId c, CpId key, bool inserted) {
    // A fresh table whose pairs share their times is the pairing by time of the keys in the
    // range, and where both channels have as many keys there, every key is in a pair (so the
    // pairing by index, expand_channel's rule then, is the same). A key that comes or goes
    // changes only its own pair, as long as that stays so.
    const Requirement& r = requirements_[static_cast<size_t>(id)];
    if (!pair_table_fresh(r)) return false;
    const Template& t = r.tmpl;
    // Where the template aligns, a fresh expansion gives every key in the range a partner.
    const bool aligning = t.align && auto_align_ && !expanding_;
    if (!t.time_range.contains(cp_time(key))) return !aligning || pair_table_whole(r);  // the keys it pairs are the same
    const TupleTable& table = r.tuples[0];
    const ChannelId other = c == t.channels[0] ? t.channels[1] : t.channels[0];
    const int64_t time = vars_[cp(key).time_var].value;
    CpId partner = cp_at_time(other, time);
    if (partner >= 0 && !t.time_range.contains(cp_time(partner))) partner = -1;
    const size_t here = keys_in_range(c, t), there = keys_in_range(other, t);
    const TupleKey pair = c == t.channels[0] ? TupleKey{key, partner} : TupleKey{partner, key};
    if (inserted && partner < 0 && aligning) {
        // Alignment gives the key a partner, whose own insertion pairs the two; only when no
        // other key lacks one (align_pair then does just this).
        if (table.size() != here - 1 || here - 1 != there) return false;
        const double at = time_grid_.value(time);
        while_expanding([&] { insert_cp(other, at, value_at(other, at)); });
        return true;
    }
    // The key's pair, unless an expansion inside this change (alignment's) has seen to it.
    const bool listed = partner >= 0 && table.contains(pair);
    const bool change = inserted ? partner >= 0 && !listed : listed;
    const size_t pairs = inserted ? table.size() + change : table.size() - change;
    // Pairing by index (as many keys on both sides) gives these pairs only when every key is in
    // one, and alignment would give every key a partner.
    const bool whole = here == there && pairs == here;
    if ((here == there || aligning) && !whole) return false;
    if (!change) return true;
    if (inserted) add_tuple(id, 0, pair);
    else remove_tuple(id, 0, pair);
    return true;
}

std::vector<CpId> Model::aligned_partners(CpId id) const {
    std::vector<CpId> partners;
    for (const RequirementId live : live_requirements_) {
        const auto i = static_cast<size_t>(live);
        if (!requirements_.holds(i)) continue;
        const Requirement& r = requirements_[i];
        if (!r.posed || r.tmpl.tuples != TupleKind::Paired || !r.tmpl.align || r.tuples.empty()) continue;
        if (pair_table_fresh(r)) {  // its pairs share their times: the partner is at the key's time
            const ChannelId c = cps_[static_cast<size_t>(id)].channel;
            if (!template_covers(r.tmpl, c)) continue;
            const bool first = c == r.tmpl.channels[0];
            const CpId q = cp_at_time(r.tmpl.channels[first ? 1 : 0], vars_[cp(id).time_var].value);
            if (q >= 0 && r.tuples[0].contains(first ? TupleKey{id, q} : TupleKey{q, id})) partners.push_back(q);
            continue;
        }
        for (const auto [pair, list] : r.tuples[0]) {
            if (pair.first == id) partners.push_back(pair.second);
            if (pair.second == id) partners.push_back(pair.first);
        }
    }
    return partners;
}

void Model::realign_after_removal(const std::vector<ChannelId>& touched) {
    // The other templates followed each removal; a pair table that is not both fresh and whole
    // may want keys aligned now, which only a fresh expansion does.
    for (ChannelId c : touched) {
        if (!pairs_followed_) {
            reexpand_templates_for(c);
            continue;
        }
        for (const RequirementId live : live_requirements_) {
            const auto i = static_cast<size_t>(live);
            if (!requirements_.holds(i)) continue;
            const Requirement& r = requirements_[i];
            if (r.posed && r.tmpl.tuples == TupleKind::Paired && template_covers(r.tmpl, c) && !pair_table_whole(r))
                expand_channel(live, -1);
        }
    }
}

void Model::align_pair(const Template& t) {
    // Example 2: both channels get a CP at each other's CP times, with the value the channel's
    // curve has there (linear between neighbours), so pairs by index line up in time.
    const ChannelId a = t.channels[0], b = t.channels[1];
    auto times_in = [&](ChannelId c) {
        std::vector<int64_t> out;
        auto [f, l] = cps_in_time_range(c, t.time_range.lo, t.time_range.hi);
        for (int32_t i = f; i < l; ++i) out.push_back(vars_[cp(channels_[c].cps[static_cast<size_t>(i)]).time_var].value);
        return out;
    };
    std::vector<int64_t> ta = times_in(a), tb = times_in(b);
    std::vector<int64_t> only_a, only_b;
    std::set_difference(ta.begin(), ta.end(), tb.begin(), tb.end(), std::back_inserter(only_a));
    std::set_difference(tb.begin(), tb.end(), ta.begin(), ta.end(), std::back_inserter(only_b));
    while_expanding([&] {
        for (int64_t time : only_a) insert_cp(b, time_grid_.value(time), value_at(b, time_grid_.value(time)));
        for (int64_t time : only_b) insert_cp(a, time_grid_.value(time), value_at(a, time_grid_.value(time)));
    });
}

void Model::expand_channel(RequirementId id, ChannelId c) {
    Requirement& r = requirements_[static_cast<size_t>(id)];
    const Template& t = r.tmpl;
    std::vector<TupleKey> tuples;
    // The CPs in the template's time range, found by bisection: a requirement over a few
    // seconds of a long take costs what it covers.
    auto in_range = [&] {
        const auto [first, last] = cps_in_time_range(c, t.time_range.lo, t.time_range.hi);
        return std::span<const CpId>(channels_[c].cps).subspan(static_cast<size_t>(first), static_cast<size_t>(last - first));
    };
    switch (t.tuples) {
        case TupleKind::EachCp: {
            const auto cps = in_range();
            tuples.reserve(cps.size());  // room for all: no growth by copying
            for (CpId p : cps) tuples.push_back({p, -1});
            break;
        }
        case TupleKind::Consecutive: {
            const auto cps = in_range();
            tuples.reserve(cps.size());
            for (size_t j = 0; j + 1 < cps.size(); ++j) tuples.push_back({cps[j], cps[j + 1]});
            break;
        }
        case TupleKind::Paired: {
            if (t.align && auto_align_ && !expanding_) align_pair(t);
            const ChannelId a = t.channels[0], b = t.channels[1];
            auto [fa, la] = cps_in_time_range(a, t.time_range.lo, t.time_range.hi);
            auto [fb, lb] = cps_in_time_range(b, t.time_range.lo, t.time_range.hi);
            const auto& A = channels_[a].cps;
            const auto& B = channels_[b].cps;
            tuples.reserve(static_cast<size_t>(std::min(la - fa, lb - fb)));
            if (la - fa == lb - fb) {
                for (int32_t j = 0; j < la - fa; ++j)
                    tuples.push_back({A[static_cast<size_t>(fa + j)], B[static_cast<size_t>(fb + j)]});
            } else {
                // Unequal counts (alignment off): pair the CPs that share a time.
                int32_t i = fa, j = fb;
                while (i < la && j < lb) {
                    int64_t ti = vars_[cp(A[static_cast<size_t>(i)]).time_var].value;
                    int64_t tj = vars_[cp(B[static_cast<size_t>(j)]).time_var].value;
                    if (ti == tj) tuples.push_back({A[static_cast<size_t>(i++)], B[static_cast<size_t>(j++)]});
                    else if (ti < tj) ++i;
                    else ++j;
                }
            }
            break;
        }
        case TupleKind::Fixed: {
            bool all = true;
            for (CpId p : t.cps) all = all && valid_cp(p);
            if (all) tuples.push_back({t.cps[0], t.cps.size() > 1 ? t.cps[1] : -1});
            break;
        }
    }
    sync_tuples(id, std::move(tuples), t.tuples == TupleKind::EachCp || t.tuples == TupleKind::Consecutive, c);
    if (t.tuples == TupleKind::Paired) note_pair_expansion(id);
}

void Model::sync_tuples(RequirementId id, std::vector<TupleKey> tuples, bool restrict_to_channel, ChannelId channel) {
    const size_t slot = restrict_to_channel ? static_cast<size_t>(channel) + 1 : 0;
    const TupleTable& table = tuple_table(id, slot);
    // Remove tuples no longer generated, and any whose constraints died with a CP.
    if (!table.empty()) {
        std::vector<TupleKey> wanted = tuples;
        std::sort(wanted.begin(), wanted.end());
        erase_tuples_unless(id, slot, [&](size_t i) {
            return tuple_alive(table, i) && std::binary_search(wanted.begin(), wanted.end(), table.key(i));
        });
    }
    if (table.empty()) {
        // One inverse for the whole refill: when it runs, the table holds exactly what this adds.
        if (logs_requirement(id))
            on_undo([id, slot](Model& m) { m.requirements_[static_cast<size_t>(id)].tuples[slot].clear(); });
        const auto& patterns = requirements_[static_cast<size_t>(id)].tmpl.patterns;
        std::vector<ConstraintId> made;
        made.reserve(tuples.size() * patterns.size());
        const std::vector<ConstraintCore> cores = tuples.empty() ? std::vector<ConstraintCore>{} : pattern_cores(id);
        for (const TupleKey& tuple : tuples)
            for (size_t k = 0; k < patterns.size(); ++k) made.push_back(instantiate(cores[k], patterns[k], tuple, id));
        requirements_[static_cast<size_t>(id)].tuples[slot].assign(std::move(tuples), std::move(made),
                                                                    static_cast<uint32_t>(patterns.size()));
        return;
    }
    for (const TupleKey& tuple : tuples)
        if (!table.contains(tuple)) add_tuple(id, slot, tuple);
}

TupleTable& Model::tuple_table(RequirementId id, size_t slot) {
    Requirement& r = requirements_[static_cast<size_t>(id)];
    if (r.tuples.size() <= slot) {
        if (logs_requirement(id))
            on_undo([id, size = r.tuples.size()](Model& m) { m.requirements_[static_cast<size_t>(id)].tuples.resize(size); });
        r.tuples.resize(slot + 1);
    }
    return r.tuples[slot];
}

bool Model::tuple_alive(const TupleTable& table, size_t index) const {
    for (ConstraintId k : table.constraints(index))
        if (!cores_[k].alive()) return false;
    return true;
}

void Model::add_tuple(RequirementId id, size_t slot, const TupleKey& tuple) {
    tuple_table(id, slot);
    const auto& patterns = requirements_[static_cast<size_t>(id)].tmpl.patterns;
    std::vector<ConstraintId> made;
    made.reserve(patterns.size());
    const std::vector<ConstraintCore> cores = pattern_cores(id);
    for (size_t k = 0; k < patterns.size(); ++k) made.push_back(instantiate(cores[k], patterns[k], tuple, id));
    TupleTable& table = requirements_[static_cast<size_t>(id)].tuples[slot];
    if (logs_requirement(id))
        on_undo([id, slot, tuple](Model& m) {
            TupleTable& t = m.requirements_[static_cast<size_t>(id)].tuples[slot];
            t.erase(t.find(tuple));
        });
    table.insert(tuple, made);
}

void Model::remove_tuple(RequirementId id, size_t slot, const TupleKey& tuple) {
    Requirement& r = requirements_[static_cast<size_t>(id)];
    if (r.tuples.size() <= slot) return;
    const size_t i = r.tuples[slot].find(tuple);
    if (i == TupleTable::npos) return;
    for (ConstraintId k : r.tuples[slot].constraints(i)) remove_constraint(k);
    erase_tuple(id, slot, i);
}

void Model::erase_tuple(RequirementId id, size_t slot, size_t index) {
    TupleTable& table = requirements_[static_cast<size_t>(id)].tuples[slot];
    if (logs_requirement(id)) {
        const auto ids = table.constraints(index);
        on_undo([id, slot, key = table.key(index), list = std::vector<ConstraintId>(ids.begin(), ids.end())](Model& m) {
            m.requirements_[static_cast<size_t>(id)].tuples[slot].insert(key, list);
        });
    }
    table.erase(index);
}

template <class Keep>
void Model::erase_tuples_unless(RequirementId id, size_t slot, Keep&& keep) {
    TupleTable& table = requirements_[static_cast<size_t>(id)].tuples[slot];
    std::vector<bool> kept(table.size());
    bool any = false;
    for (size_t i = 0; i < table.size(); ++i) {
        kept[i] = keep(i);
        if (kept[i]) continue;
        any = true;
        for (ConstraintId k : table.constraints(i)) remove_constraint(k);
    }
    if (!any) return;
    // The table before, whole: this pass costs as much as the copy.
    if (logs_requirement(id))
        on_undo([id, slot, old = std::make_shared<TupleTable>(table)](Model& m) {
            m.requirements_[static_cast<size_t>(id)].tuples[slot] = std::move(*old);
        });
    table.erase_unless([&](size_t i) { return kept[i]; });
}

bool Model::expands_locally(const Template& t) const {
    return (t.tuples == TupleKind::EachCp || t.tuples == TupleKind::Consecutive) && t.time_range.lo == -kInf &&
           t.time_range.hi == kInf;
}

void Model::reexpand_next_to(ChannelId c, CpId inserted, CpId removed, int32_t index) {
    // The neighbours of the key that came or went, in the channel as it is now.
    const auto& list = channels_[c].cps;
    const int32_t after_index = inserted >= 0 ? index + 1 : index;
    const CpId before = index > 0 ? list[static_cast<size_t>(index - 1)] : -1;
    const CpId after = after_index < static_cast<int32_t>(list.size()) ? list[static_cast<size_t>(after_index)] : -1;
    const CpId key = inserted >= 0 ? inserted : removed;
    reexpand_singles_next_to(c, key, inserted >= 0, before, after);
    // The pair templates last: aligning one may insert keys into this channel, whose own
    // insertions then follow them; the neighbours above would no longer be neighbours.
    for (const RequirementId live : live_requirements_) {
        const auto i = static_cast<size_t>(live);
        if (!requirements_.holds(i) || !requirements_[i].posed) continue;
        const Template& t = requirements_[i].tmpl;
        if (t.tuples == TupleKind::Paired && template_covers(t, c) &&
            !reexpand_pair_next_to(static_cast<RequirementId>(i), c, key, inserted >= 0))
            expand_channel(static_cast<RequirementId>(i), -1);
    }
}

void Model::reexpand_singles_next_to(ChannelId c, CpId key, bool inserted, CpId before, CpId after) {
    for (const RequirementId live : live_requirements_) {
        const auto i = static_cast<size_t>(live);
        if (!requirements_.holds(i) || !requirements_[i].posed) continue;
        const Template& t = requirements_[i].tmpl;
        if (t.tuples == TupleKind::Fixed || t.tuples == TupleKind::Paired || !template_covers(t, c)) continue;
        const auto id = static_cast<RequirementId>(i);
        if (!expands_locally(t)) {
            expand_channel(id, c);
            continue;
        }
        const size_t slot = static_cast<size_t>(c) + 1;
        if (t.tuples == TupleKind::EachCp) {
            if (inserted) add_tuple(id, slot, {key, -1});
            else remove_tuple(id, slot, {key, -1});
            continue;
        }
        // Consecutive: P-Q becomes P-R and R-Q, or back.
        if (inserted) {
            if (before >= 0 && after >= 0) remove_tuple(id, slot, {before, after});
            if (before >= 0) add_tuple(id, slot, {before, key});
            if (after >= 0) add_tuple(id, slot, {key, after});
        } else {
            if (before >= 0) remove_tuple(id, slot, {before, key});
            if (after >= 0) remove_tuple(id, slot, {key, after});
            if (before >= 0 && after >= 0) add_tuple(id, slot, {before, after});
        }
    }
}

}  // namespace mien
