#include "core/model.hpp"

#include <algorithm>
#include <array>
#include <climits>
#include <cmath>
#include <fmt/format.h>

#include "core/error.hpp"

namespace mien {

namespace {

bool finite(double x) { return std::isfinite(x); }

constexpr size_t kMaxPatterns = 256;
// A variable names its CP in 32 bits.
constexpr CpId kMaxCps = INT32_MAX;

// A stand-in for the variable a pattern's slot names, the same for the same slot only.
VarId stand_in(Slot slot) { return slot.cp * 2u + (slot.kind == VarKind::Time ? 0u : 1u); }

// Slot i's variable is also an earlier slot's: a constraint is in each variable's list once.
bool earlier_slot_has(const std::array<VarId, 4>& vars, int i) {
    return std::find(vars.begin(), vars.begin() + i, vars[static_cast<size_t>(i)]) != vars.begin() + i;
}

// An expression constraint (a Constraint or a ConstraintPattern) has an expression over its slots.
template <class C>
void require_expression_over_slots(const C& c) {
    if (c.kind == ConstraintKind::General && (!c.expr || c.expr->slot_count() > c.arity))
        fail(MIEN_ERROR_INVALID_ARGUMENT, "an expression constraint needs an expression over its variables");
}

}  // namespace

Model::Model(ModelOptions options) : options_(options) {
    if (!(options_.time_step > 0) || !finite(options_.time_step))
        fail(MIEN_ERROR_INVALID_ARGUMENT, "time_step must be a positive number");
    if (!(options_.value_step > 0) || !finite(options_.value_step))
        fail(MIEN_ERROR_INVALID_ARGUMENT, "value_step must be a positive number");
    if (!(options_.time_min < options_.time_max) || !finite(options_.time_min) || !finite(options_.time_max))
        fail(MIEN_ERROR_INVALID_ARGUMENT, "time_min must be below time_max, both finite");
    if (!(options_.fps > 0) || !finite(options_.fps)) fail(MIEN_ERROR_INVALID_ARGUMENT, "fps must be positive");
    if (options_.search_budget <= 0) options_.search_budget = 200000;
    if (!(options_.min_gap >= 0) || !finite(options_.min_gap))
        fail(MIEN_ERROR_INVALID_ARGUMENT, "min_gap must be a non-negative number");
    time_grid_ = Grid(options_.time_step);
    value_grid_ = Grid(options_.value_step);
    time_base_lo_ = time_grid_.ceil_index(options_.time_min);
    time_base_hi_ = time_grid_.floor_index(options_.time_max);
}

// ---- changes that can be taken back ---------------------------------------------------------

void Model::begin_change() {
    if (!changing()) untouched_free_constraints_ = free_constraint_ids_.size();
    Checkpoint c;
    c.log = undo_.mark();
    c.channels = channels_.size();
    c.cps = cps_.size();
    c.vars = vars_.size();
    c.constraints = cores_.size();
    c.requirements = requirements_.size();
    c.alive_constraints = alive_constraints_;
    c.auto_align = auto_align_;
    c.expanding = expanding_;
    c.changed_channels = changed_channels_;
    c.journal_added = journal_.added.size();
    c.journal_loosened = journal_.loosened.size();
    c.journal_generation = journal_.generation;
    checkpoints_.push_back(std::move(c));
}

void Model::keep_change() {
    const UndoLog::Mark mark = checkpoints_.back().log;
    checkpoints_.pop_back();
    // An outer change may still be taken back, and needs what this one recorded.
    if (checkpoints_.empty()) undo_.drop_to(mark);
}

void Model::roll_back_change() {
    Checkpoint c = std::move(checkpoints_.back());
    checkpoints_.pop_back();
    undo_.undo_to(c.log, *this, [this](const UndoLog::Record& r) { undo_record(r); });
    auto truncate = [](auto& v, size_t n) { v.erase(v.begin() + static_cast<std::ptrdiff_t>(n), v.end()); };
    truncate(channels_, c.channels);
    truncate(ordering_, c.channels);
    truncate(time_changed_at_, c.channels);  // the others keep their stamps: later than before, which is safe
    cps_.truncate(c.cps);
    vars_.truncate(c.vars);
    var_constraints_.truncate(c.vars);
    cores_.truncate(c.constraints);
    patterns_.truncate(c.constraints);
    requirements_.truncate(c.requirements);
    alive_constraints_ = c.alive_constraints;
    auto_align_ = c.auto_align;
    expanding_ = c.expanding;
    changed_channels_ = std::move(c.changed_channels);
    if (journal_.generation == c.journal_generation) {
        truncate(journal_.added, c.journal_added);
        truncate(journal_.loosened, c.journal_loosened);
    } else {
        // Emptied during the change: what was in it before is gone, so Feasibility must start
        // over.
        journal_.clear();
        journal_.overflowed = true;
    }
}

// ---- channels and CPs ------------------------------------------------------------------

ChannelId Model::add_channel(const std::string& name, double vmin, double vmax, double neutral) {
    if (name.empty()) fail(MIEN_ERROR_INVALID_ARGUMENT, "channel name is empty");
    if (!finite(vmin) || !finite(vmax) || !finite(neutral))
        fail(MIEN_ERROR_INVALID_ARGUMENT, fmt::format("channel '{}': domain and neutral value must be finite", name));
    if (!(vmin <= vmax))
        fail(MIEN_ERROR_INVALID_ARGUMENT, fmt::format("channel '{}': value_min {} is above value_max {}", name, vmin, vmax));
    if (find_channel(name))
        fail(MIEN_ERROR_INVALID_ARGUMENT, fmt::format("channel '{}' already exists", name));
    Channel ch;
    ch.name = name;
    ch.value_min = vmin;
    ch.value_max = vmax;
    ch.neutral = std::clamp(neutral, vmin, vmax);
    ch.base_lo = value_grid_.ceil_index(vmin);
    ch.base_hi = value_grid_.floor_index(vmax);
    channels_.push_back(std::move(ch));
    ordering_.emplace_back();
    time_changed_at_.push_back(++stamp_clock_);
    return static_cast<ChannelId>(channels_.size()) - 1;
}

std::optional<ChannelId> Model::find_channel(const std::string& name) const {
    for (size_t i = 0; i < channels_.size(); ++i)
        if (channels_[i].name == name) return static_cast<ChannelId>(i);
    return std::nullopt;
}

VarId Model::new_var(VarKind kind, CpId cp, double exact) {
    fail_if_injected();
    Variable v;
    v.kind = kind;
    v.cp = static_cast<int32_t>(cp);
    v.exact = exact;
    v.value = grid(kind).nearest_index(exact);
    if (!free_var_ids_.empty()) {
        const VarId id = free_var_ids_.back();
        free_var_ids_.pop_back();
        if (changing())
            on_undo([id, old = vars_[id]](Model& m) {
                m.vars_[id] = old;
                m.free_var_ids_.push_back(id);
            });
        vars_[id] = v;
        // Its constraint list is empty (a variable is freed with all its constraints), but the
        // feasible intervals may still hold the domain of its former life.
        journal_.loosened.push_back(id);
        note_journal();
        return id;
    }
    vars_.push_back(v);
    var_constraints_.emplace_back();
    return static_cast<VarId>(vars_.size()) - 1;
}

void Model::free_var(VarId v) {
    vars_[v].alive = false;
    free_var_ids_.push_back(v);
    if (changing())
        on_undo([v](Model& m) {
            m.free_var_ids_.pop_back();
            m.vars_[v].alive = true;
        });
}

void Model::detach_cp(CpId id) {
    ControlPoint& p = cps_[static_cast<size_t>(id)];
    if (logs_cp(id)) on_undo([id, channel = p.channel](Model& m) { m.cps_[static_cast<size_t>(id)].channel = channel; });
    p.channel = -1;
}

void Model::insert_in_channel(ChannelId c, int32_t index, CpId id) {
    auto& list = channels_[c].cps;
    list.insert(list.begin() + index, id);
    if (logs_channel(c))
        on_undo([c, index](Model& m) {
            auto& l = m.channels_[c].cps;
            l.erase(l.begin() + index);
        });
}

void Model::erase_from_channel(ChannelId c, int32_t index) {
    auto& list = channels_[c].cps;
    const CpId id = list[static_cast<size_t>(index)];
    list.erase(list.begin() + index);
    if (logs_channel(c))
        on_undo([c, index, id](Model& m) {
            auto& l = m.channels_[c].cps;
            l.insert(l.begin() + index, id);
        });
}

void Model::replace_channel_list(ChannelId c, std::vector<CpId> list) {
    if (logs_channel(c)) {
        auto old = std::make_shared<std::vector<CpId>>(std::move(channels_[c].cps));
        on_undo([c, old](Model& m) { m.channels_[c].cps = std::move(*old); });
    }
    channels_[c].cps = std::move(list);
}

void Model::insert_ordering(ChannelId c, int32_t position, ConstraintId id) {
    auto& ord = ordering_[c];
    ord.insert(ord.begin() + position, id);
    if (logs_channel(c))
        on_undo([c, position](Model& m) {
            auto& o = m.ordering_[c];
            o.erase(o.begin() + position);
        });
}

void Model::erase_ordering(ChannelId c, int32_t position) {
    auto& ord = ordering_[c];
    const ConstraintId id = ord[static_cast<size_t>(position)];
    ord.erase(ord.begin() + position);
    if (logs_channel(c))
        on_undo([c, position, id](Model& m) {
            auto& o = m.ordering_[c];
            o.insert(o.begin() + position, id);
        });
}

void Model::note_journal() {
    const size_t entries = journal_.added.size() + journal_.loosened.size();
    if (entries <= (vars_.size() + cores_.size()) / 8 + 4096) return;
    journal_.clear();
    journal_.overflowed = true;
}

bool Model::valid_cp(CpId id) const {
    return id >= 0 && static_cast<size_t>(id) < cps_.size() && cps_[static_cast<size_t>(id)].channel >= 0;
}

int32_t Model::index_at_or_after(ChannelId c, int64_t time) const {
    const auto& list = channels_[c].cps;
    const auto it = std::lower_bound(list.begin(), list.end(), time,
                                     [&](CpId a, int64_t t) { return vars_[cp(a).time_var].value < t; });
    return static_cast<int32_t>(it - list.begin());
}

CpId Model::cp_at_time(ChannelId c, int64_t time) const {
    const auto& list = channels_[c].cps;
    const auto i = static_cast<size_t>(index_at_or_after(c, time));
    return i < list.size() && vars_[cp(list[i]).time_var].value == time ? list[i] : -1;
}

int32_t Model::index_in_channel(CpId id) const {
    const ControlPoint& p = cp(id);
    const auto& list = channels_[p.channel].cps;
    auto i = static_cast<size_t>(index_at_or_after(p.channel, vars_[p.time_var].value));
    while (i < list.size() && list[i] != id) ++i;  // equal grid times cannot happen; defensive
    return i == list.size() ? -1 : static_cast<int32_t>(i);
}

std::pair<int32_t, int32_t> Model::cps_in_time_range(ChannelId c, double t0, double t1) const {
    const auto& list = channels_[c].cps;
    auto time = [&](CpId a) { return vars_[cp(a).time_var].exact; };
    auto first = std::lower_bound(list.begin(), list.end(), t0, [&](CpId a, double t) { return time(a) < t; });
    auto last = std::upper_bound(list.begin(), list.end(), t1, [&](double t, CpId a) { return t < time(a); });
    return {static_cast<int32_t>(first - list.begin()), static_cast<int32_t>(last - list.begin())};
}

void Model::fail_if_injected() {
    if (failure_countdown_ > 0 && --failure_countdown_ == 0) fail(MIEN_ERROR_INTERNAL, "injected failure");
}

void Model::assign(VarId v, int64_t index) {
    fail_if_injected();
    if (logs_var(v))
        on_undo(UndoLog::Record{.op = UndoLog::Op::AssignValue, .a = v, .index = vars_[v].value, .exact = vars_[v].exact});
    if (vars_[v].kind == VarKind::Time && vars_[v].value != index) {
        const ChannelId c = cps_[static_cast<size_t>(vars_[v].cp)].channel;
        if (c >= 0) time_changed_at_[static_cast<size_t>(c)] = ++stamp_clock_;
    }
    vars_[v].value = index;
    vars_[v].exact = grid_of(v).value(index);
}

void Model::resort_channel(ChannelId c) {
    auto& list = channels_[c].cps;
    bool sorted = std::is_sorted(list.begin(), list.end(), [&](CpId a, CpId b) {
        return vars_[cp(a).time_var].value < vars_[cp(b).time_var].value;
    });
    if (sorted) return;
    std::vector<CpId> resorted = list;
    std::stable_sort(resorted.begin(), resorted.end(), [&](CpId a, CpId b) {
        return vars_[cp(a).time_var].value < vars_[cp(b).time_var].value;
    });
    replace_channel_list(c, std::move(resorted));
    rebuild_ordering(c);
    reexpand_templates_for(c);
}

std::vector<CpId> Model::set_cps(ChannelId c, std::span<const double> times, std::span<const double> values) {
    if (!valid_channel(c)) fail(MIEN_ERROR_NOT_FOUND, fmt::format("no channel with index {}", c));
    if (times.size() != values.size()) fail(MIEN_ERROR_INVALID_ARGUMENT, "times and values differ in length");
    const Channel& ch = channels_[c];
    for (size_t i = 0; i < times.size(); ++i) {
        if (!finite(times[i]) || !finite(values[i]))
            fail(MIEN_ERROR_INVALID_ARGUMENT,
                 fmt::format("channel '{}': key {} has a time or value that is not a finite number", ch.name, i));
        if (times[i] < options_.time_min || times[i] > options_.time_max)
            fail(MIEN_ERROR_INVALID_ARGUMENT,
                 fmt::format("channel '{}': key {} at frame {} is outside the time domain [{}, {}]", ch.name, i,
                             times[i], options_.time_min, options_.time_max));
        if (i > 0 && time_grid_.nearest_index(times[i]) <= time_grid_.nearest_index(times[i - 1]))
            fail(MIEN_ERROR_INVALID_ARGUMENT,
                 fmt::format("channel '{}': keys {} and {} (frames {} and {}) are not in increasing time on the "
                             "{}-frame grid",
                             ch.name, i - 1, i, times[i - 1], times[i], options_.time_step));
    }
    // Drop the old CPs.
    for (CpId id : channels_[c].cps) {
        const ControlPoint& p = cps_[static_cast<size_t>(id)];
        for (VarId v : {p.time_var, p.value_var}) {
            const ConstraintList cs = var_constraints_[v];
            for (ConstraintId k : cs) remove_constraint(k);
            free_var(v);
        }
        detach_cp(id);
    }
    drop_broken_fixed_tuples();
    drop_dead_template_tuples(c);
    replace_channel_list(c, {});
    std::vector<CpId> ids;
    ids.reserve(times.size());
    for (size_t i = 0; i < times.size(); ++i) {
        CpId id = static_cast<CpId>(cps_.size());
        if (id >= kMaxCps) fail(MIEN_ERROR_INVALID_ARGUMENT, "the model has given out every key id");
        cps_.push_back(ControlPoint{c, 0, 0});
        VarId tv = new_var(VarKind::Time, id, times[i]);
        VarId vv = new_var(VarKind::Value, id, values[i]);
        cps_.back().time_var = tv;
        cps_.back().value_var = vv;
        channels_[c].cps.push_back(id);
        ids.push_back(id);
    }
    rebuild_ordering(c);
    reexpand_templates_for(c);
    mark_changed(c);
    return ids;
}

CpId Model::insert_cp(ChannelId c, double time, double value) {
    if (!valid_channel(c)) fail(MIEN_ERROR_NOT_FOUND, fmt::format("no channel with index {}", c));
    const Channel& ch = channels_[c];
    if (!finite(time) || !finite(value))
        fail(MIEN_ERROR_INVALID_ARGUMENT, fmt::format("channel '{}': a new key needs a finite time and value", ch.name));
    if (time < options_.time_min || time > options_.time_max)
        fail(MIEN_ERROR_INVALID_ARGUMENT, fmt::format("channel '{}': frame {} is outside the time domain", ch.name, time));
    const int64_t t = time_grid_.nearest_index(time);
    auto& list = channels_[c].cps;
    if (cp_at_time(c, t) >= 0)
        fail(MIEN_ERROR_INVALID_ARGUMENT,
             fmt::format("channel '{}' already has a key at frame {}", ch.name, time_grid_.value(t)));
    const int32_t index = index_at_or_after(c, t);
    CpId id = static_cast<CpId>(cps_.size());
    if (id >= kMaxCps) fail(MIEN_ERROR_INVALID_ARGUMENT, "the model has given out every key id");
    cps_.push_back(ControlPoint{c, 0, 0});
    VarId tv = new_var(VarKind::Time, id, time);
    VarId vv = new_var(VarKind::Value, id, value);
    cps_.back().time_var = tv;
    cps_.back().value_var = vv;
    insert_in_channel(c, index, id);
    // Ordering: P-Q becomes P-R and R-Q (Figure 5).
    if (index > 0 && index < static_cast<int32_t>(list.size()) - 1) {
        remove_constraint(ordering_[c][static_cast<size_t>(index - 1)]);
        erase_ordering(c, index - 1);
    }
    if (index > 0) add_ordering(c, index);
    if (index < static_cast<int32_t>(list.size()) - 1) add_ordering(c, index + 1);
    reexpand_next_to(c, id, -1, index);
    mark_changed(c);
    return id;
}

void Model::remove_cp(CpId id) {
    if (!valid_cp(id)) fail(MIEN_ERROR_NOT_FOUND, fmt::format("no control point with id {}", id));
    // A key paired by an aligning requirement (symmetry) goes together with its partner, or the
    // alignment would put it right back.
    std::vector<CpId> partners;
    if (auto_align_ && !expanding_) partners = aligned_partners(id);
    if (!partners.empty()) {
        std::vector<ChannelId> touched{cps_[static_cast<size_t>(id)].channel};
        while_expanding([&] {
            remove_cp_one(id);
            for (CpId q : partners)
                if (valid_cp(q)) {
                    touched.push_back(cps_[static_cast<size_t>(q)].channel);
                    remove_cp_one(q);
                }
        });
        realign_after_removal(touched);
        return;
    }
    remove_cp_one(id);
}

void Model::remove_cp_one(CpId id) {
    // A copy: aligning a pair template below may insert CPs, which can move the CP array.
    const ControlPoint p = cps_[static_cast<size_t>(id)];
    const ChannelId c = p.channel;
    const int32_t index = index_in_channel(id);
    const auto& list = channels_[c].cps;
    // Ordering: P-R and R-Q become P-Q.
    if (index < static_cast<int32_t>(list.size()) - 1) {
        remove_constraint(ordering_[c][static_cast<size_t>(index)]);
        erase_ordering(c, index);
    }
    if (index > 0) {
        remove_constraint(ordering_[c][static_cast<size_t>(index - 1)]);
        erase_ordering(c, index - 1);
    }
    erase_from_channel(c, index);
    if (index > 0 && index < static_cast<int32_t>(list.size())) add_ordering(c, index);
    detach_cp(id);
    reexpand_next_to(c, -1, id, index);
    // Whatever still refers to the CP (fixed tuples) goes with it.
    bool had_constraints = false;
    for (VarId v : {p.time_var, p.value_var}) {
        const ConstraintList cs = var_constraints_[v];
        had_constraints = had_constraints || !cs.empty();
        for (ConstraintId k : cs) remove_constraint(k);
        free_var(v);
    }
    if (had_constraints) drop_broken_fixed_tuples();
    mark_changed(c);
}

ConstraintId Model::add_ordering_constraint(ChannelId c, int32_t index) {
    const auto& list = channels_[c].cps;
    Constraint k;
    k.kind = ConstraintKind::Difference;
    k.arity = 2;
    k.vars[0] = cp(list[static_cast<size_t>(index)]).time_var;
    k.vars[1] = cp(list[static_cast<size_t>(index - 1)]).time_var;
    k.allowed = ordering_gap();
    k.requirement = kBuiltinOrdering;
    return add_constraint(k, 0);
}

void Model::add_ordering(ChannelId c, int32_t index) { insert_ordering(c, index - 1, add_ordering_constraint(c, index)); }

void Model::rebuild_ordering(ChannelId c) {
    for (ConstraintId k : ordering_[c]) remove_constraint(k);
    if (logs_channel(c)) {
        auto old = std::make_shared<std::vector<ConstraintId>>(std::move(ordering_[c]));
        on_undo([c, old](Model& m) { m.ordering_[c] = std::move(*old); });
    }
    // The whole old list comes back on a rollback, so the new one is built without an inverse
    // per entry (a closure per key when a take is loaded).
    auto& ordering = ordering_[c];
    ordering.clear();
    const auto n = static_cast<int32_t>(channels_[c].cps.size());
    ordering.reserve(static_cast<size_t>(std::max(n - 1, 0)));
    for (int32_t i = 1; i < n; ++i) ordering.push_back(add_ordering_constraint(c, i));
}

// ---- constraints ---------------------------------------------------------------------------

Interval Model::ordering_gap() const { return {options_.min_gap > 0 ? options_.min_gap : options_.time_step, kInf}; }

Constraint Model::constraint(ConstraintId id) const {
    const ConstraintCore& core = cores_[id];
    Constraint c;
    c.kind = core.kind;
    c.arity = core.arity;
    c.alive = core.alive();
    c.vars = core.vars;
    c.requirement = core.requirement;
    if (!c.alive) {
        c.allowed = core.allowed();
        return c;
    }
    if (c.requirement == kBuiltinOrdering) {
        c.allowed = ordering_gap();
        return c;
    }
    const ConstraintPattern& p = requirements_[static_cast<size_t>(c.requirement)].tmpl.patterns[patterns_[id]];
    c.allowed = p.allowed;
    c.expr = p.expr;
    return c;
}

ConstraintId Model::add_constraint(const Constraint& c, uint8_t pattern) {
    fail_if_injected();
    if (c.arity < 1 || c.arity > 4) fail(MIEN_ERROR_INVALID_ARGUMENT, "a constraint has 1 to 4 variables");
    for (int i = 0; i < c.arity; ++i)
        if (c.vars[i] >= vars_.size() || !vars_[c.vars[i]].alive)
            fail(MIEN_ERROR_INVALID_ARGUMENT, "a constraint refers to a variable that does not exist");
    if (std::isnan(c.allowed.lo) || std::isnan(c.allowed.hi) || c.allowed.empty())
        fail(MIEN_ERROR_INVALID_ARGUMENT,
             fmt::format("constraint interval [{}, {}] is empty or not a number", c.allowed.lo, c.allowed.hi));
    require_expression_over_slots(c);
    return link_constraint(
        ConstraintCore::on_grids(
            c, [&](VarId v) { return vars_[v].kind == VarKind::Time; }, [&](VarId v) -> const Grid& { return grid_of(v); }),
        pattern);
}

ConstraintId Model::link_constraint(const ConstraintCore& core, uint8_t pattern) {
    // Which lists it joins: each slot's variable's, once. Their room is made first and the
    // inverses are recorded before the lists change, so a failure leaves nothing half done.
    const bool reused = !free_constraint_ids_.empty();
    const ConstraintId id = reused ? free_constraint_ids_.back() : static_cast<ConstraintId>(cores_.size());
    uint32_t joins = 0, logged = 0;
    for (int i = 0; i < core.arity; ++i) {
        const VarId v = core.vars[i];
        if (earlier_slot_has(core.vars, i)) continue;
        joins |= 1u << i;
        if (logs_var(v)) logged |= 1u << i;
        var_constraints_[v].reserve(var_constraints_[v].size() + 1);
    }
    if (!reused) {
        cores_.push_back(core);
        patterns_.push_back(pattern);
        // Appended: dropped whole on rollback, so only the lists that existed before need it.
        if (logged) undo_.record_constraint(UndoLog::Op::Unlink, id, logged, 0);
    } else {
        const bool untouched = free_constraint_ids_.size() <= untouched_free_constraints_;
        if (untouched) {
            // Freed before the change began: a dead slot shows only its core's flags, so the
            // rest of it need not be kept.
            if (changing()) undo_.record_constraint(UndoLog::Op::FreeReused, id, logged, cores_[id].flags);
            untouched_free_constraints_ = free_constraint_ids_.size() - 1;
        } else if (changing()) {
            // Freed during this change, which may yet revive it: keep all of it.
            on_undo([id, old_core = cores_[id], old_pattern = patterns_[id]](Model& m) {
                m.cores_[id] = old_core;
                m.patterns_[id] = old_pattern;
                m.free_constraint_ids_.push_back(id);
            });
        }
        free_constraint_ids_.pop_back();
        cores_[id] = core;
        patterns_[id] = pattern;
        // After the slot's inverse, so the lists are taken back before the slot.
        if (!untouched && logged) undo_.record_constraint(UndoLog::Op::Unlink, id, logged, 0);
    }
    for (int i = 0; i < core.arity; ++i)
        if (joins & (1u << i)) var_constraints_[core.vars[i]].push_back(id);
    ++alive_constraints_;
    // An overflowed journal is not read (Feasibility starts over), only emptied.
    if (!journal_.overflowed) journal_.added.push_back(id);
    note_journal();
    return id;
}

void Model::remove_constraint(ConstraintId id) {
    if (id >= cores_.size() || !cores_[id].alive()) return;
    fail_if_injected();
    ConstraintCore& c = cores_[id];
    // Where it is in each slot's variable's list (a variable in two slots lists it once), and
    // the inverse recorded before the lists change.
    std::array<int32_t, 4> at{-1, -1, -1, -1};
    for (int i = 0; i < c.arity; ++i)
        if (!earlier_slot_has(c.vars, i)) at[i] = var_constraints_[c.vars[i]].index_of(id);
    free_constraint_ids_.push_back(id);
    if (changing()) {
        try {
            record_removal(id, at);
        } catch (...) {
            free_constraint_ids_.pop_back();
            throw;
        }
    }
    for (int i = 0; i < c.arity; ++i)
        if (at[i] >= 0) var_constraints_[c.vars[i]].erase_at(at[i]);
    c.flags &= static_cast<uint8_t>(~ConstraintCore::kAlive);
    --alive_constraints_;
    if (!journal_.overflowed)
        for (int i = 0; i < c.arity; ++i) journal_.loosened.push_back(c.vars[i]);
    note_journal();
}

void Model::record_removal(ConstraintId id, const std::array<int32_t, 4>& at) {
    const ConstraintCore& c = cores_[id];
    std::array<int32_t, 4> relink{-1, -1, -1, -1};
    bool fits = true;
    for (int i = 0; i < c.arity; ++i) {
        if (at[i] >= 0 && logs_var(c.vars[i])) relink[i] = at[i];
        fits = fits && relink[i] < static_cast<int32_t>(UndoLog::kNotListed);
    }
    if (!fits) {
        // A list too long for a byte: one closure, so the inverse is still all or nothing.
        on_undo([id, relink](Model& m) { m.reinstate(id, relink); });
        return;
    }
    uint32_t packed = 0;
    for (int i = 0; i < 4; ++i)
        packed |= (relink[i] >= 0 ? static_cast<uint32_t>(relink[i]) : UndoLog::kNotListed) << (8 * i);
    undo_.record_constraint(UndoLog::Op::Reinstate, id, packed, 0);
}

void Model::reinstate(ConstraintId id, const std::array<int32_t, 4>& relink) {
    free_constraint_ids_.pop_back();
    ConstraintCore& k = cores_[id];
    k.flags |= ConstraintCore::kAlive;
    // The lists changed one slot after another: back from the last.
    for (int i = k.arity - 1; i >= 0; --i)
        if (relink[i] >= 0) var_constraints_[k.vars[i]].unerase(id, relink[i]);
}

void Model::undo_record(const UndoLog::Record& r) {
    switch (r.op) {
        case UndoLog::Op::Closure:
            break;  // replayed by the log
        case UndoLog::Op::AssignValue:
            vars_[r.a].value = r.index;
            vars_[r.a].exact = r.exact;
            break;
        case UndoLog::Op::Unlink:
        case UndoLog::Op::FreeReused: {
            const ConstraintCore& k = cores_[r.a];
            for (int i = k.arity - 1; i >= 0; --i)
                if (r.b & (1u << i)) var_constraints_[k.vars[i]].pop_back();
            if (r.op == UndoLog::Op::Unlink) break;
            cores_[r.a].flags = static_cast<uint8_t>(r.position);
            free_constraint_ids_.push_back(r.a);
            break;
        }
        case UndoLog::Op::Reinstate: {
            std::array<int32_t, 4> relink{};
            for (int i = 0; i < 4; ++i) {
                const uint32_t position = (r.b >> (8 * i)) & 0xFFu;
                relink[i] = position == UndoLog::kNotListed ? -1 : static_cast<int32_t>(position);
            }
            reinstate(r.a, relink);
            break;
        }
    }
}

// ---- requirements ----------------------------------------------------------------------------

bool Model::valid_requirement(RequirementId id) const {
    return id >= 0 && static_cast<size_t>(id) < requirements_.size() && requirements_.holds(static_cast<size_t>(id));
}

std::string Model::requirement_label(RequirementId id) const {
    if (id == kBuiltinOrdering) return "key order (built-in: keys of a channel stay in time order)";
    if (id < 0 || static_cast<size_t>(id) >= requirements_.size()) return "unknown requirement";
    if (!requirements_.holds(static_cast<size_t>(id))) return fmt::format("requirement {} (removed)", id);
    const RequirementInfo& i = requirements_[static_cast<size_t>(id)].info;
    return fmt::format("{} ({}, set '{}')", i.name, to_string(i.source), i.set);
}

RequirementId Model::add_requirement(RequirementInfo info, Template tmpl) {
    for (ChannelId c : tmpl.channels)
        if (!valid_channel(c)) fail(MIEN_ERROR_NOT_FOUND, fmt::format("requirement '{}': no channel {}", info.name, c));
    if (tmpl.tuples == TupleKind::Paired && tmpl.channels.size() != 2)
        fail(MIEN_ERROR_INVALID_ARGUMENT, fmt::format("requirement '{}': a paired requirement needs two channels", info.name));
    if (tmpl.tuples == TupleKind::Fixed)
        for (CpId id : tmpl.cps)
            if (!valid_cp(id))
                fail(MIEN_ERROR_NOT_FOUND, fmt::format("requirement '{}': no control point with id {}", info.name, id));
    const size_t tuple_size = tmpl.tuples == TupleKind::EachCp ? 1
                              : tmpl.tuples == TupleKind::Fixed ? tmpl.cps.size()
                                                                 : 2;
    if (tmpl.patterns.empty()) fail(MIEN_ERROR_INVALID_ARGUMENT, fmt::format("requirement '{}' has no constraint", info.name));
    // A constraint names its pattern in a byte and its requirement in 32 bits.
    if (tmpl.patterns.size() > kMaxPatterns)
        fail(MIEN_ERROR_INVALID_ARGUMENT, fmt::format("requirement '{}' has {} constraints (at most {})", info.name,
                                                      tmpl.patterns.size(), kMaxPatterns));
    if (requirements_.size() >= static_cast<size_t>(INT32_MAX))
        fail(MIEN_ERROR_INVALID_ARGUMENT, "the model has given out every requirement id");
    for (const auto& p : tmpl.patterns) {
        if (p.arity < 1 || p.arity > 4)
            fail(MIEN_ERROR_INVALID_ARGUMENT, fmt::format("requirement '{}': a constraint has 1 to 4 variables", info.name));
        for (int i = 0; i < p.arity; ++i)
            if (p.slots[i].cp >= tuple_size)
                fail(MIEN_ERROR_INVALID_ARGUMENT,
                     fmt::format("requirement '{}': refers to CP {} of a tuple of {}", info.name, p.slots[i].cp, tuple_size));
        if (std::isnan(p.allowed.lo) || std::isnan(p.allowed.hi) || p.allowed.empty())
            fail(MIEN_ERROR_INVALID_ARGUMENT,
                 fmt::format("requirement '{}': interval [{}, {}] is empty", info.name, p.allowed.lo, p.allowed.hi));
        if (p.kind == ConstraintKind::General && !p.expr)
            fail(MIEN_ERROR_INVALID_ARGUMENT, fmt::format("requirement '{}': expression missing", info.name));
    }
    Requirement r;
    r.info = std::move(info);
    r.tmpl = std::move(tmpl);
    r.posed = true;
    requirements_.push_back(std::move(r));
    RequirementId id = static_cast<RequirementId>(requirements_.size()) - 1;
    live_requirements_.push_back(id);
    if (changing()) on_undo([](Model& m) { m.live_requirements_.pop_back(); });
    expand(id);
    return id;
}

void Model::remove_requirement(RequirementId id) {
    if (!valid_requirement(id)) fail(MIEN_ERROR_NOT_FOUND, fmt::format("no requirement with id {}", id));
    retract(id);
    // The id stays taken (ids are never reused); the requirement itself goes.
    std::shared_ptr<Requirement> removed = requirements_.release(static_cast<size_t>(id));
    if (logs_requirement(id))
        on_undo([id, removed](Model& m) {
            m.requirements_.restore(static_cast<size_t>(id), std::make_unique<Requirement>(std::move(*removed)));
        });
    const auto live = std::lower_bound(live_requirements_.begin(), live_requirements_.end(), id);
    const auto position = live - live_requirements_.begin();
    live_requirements_.erase(live);
    if (changing())
        on_undo([id, position](Model& m) { m.live_requirements_.insert(m.live_requirements_.begin() + position, id); });
}

void Model::set_auto_align(bool on) {
    if (changing()) on_undo([old = auto_align_](Model& m) { m.auto_align_ = old; });
    auto_align_ = on;
}

void Model::set_posed(RequirementId id, bool posed) {
    if (!valid_requirement(id)) fail(MIEN_ERROR_NOT_FOUND, fmt::format("no requirement with id {}", id));
    Requirement& r = requirements_[static_cast<size_t>(id)];
    if (r.posed == posed) return;
    if (logs_requirement(id)) on_undo([id, old = r.posed](Model& m) { m.requirements_[static_cast<size_t>(id)].posed = old; });
    r.posed = posed;
    if (posed) expand(id);
    else retract(id);
}

void Model::retract(RequirementId id) {
    Requirement& r = requirements_[static_cast<size_t>(id)];
    for (const TupleTable& table : r.tuples)
        for (const auto [key, list] : table)
            for (ConstraintId k : list) remove_constraint(k);
    if (logs_requirement(id)) {
        auto old = std::make_shared<std::vector<TupleTable>>(std::move(r.tuples));
        on_undo([id, old](Model& m) { m.requirements_[static_cast<size_t>(id)].tuples = std::move(*old); });
    }
    r.tuples.clear();
}

namespace {

// Each alive constraint of a requirement's tuple tables, in table order.
template <class F>
void for_each_alive_constraint(const std::vector<TupleTable>& tables, const ChunkedArray<ConstraintCore>& cores, F&& f) {
    for (const TupleTable& table : tables)
        for (const auto [key, list] : table)
            for (ConstraintId k : list)
                if (cores[k].alive()) f(k);
}

}  // namespace

std::vector<ConstraintId> Model::constraints_of_requirement(RequirementId id) const {
    std::vector<ConstraintId> out;
    if (!valid_requirement(id)) return out;
    for_each_alive_constraint(requirements_[static_cast<size_t>(id)].tuples, cores_, [&](ConstraintId k) { out.push_back(k); });
    std::sort(out.begin(), out.end());
    return out;
}

size_t Model::constraint_count_of_requirement(RequirementId id) const {
    size_t n = 0;
    if (!valid_requirement(id)) return n;
    for_each_alive_constraint(requirements_[static_cast<size_t>(id)].tuples, cores_, [&](ConstraintId) { ++n; });
    return n;
}

std::vector<ConstraintCore> Model::pattern_cores(RequirementId req) const {
    const auto& patterns = requirements_[static_cast<size_t>(req)].tmpl.patterns;
    std::vector<ConstraintCore> cores;
    cores.reserve(patterns.size());
    for (const ConstraintPattern& p : patterns) {
        require_expression_over_slots(p);
        // Stand-ins for the variables, equal exactly where the slots are: the core depends on
        // the variables only through their kinds and which of them are one.
        cores.push_back(ConstraintCore::on_grids(
            mien::instantiate(p, req, stand_in), [](VarId v) { return v % 2 == 0; },
            [&](VarId v) -> const Grid& { return grid(v % 2 == 0 ? VarKind::Time : VarKind::Value); }));
    }
    return cores;
}

ConstraintId Model::instantiate(const ConstraintCore& pattern_core, const ConstraintPattern& p, const TupleKey& tuple,
                                RequirementId req) {
    const Template& t = requirements_[static_cast<size_t>(req)].tmpl;
    // A fixed template's tuple is its own CPs; the key names only the first two.
    auto cp_at = [&](uint8_t i) { return t.tuples == TupleKind::Fixed ? t.cps[i] : i == 0 ? tuple.first : tuple.second; };
    auto var_of = [&](Slot slot) {
        const ControlPoint& point = cp(cp_at(slot.cp));
        return slot.kind == VarKind::Time ? point.time_var : point.value_var;
    };
    const auto pattern = static_cast<uint8_t>(&p - t.patterns.data());
    ConstraintCore core = pattern_core;
    bool same_equalities = true;
    for (int i = 0; i < p.arity; ++i) {
        core.vars[i] = var_of(p.slots[i]);
        for (int j = 0; j < i; ++j)
            same_equalities = same_equalities && (core.vars[i] == core.vars[j]) == (stand_in(p.slots[i]) == stand_in(p.slots[j]));
    }
    // Two CPs of a fixed tuple can be one: then the pattern's core does not apply.
    if (!same_equalities) return add_constraint(mien::instantiate(p, req, var_of), pattern);
    fail_if_injected();
    return link_constraint(core, pattern);
}

void Model::clear_changed_channels() { changed_channels_.clear(); }

void Model::mark_changed(ChannelId c) {
    if (std::find(changed_channels_.begin(), changed_channels_.end(), c) == changed_channels_.end())
        changed_channels_.push_back(c);
}

}  // namespace mien
