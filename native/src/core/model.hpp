// The constrained animation <A, C> (paper 2.1): channels holding control points whose time and
// value are variables, the constraints over them, and the requirements they came from.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <unordered_map>
#include <vector>

#include "core/constraint.hpp"
#include "core/constraint_list.hpp"
#include "core/interval.hpp"
#include "core/requirement.hpp"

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
    std::vector<CpId> cps;  // ordered by time
};

struct ControlPoint {
    CpId id = -1;
    ChannelId channel = -1;
    VarId time_var = 0, value_var = 0;
};

struct Variable {
    VarKind kind = VarKind::Value;
    CpId cp = -1;
    int64_t value = 0;    // grid index of the current value
    double exact = 0;     // the current value as given (may lie between grid points)
    int64_t base_lo = 0;  // grid indices of the variable's own domain
    int64_t base_hi = 0;
    bool alive = true;
};

struct Requirement {
    RequirementInfo info;
    Template tmpl;
    bool posed = true;
    // Generated constraints keyed by their CP tuple, so re-expansion keeps unchanged ones;
    // one map per channel (index channel + 1; index 0 holds cross-channel and fixed tuples).
    struct TupleHash {
        size_t operator()(const std::vector<CpId>& tuple) const noexcept {
            uint64_t h = 1469598103934665603ull;  // FNV-1a over the ids
            for (CpId id : tuple) h = (h ^ static_cast<uint64_t>(id)) * 1099511628211ull;
            return static_cast<size_t>(h);
        }
    };
    using TupleMap = std::unordered_map<std::vector<CpId>, std::vector<ConstraintId>, TupleHash>;
    std::vector<TupleMap> tuples;
};

class Model {
public:
    explicit Model(ModelOptions options = {});

    const ModelOptions& options() const { return options_; }
    const Grid& grid(VarKind kind) const { return kind == VarKind::Time ? time_grid_ : value_grid_; }
    const Grid& grid_of(VarId v) const { return grid(vars_[v].kind); }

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
    // CPs of a channel whose time lies in [t0, t1]: [first, last) indices.
    std::pair<int32_t, int32_t> cps_in_time_range(ChannelId c, double t0, double t1) const;

    // ---- variables ----
    size_t var_count() const { return vars_.size(); }
    const Variable& var(VarId v) const { return vars_[v]; }
    // Set the current value of a variable from a grid index (the exact value follows).
    void assign(VarId v, int64_t index);
    // Re-sort a channel's CP list after times changed (kept sorted by the ordering constraints).
    void resort_channel(ChannelId c);

    // ---- constraints ----
    ConstraintId add_constraint(const Constraint& c);
    void remove_constraint(ConstraintId id);
    size_t constraint_count() const { return constraints_.size(); }
    const Constraint& constraint(ConstraintId id) const { return constraints_[id]; }
    // The packed form propagation reads (constraint.hpp).
    const ConstraintCore& core(ConstraintId id) const { return cores_[id]; }
    std::span<const ConstraintId> constraints_of(VarId v) const { return var_constraints_[v].view(); }
    size_t alive_constraint_count() const { return alive_constraints_; }

    // ---- requirements ----
    RequirementId add_requirement(RequirementInfo info, Template tmpl);
    void remove_requirement(RequirementId id);
    void set_posed(RequirementId id, bool posed);
    bool valid_requirement(RequirementId id) const;
    const Requirement& requirement(RequirementId id) const { return requirements_[static_cast<size_t>(id)]; }
    size_t requirement_slots() const { return requirements_.size(); }
    bool requirement_alive(RequirementId id) const { return requirement_alive_[static_cast<size_t>(id)]; }
    std::string requirement_label(RequirementId id) const;  // "name (source, set)"
    // The alive constraints generated from a requirement, in id order.
    std::vector<ConstraintId> constraints_of_requirement(RequirementId id) const;

    // Whether Paired templates with align=true may insert CPs (off when checking a take).
    void set_auto_align(bool on) { auto_align_ = on; }
    bool auto_align() const { return auto_align_; }

    // Channels whose CPs changed since the last clear (for the add-on to re-read).
    const std::vector<ChannelId>& changed_channels() const { return changed_channels_; }
    void clear_changed_channels();
    void mark_changed(ChannelId c);

    // Current value of a variable as a double on its grid.
    double grid_value(VarId v) const { return grid_of(v).value(vars_[v].value); }

    // What changed in the constraint graph since Feasibility last looked: constraints added,
    // and variables of constraints removed (whose intervals may widen).
    struct Journal {
        std::vector<ConstraintId> added;
        std::vector<VarId> loosened;
        void clear() { added.clear(); loosened.clear(); }
    };
    Journal& journal() const { return journal_; }

private:
    VarId new_var(VarKind kind, CpId cp, double exact);
    void remove_cp_one(CpId id);
    void add_ordering(ChannelId c, int32_t index);  // ordering constraint between index-1 and index
    void rebuild_ordering(ChannelId c);
    void expand(RequirementId id);                 // (re)expand a posed requirement everywhere
    void expand_channel(RequirementId id, ChannelId c);
    void retract(RequirementId id);
    void reexpand_templates_for(ChannelId c);
    bool template_covers(const Template& t, ChannelId c) const;
    void drop_broken_fixed_tuples();
    void sync_tuples(RequirementId id, std::vector<std::vector<CpId>> tuples, bool restrict_to_channel,
                     ChannelId channel);
    ConstraintId instantiate(const ConstraintPattern& p, const std::vector<CpId>& tuple, RequirementId req);
    void align_pair(const Template& t);

    ModelOptions options_;
    Grid time_grid_, value_grid_;
    std::vector<Channel> channels_;
    std::vector<ControlPoint> cps_;  // indexed by CpId; removed ones have channel -1
    std::vector<Variable> vars_;
    std::vector<Constraint> constraints_;
    std::vector<ConstraintCore> cores_;  // parallel to constraints_
    std::vector<ConstraintList> var_constraints_;
    std::vector<ConstraintId> free_constraint_ids_;
    size_t alive_constraints_ = 0;
    // Ordering constraints per channel: ordering_[c][j] links cps[j] and cps[j+1].
    std::vector<std::vector<ConstraintId>> ordering_;
    std::vector<Requirement> requirements_;
    std::vector<bool> requirement_alive_;
    bool auto_align_ = true;
    bool expanding_ = false;
    std::vector<ChannelId> changed_channels_;
    mutable Journal journal_;
};

}  // namespace mien
