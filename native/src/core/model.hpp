// The constrained animation <A, C> (paper 2.1): channels holding control points whose time and
// value are variables, the constraints over them, and the requirements they came from.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "core/chunked_array.hpp"
#include "core/constraint.hpp"
#include "core/constraint_list.hpp"
#include "core/interval.hpp"
#include "core/requirement.hpp"
#include "core/slot_table.hpp"
#include "core/tuple_table.hpp"
#include "core/undo_log.hpp"

namespace mien {

struct ModelOptions {
    double time_step = 1.0;    // frames
    double value_step = 1e-4;  // value units
    double time_min = -1e6;    // frames
    double time_max = 1e6;
    double fps = 30.0;
    int64_t search_budget = 200000;
    double min_gap = 0;  // implicit ordering gap between neighbouring CPs; 0 = one time step
};

struct Channel {
    std::string name;
    double value_min = 0, value_max = 1, neutral = 0;
    int64_t base_lo = 0, base_hi = 0;  // [value_min, value_max] as value grid indices
    std::vector<CpId> cps;  // ordered by time
};

// A CP's id is its index in the model (Model::cp).
struct ControlPoint {
    ChannelId channel = -1;
    VarId time_var = 0, value_var = 0;
};

// Its own domain follows from its kind and its CP's channel (Model::base_lo, base_hi).
struct Variable {
    VarKind kind = VarKind::Value;
    bool alive = true;
    int32_t cp = -1;    // a CpId: the model gives out fewer than 2^31
    int64_t value = 0;  // grid index of the current value
    double exact = 0;   // the current value as given (may lie between grid points)
};

struct Requirement {
    RequirementInfo info;
    Template tmpl;
    bool posed = true;
    // Generated constraints by their CP tuple, so re-expansion keeps unchanged ones; one table
    // per channel (index channel + 1; index 0 holds cross-channel and fixed tuples).
    std::vector<TupleTable> tuples;
};

class Model {
public:
    explicit Model(ModelOptions options = {});

    const ModelOptions& options() const { return options_; }
    const Grid& grid(VarKind kind) const { return kind == VarKind::Time ? time_grid_ : value_grid_; }
    const Grid& grid_of(VarId v) const { return grid(vars_[v].kind); }

    // ---- changes that can be taken back ----
    // Everything done to the model after begin_change() is either kept (keep_change()) or taken
    // back exactly (roll_back_change(): the model is then as it was at begin_change(), up to
    // the order of hash-map iteration). The cost is what the change touched, never the model's
    // size. Changes nest; each begin_change() is closed by one of the other two. Copy a model
    // only outside a change.
    void begin_change();
    void keep_change();
    void roll_back_change();
    bool changing() const { return !checkpoints_.empty(); }
    // For tests of rollback: the n-th elementary change from now on (a variable or constraint
    // added, a constraint removed, a value assigned) throws Error(MIEN_ERROR_INTERNAL), as
    // running out of memory there would (0: never).
    void inject_failure_after(int64_t n) { failure_countdown_ = n; }

    // ---- channels and CPs ----
    ChannelId add_channel(const std::string& name, double vmin, double vmax, double neutral);
    int32_t channel_count() const { return static_cast<int32_t>(channels_.size()); }
    const Channel& channel(ChannelId c) const { return channels_[c]; }
    std::optional<ChannelId> find_channel(const std::string& name) const;
    bool valid_channel(ChannelId c) const { return c >= 0 && c < channel_count(); }

    // Replace every CP of a channel. Times strictly increasing. Re-expands templates.
    std::vector<CpId> set_cps(ChannelId c, std::span<const double> times, std::span<const double> values);
    // Insert one CP (no repair; see Repairer). Times must not collide with a neighbour.
    CpId insert_cp(ChannelId c, double time, double value);
    void remove_cp(CpId cp);

    bool valid_cp(CpId cp) const;
    // One past the largest CP id ever given out (ids are never reused).
    CpId cp_id_limit() const { return static_cast<CpId>(cps_.size()); }
    const ControlPoint& cp(CpId id) const { return cps_[static_cast<size_t>(id)]; }
    double cp_time(CpId id) const { return vars_[cp(id).time_var].exact; }
    double cp_value(CpId id) const { return vars_[cp(id).value_var].exact; }
    // Index of a CP within its channel (binary search by time).
    int32_t index_in_channel(CpId id) const;
    // Ids of removed CPs keep their slot (CpIds are never reused); their variables are.
    // CPs of a channel whose time lies in [t0, t1]: [first, last) indices.
    std::pair<int32_t, int32_t> cps_in_time_range(ChannelId c, double t0, double t1) const;

    // ---- variables ----
    size_t var_count() const { return vars_.size(); }
    const Variable& var(VarId v) const { return vars_[v]; }
    // Grid indices of a variable's own domain: the time domain, or its channel's value range
    // (a removed CP's value variable: [0, 0]).
    int64_t base_lo(VarId v) const {
        const Variable& x = vars_[v];
        if (x.kind == VarKind::Time) return time_base_lo_;
        const ChannelId c = cps_[static_cast<size_t>(x.cp)].channel;
        return c >= 0 ? channels_[static_cast<size_t>(c)].base_lo : 0;
    }
    int64_t base_hi(VarId v) const {
        const Variable& x = vars_[v];
        if (x.kind == VarKind::Time) return time_base_hi_;
        const ChannelId c = cps_[static_cast<size_t>(x.cp)].channel;
        return c >= 0 ? channels_[static_cast<size_t>(c)].base_hi : 0;
    }
    // Set the current value of a variable from a grid index (the exact value follows).
    void assign(VarId v, int64_t index);
    // Re-sort a channel's CP list after times changed (kept sorted by the ordering constraints).
    void resort_channel(ChannelId c);

    // ---- constraints ----
    // Every constraint comes from a requirement's pattern or is a channel's key ordering: the
    // model keeps only its packed core and which pattern it came from, and builds the full
    // constraint from them when asked (a stored copy was 64 bytes per constraint, three per key).
    size_t constraint_count() const { return cores_.size(); }
    // A removed constraint comes back with alive false and only its kind and variables.
    Constraint constraint(ConstraintId id) const;
    // The packed form propagation reads (constraint.hpp).
    const ConstraintCore& core(ConstraintId id) const { return cores_[id]; }
    std::span<const ConstraintId> constraints_of(VarId v) const { return var_constraints_[v].view(); }
    size_t alive_constraint_count() const { return alive_constraints_; }

    // ---- requirements ----
    RequirementId add_requirement(RequirementInfo info, Template tmpl);
    void remove_requirement(RequirementId id);
    void set_posed(RequirementId id, bool posed);
    bool valid_requirement(RequirementId id) const;
    // Only for a requirement not removed (requirement_alive).
    const Requirement& requirement(RequirementId id) const { return requirements_[static_cast<size_t>(id)]; }
    size_t requirement_slots() const { return requirements_.size(); }
    bool requirement_alive(RequirementId id) const { return requirements_.holds(static_cast<size_t>(id)); }
    // The ids of the requirements not removed, ascending (removed ids keep their slot).
    const std::vector<RequirementId>& live_requirements() const { return live_requirements_; }
    std::string requirement_label(RequirementId id) const;  // "name (source, set)"
    // The alive constraints generated from a requirement, in id order.
    std::vector<ConstraintId> constraints_of_requirement(RequirementId id) const;
    // How many constraints of it are alive: constraints_of_requirement(id).size(), without
    // collecting and sorting them.
    size_t constraint_count_of_requirement(RequirementId id) const;

    // Whether Paired templates with align=true may insert CPs (off when checking a take).
    void set_auto_align(bool on);
    bool auto_align() const { return auto_align_; }
    // Whether a pair template's table follows a key that comes or goes by that key's pair
    // alone, where it can (the default). Off, every such key expands the template afresh:
    // the reference that tests hold the one-key path against.
    void set_pairs_followed(bool on) { pairs_followed_ = on; }

    // Channels whose CPs changed since the last clear (for the add-on to re-read).
    const std::vector<ChannelId>& changed_channels() const { return changed_channels_; }
    void clear_changed_channels();
    void mark_changed(ChannelId c);

    // Current value of a variable as a double on its grid.
    double grid_value(VarId v) const { return grid_of(v).value(vars_[v].value); }

    // What changed in the constraint graph since Feasibility last looked: constraints added,
    // and variables of constraints removed or reused (whose intervals may widen). When it
    // would hold more entries than an eighth of the model's variables and constraints (and a
    // few thousand), replaying it would cost about as much as propagating from scratch: it is
    // emptied and marked overflowed instead, so it stays small when nobody reads it.
    struct Journal {
        std::vector<ConstraintId> added;
        std::vector<VarId> loosened;
        bool overflowed = false;
        uint64_t generation = 0;  // counts the times it was emptied
        void clear() {
            added.clear();
            loosened.clear();
            overflowed = false;
            ++generation;
        }
    };
    Journal& journal() const { return journal_; }

private:
    // Where a change began: the log's length, the sizes of everything the model appends to
    // (appended elements are dropped as a whole on rollback, so changes to them need no log),
    // and the few scalars.
    struct Checkpoint {
        UndoLog::Mark log;
        size_t channels = 0, cps = 0, vars = 0, constraints = 0, requirements = 0;
        size_t alive_constraints = 0;
        bool auto_align = true, expanding = false;
        std::vector<ChannelId> changed_channels;
        size_t journal_added = 0, journal_loosened = 0;
        uint64_t journal_generation = 0;
    };
    // Whether a modification of an element that existed at the innermost begin_change() must
    // be logged (elements appended since are dropped whole).
    bool logs_var(VarId v) const { return changing() && v < checkpoints_.back().vars; }
    bool logs_channel(ChannelId c) const {
        return changing() && static_cast<size_t>(c) < checkpoints_.back().channels;
    }
    bool logs_requirement(RequirementId r) const {
        return changing() && static_cast<size_t>(r) < checkpoints_.back().requirements;
    }
    bool logs_cp(CpId id) const { return changing() && static_cast<size_t>(id) < checkpoints_.back().cps; }
    void on_undo(UndoLog::Inverse inverse) { undo_.record(std::move(inverse)); }
    void on_undo(const UndoLog::Record& record) { undo_.record(record); }
    void undo_record(const UndoLog::Record& record);

    // A constraint made from pattern `pattern` of its requirement (any pattern for the key
    // ordering), and one taken away.
    ConstraintId add_constraint(const Constraint& c, uint8_t pattern);
    // A valid constraint's core joins the model: its slot, its variables' lists, the journal.
    ConstraintId link_constraint(const ConstraintCore& core, uint8_t pattern);
    void remove_constraint(ConstraintId id);
    // The inverse of removing constraint id, which is at[i] in its slot i's variable's list
    // (-1: not there), and its replay: alive again and back where relink[i] says (-1: nothing).
    void record_removal(ConstraintId id, const std::array<int32_t, 4>& at);
    void reinstate(ConstraintId id, const std::array<int32_t, 4>& relink);
    Interval ordering_gap() const;
    VarId new_var(VarKind kind, CpId cp, double exact);
    void free_var(VarId v);
    void detach_cp(CpId id);  // the CP leaves its channel (its id stays taken)
    // The index in channel c of its first CP at time grid index `time` or later, and the CP at
    // that time (-1: none).
    int32_t index_at_or_after(ChannelId c, int64_t time) const;
    CpId cp_at_time(ChannelId c, int64_t time) const;
    void insert_in_channel(ChannelId c, int32_t index, CpId id);
    void erase_from_channel(ChannelId c, int32_t index);
    void replace_channel_list(ChannelId c, std::vector<CpId> list);
    void insert_ordering(ChannelId c, int32_t position, ConstraintId id);
    void erase_ordering(ChannelId c, int32_t position);
    void note_journal();  // empties an overgrown journal
    void fail_if_injected();
    void remove_cp_one(CpId id);
    ConstraintId add_ordering_constraint(ChannelId c, int32_t index);  // between index-1 and index
    void add_ordering(ChannelId c, int32_t index);  // the same, inserted in the channel's ordering list
    void rebuild_ordering(ChannelId c);
    void retract(RequirementId id);
    // The cores of a requirement's constraints, one per pattern, their variables left out: a
    // constraint made on a tuple is its pattern's core with the tuple's variables.
    std::vector<ConstraintCore> pattern_cores(RequirementId req) const;
    ConstraintId instantiate(const ConstraintCore& pattern_core, const ConstraintPattern& p, const TupleKey& tuple,
                             RequirementId req);

    // ---- templates made into constraints, kept as keys come and go (template_expansion.cpp) ----
    void expand(RequirementId id);  // (re)expand a posed requirement everywhere
    void expand_channel(RequirementId id, ChannelId c);
    void reexpand_templates_for(ChannelId c);
    bool template_covers(const Template& t, ChannelId c) const;
    void drop_broken_fixed_tuples();
    void drop_dead_template_tuples(ChannelId c);
    void sync_tuples(RequirementId id, std::vector<TupleKey> tuples, bool restrict_to_channel, ChannelId channel);
    void align_pair(const Template& t);
    // Runs f with expanding_ set: the keys it inserts or removes are alignment's own, and are
    // not aligned again.
    template <class F>
    void while_expanding(F&& f) {
        const bool was = expanding_;
        expanding_ = true;
        try {
            f();
        } catch (...) {
            expanding_ = was;
            throw;
        }
        expanding_ = was;
    }
    // The keys an aligning pair template removes together with `id` (its partners).
    std::vector<CpId> aligned_partners(CpId id) const;
    // After a key and its partners were removed from the `touched` channels.
    void realign_after_removal(const std::vector<ChannelId>& touched);
    // A requirement's table `slot` (made if missing), and a tuple of it gaining or losing its
    // constraints.
    TupleTable& tuple_table(RequirementId id, size_t slot);
    void add_tuple(RequirementId id, size_t slot, const TupleKey& tuple);
    void remove_tuple(RequirementId id, size_t slot, const TupleKey& tuple);
    void erase_tuple(RequirementId id, size_t slot, size_t index);
    // Removes the tuples for which keep(index) is false, with their constraints, in one pass.
    template <class Keep>
    void erase_tuples_unless(RequirementId id, size_t slot, Keep&& keep);
    bool tuple_alive(const TupleTable& table, size_t index) const;
    // Templates after one CP was inserted at `index` of channel c, or removed from there
    // (the other id is -1): only the tuples next to it change, for templates whose tuples are
    // single CPs or neighbours over the whole take and for pair templates where
    // reexpand_pair_next_to can tell; the others are expanded again.
    void reexpand_next_to(ChannelId c, CpId inserted, CpId removed, int32_t index);
    // Its part for the templates of single CPs and neighbours: `key` came or went between
    // `before` and `after` (-1: none).
    void reexpand_singles_next_to(ChannelId c, CpId key, bool inserted, CpId before, CpId after);
    bool expands_locally(const Template& t) const;
    // A pair template's table after `key` came to channel c or left it, changed by that key's
    // pair alone where the table is known to be what a fresh expansion gives and every pair
    // in it shares its time (pair_table_fresh): then pairing by time and pairing by index
    // agree. False where only a fresh expansion can tell.
    bool reexpand_pair_next_to(RequirementId id, ChannelId c, CpId key, bool inserted);
    bool pair_table_fresh(const Requirement& r) const;
    // Fresh, and every key in its range is in a pair.
    bool pair_table_whole(const Requirement& r) const;
    // How many CPs of channel c lie in the template's time range.
    size_t keys_in_range(ChannelId c, const Template& t) const;
    // After a fresh expansion of a pair template: whether its table can be followed one key
    // at a time from now on.
    void note_pair_expansion(RequirementId id);
    // The channel's curve at `time` (linear between its CPs), for a partner key that
    // alignment inserts.
    double value_at(ChannelId c, double time) const;

    ModelOptions options_;
    Grid time_grid_, value_grid_;
    int64_t time_base_lo_ = 0, time_base_hi_ = 0;  // [time_min, time_max] as grid indices
    std::vector<Channel> channels_;
    ChunkedArray<ControlPoint> cps_;  // indexed by CpId; removed ones have channel -1
    ChunkedArray<Variable> vars_;
    ChunkedArray<ConstraintCore> cores_;  // indexed by ConstraintId
    ChunkedArray<uint8_t> patterns_;      // parallel: the pattern of its requirement's template
    ChunkedArray<ConstraintList> var_constraints_;
    std::vector<ConstraintId> free_constraint_ids_;
    // The free list's entries below this were freed before the outermost change began (its
    // lowest length since then): reusing one of them needs no copy of the dead constraint.
    size_t untouched_free_constraints_ = 0;
    size_t alive_constraints_ = 0;
    // Ordering constraints per channel: ordering_[c][j] links cps[j] and cps[j+1].
    std::vector<std::vector<ConstraintId>> ordering_;
    SlotTable<Requirement> requirements_;  // a removed one's slot holds nothing
    std::vector<RequirementId> live_requirements_;  // the alive ones, ascending
    bool auto_align_ = true;
    bool pairs_followed_ = true;
    bool expanding_ = false;
    std::vector<ChannelId> changed_channels_;
    std::vector<VarId> free_var_ids_;  // variables of removed CPs, for new CPs to reuse
    // Stamps for TupleTable::expanded_at: the clock counts up and is never taken back, and a
    // channel's stamp is the clock when a time of one of its CPs last changed (a table stamped
    // after that has not seen its times move).
    uint64_t stamp_clock_ = 0;
    std::vector<uint64_t> time_changed_at_;  // per channel
    mutable Journal journal_;
    UndoLog undo_;
    std::vector<Checkpoint> checkpoints_;
    int64_t failure_countdown_ = 0;
};

}  // namespace mien
