// The constraints a requirement generated on one channel (or across channels), by the tuple
// of CPs each group came from, so that re-expansion keeps the unchanged ones. A template's
// tuples are single CPs, neighbours or pairs, named by at most two CP ids; a fixed template
// has one tuple, its own CPs, named by its first two. The table is two sorted arrays (16
// bytes of key and 4 per constraint for each tuple) instead of a hash map of vectors: on a
// long take the map's nodes and their two heap blocks were the largest part of the model.
#pragma once

#include <algorithm>
#include <cassert>
#include <compare>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "core/constraint.hpp"

namespace mien {

using CpId = int64_t;

struct TupleKey {
    CpId first = -1;
    CpId second = -1;  // -1 for a tuple of one CP
    friend auto operator<=>(const TupleKey&, const TupleKey&) = default;
};

class TupleTable {
public:
    static constexpr size_t npos = static_cast<size_t>(-1);

    struct Entry {
        TupleKey key;
        std::span<const ConstraintId> constraints;
    };
    class Iterator {
    public:
        Iterator(const TupleTable* table, size_t i) : table_(table), i_(i) {}
        Entry operator*() const { return {table_->key(i_), table_->constraints(i_)}; }
        Iterator& operator++() {
            ++i_;
            return *this;
        }
        bool operator==(const Iterator& other) const { return i_ == other.i_; }

    private:
        const TupleTable* table_;
        size_t i_;
    };

    size_t size() const { return keys_.size(); }
    bool empty() const { return keys_.empty(); }
    const TupleKey& key(size_t i) const { return keys_[i]; }
    // Every tuple of a table has as many constraints as its template has patterns.
    std::span<const ConstraintId> constraints(size_t i) const { return {ids_.data() + i * stride_, stride_}; }
    Iterator begin() const { return {this, 0}; }
    Iterator end() const { return {this, size()}; }

    // The index of a tuple, or npos.
    size_t find(const TupleKey& key) const {
        const auto it = std::lower_bound(keys_.begin(), keys_.end(), key);
        return it != keys_.end() && *it == key ? static_cast<size_t>(it - keys_.begin()) : npos;
    }
    bool contains(const TupleKey& key) const { return find(key) != npos; }

    // Adds a tuple that is not in the table. Keys given in ascending order append.
    void insert(const TupleKey& key, std::span<const ConstraintId> ids) {
        if (keys_.empty()) stride_ = static_cast<uint32_t>(ids.size());
        assert(ids.size() == stride_ && !contains(key));
        const auto at = std::lower_bound(keys_.begin(), keys_.end(), key);
        const auto i = at - keys_.begin();
        keys_.insert(at, key);
        ids_.insert(ids_.begin() + i * static_cast<std::ptrdiff_t>(stride_), ids.begin(), ids.end());
    }
    void erase(size_t i) {
        keys_.erase(keys_.begin() + static_cast<std::ptrdiff_t>(i));
        const auto from = ids_.begin() + static_cast<std::ptrdiff_t>(i * stride_);
        ids_.erase(from, from + stride_);
    }
    // Removes every tuple for which keep(i) is false, in one pass.
    template <class Keep>
    size_t erase_unless(Keep&& keep) {
        size_t out = 0;
        for (size_t i = 0; i < keys_.size(); ++i) {
            if (!keep(i)) continue;
            if (out != i) {
                keys_[out] = keys_[i];
                std::copy_n(ids_.begin() + static_cast<std::ptrdiff_t>(i * stride_), stride_,
                            ids_.begin() + static_cast<std::ptrdiff_t>(out * stride_));
            }
            ++out;
        }
        const size_t erased = keys_.size() - out;
        keys_.resize(out);
        ids_.resize(out * stride_);
        return erased;
    }
    // Fills an empty table: keys[i] gets ids[i * stride, (i + 1) * stride), keys in any order.
    void assign(std::vector<TupleKey> keys, std::vector<ConstraintId> ids, uint32_t stride) {
        stride_ = stride;
        if (std::is_sorted(keys.begin(), keys.end())) {
            keys_ = std::move(keys);
            ids_ = std::move(ids);
            return;
        }
        std::vector<uint32_t> order(keys.size());
        for (uint32_t i = 0; i < order.size(); ++i) order[i] = i;
        std::sort(order.begin(), order.end(), [&](uint32_t a, uint32_t b) { return keys[a] < keys[b]; });
        keys_.clear();
        keys_.reserve(keys.size());
        ids_.clear();
        ids_.reserve(ids.size());
        for (uint32_t i : order) {
            keys_.push_back(keys[i]);
            ids_.insert(ids_.end(), ids.begin() + static_cast<std::ptrdiff_t>(i * stride),
                        ids.begin() + static_cast<std::ptrdiff_t>((i + 1) * stride));
        }
    }
    void clear() {
        keys_.clear();
        ids_.clear();
        expanded_at_ = 0;
    }

    // The model's stamp (Model::stamp_clock_) when the table was last known to hold exactly
    // what expanding its template afresh gives, kept by the model for the tables it can follow
    // one key at a time; 0: not known. Part of the table, so that restoring a table restores it.
    uint64_t expanded_at() const { return expanded_at_; }
    void set_expanded_at(uint64_t stamp) { expanded_at_ = stamp; }

private:
    uint64_t expanded_at_ = 0;
    uint32_t stride_ = 1;
    std::vector<TupleKey> keys_;    // ascending
    std::vector<ConstraintId> ids_;  // stride_ per key, in key order
};

}  // namespace mien
