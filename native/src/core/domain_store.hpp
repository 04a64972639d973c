// Domains of a model's variables as grid-index intervals, with a trail so that a search can
// undo to any mark in time proportional to what changed. Variables not touched since the last
// reset take a default: their own domain (Base) or their current value (Current), which is
// how blocking variables cost nothing until propagation reaches them.
#pragma once

#include <algorithm>
#include <cstdint>
#include <vector>

#include "core/model.hpp"
#include "core/scratch.hpp"

namespace mien {

class DomainStore {
public:
    enum class Default : uint8_t { Base, Current };

    DomainStore(const Model& model, Default fallback);
    ~DomainStore();
    DomainStore(const DomainStore&) = delete;
    DomainStore& operator=(const DomainStore&) = delete;

    // Forget every touched variable (O(touched)); the model may have grown since.
    void reset(Default fallback);

    int64_t lo(VarId v) const { return fresh(v) ? b_->bounds[v].lo : default_lo(v); }
    int64_t hi(VarId v) const { return fresh(v) ? b_->bounds[v].hi : default_hi(v); }
    bool is_point(VarId v) const { return lo(v) == hi(v); }
    struct Bounds {
        int64_t lo, hi;  // together: a reduction reads both ends of a domain at once
    };
    Bounds bounds(VarId v) const { return fresh(v) ? b_->bounds[v] : Bounds{default_lo(v), default_hi(v)}; }
    Interval interval(VarId v) const;  // in the variable's units

    // Set the domain without trailing (initialisation before a search starts).
    void init(VarId v, int64_t lo, int64_t hi);
    // Narrow the domain (trailed). Returns false if it became empty (and leaves it unchanged).
    bool narrow(VarId v, int64_t lo, int64_t hi);

    size_t mark() const { return trail_.size(); }
    void undo(size_t mark);
    // Keep the domains but drop the undo history (a store that never backtracks).
    void forget_trail() { trail_.clear(); }
    // A store that will not backtrack can skip the trail altogether (a full propagation
    // would otherwise record millions of entries only to drop them).
    void set_trailing(bool on) { trailing_ = on; }

    const std::vector<VarId>& touched() const { return touched_; }
    bool touched(VarId v) const { return fresh(v); }

    // Reason bookkeeping for the global store: the constraint that set each bound last.
    const Model& model() const { return *model_; }

private:
    struct Entry {
        VarId var;
        int64_t lo, hi;
    };
    bool fresh(VarId v) const { return v < b_->stamp.size() && b_->stamp[v] == epoch_; }
    int64_t default_lo(VarId v) const;
    int64_t default_hi(VarId v) const;
    void touch(VarId v);
    void grow(VarId v);  // room for v and every variable of the model

public:
    struct Buffers {
        std::vector<uint32_t> stamp;
        std::vector<Bounds> bounds;
        uint32_t epoch = 0;  // last epoch handed out with these buffers
        size_t capacity() const { return bounds.capacity(); }
    };

private:
    void next_epoch();

    const Model* model_;
    Default fallback_;
    bool trailing_ = true;
    std::unique_ptr<Buffers> b_;
    uint32_t epoch_ = 0;
    std::vector<VarId> touched_;
    std::vector<Entry> trail_;
};

// Inline: these run several times per reduction, millions of times in a full propagation.

inline int64_t DomainStore::default_lo(VarId v) const {
    const Variable& var = model_->var(v);
    return fallback_ == Default::Base ? model_->base_lo(v) : var.value;
}

inline int64_t DomainStore::default_hi(VarId v) const {
    const Variable& var = model_->var(v);
    return fallback_ == Default::Base ? model_->base_hi(v) : var.value;
}

inline void DomainStore::touch(VarId v) {
    if (v >= b_->stamp.size()) grow(v);
    if (b_->stamp[v] != epoch_) {
        b_->bounds[v] = {default_lo(v), default_hi(v)};
        b_->stamp[v] = epoch_;
        touched_.push_back(v);
    }
}

inline bool DomainStore::narrow(VarId v, int64_t lo, int64_t hi) {
    touch(v);
    Bounds& cur = b_->bounds[v];
    const int64_t nlo = std::max(lo, cur.lo);
    const int64_t nhi = std::min(hi, cur.hi);
    if (nlo > nhi) return false;
    if (nlo == cur.lo && nhi == cur.hi) return true;
    if (trailing_) trail_.push_back(Entry{v, cur.lo, cur.hi});
    cur = {nlo, nhi};
    return true;
}

}  // namespace mien
