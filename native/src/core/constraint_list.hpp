// The constraints over one variable: a small vector that keeps the usual few (a key's
// ordering, range, speed and symmetry) inline. The model holds one per variable in variable
// order, so a sweep through a channel reads them as one stream instead of chasing a heap
// block per variable.
#pragma once

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <span>

#include "core/constraint.hpp"

namespace mien {

class ConstraintList {
public:
    static constexpr uint32_t kInline = 5;

    ConstraintList() = default;
    ConstraintList(const ConstraintList& other) { assign(other); }
    ConstraintList(ConstraintList&& other) noexcept { steal(other); }
    ConstraintList& operator=(const ConstraintList& other) {
        if (this != &other) {
            release();
            assign(other);
        }
        return *this;
    }
    ConstraintList& operator=(ConstraintList&& other) noexcept {
        if (this != &other) {
            release();
            steal(other);
        }
        return *this;
    }
    ~ConstraintList() { release(); }

    const ConstraintId* begin() const { return data(); }
    const ConstraintId* end() const { return data() + size(); }
    uint32_t size() const { return size_ & ~kOnHeap; }
    bool empty() const { return size() == 0; }
    std::span<const ConstraintId> view() const { return {data(), size()}; }
    bool contains(ConstraintId id) const { return std::find(begin(), end(), id) != end(); }

    void push_back(ConstraintId id) {
        if (size() == capacity()) grow();
        data()[size()] = id;
        ++size_;
    }
    // Room for `n` ids, so that pushing up to there cannot fail.
    void reserve(uint32_t n) {
        while (capacity() < n) grow();
    }
    // Where an id is, or -1.
    int32_t index_of(ConstraintId id) const {
        const ConstraintId* it = std::find(begin(), end(), id);
        return it == end() ? -1 : static_cast<int32_t>(it - begin());
    }
    // Remove one occurrence: the last entry takes its place. Returns where it was, or -1 if
    // absent.
    int32_t erase(ConstraintId id) {
        const int32_t position = index_of(id);
        if (position >= 0) erase_at(position);
        return position;
    }
    void erase_at(int32_t position) {
        ConstraintId* d = data();
        d[position] = d[size() - 1];
        --size_;
    }
    // Undo erase(id) that returned `position`: the list is exactly as before it.
    void unerase(ConstraintId id, int32_t position) {
        if (static_cast<uint32_t>(position) == size()) {
            push_back(id);
            return;
        }
        push_back(data()[position]);
        data()[position] = id;
    }
    void pop_back() { --size_; }

private:
    // Inline, words_ hold the ids. On the heap (the top bit of size_ set), words_[0] holds the
    // capacity and words_[1..3) the pointer: 24 bytes in all, 8 less than with a pointer member
    // and its alignment, for two variables per key.
    static constexpr uint32_t kOnHeap = 1u << 31;

    bool on_heap() const { return size_ & kOnHeap; }
    uint32_t capacity() const { return on_heap() ? words_[0] : kInline; }
    ConstraintId* heap() const {
        ConstraintId* p;
        std::memcpy(&p, &words_[1], sizeof p);
        return p;
    }
    void set_heap(ConstraintId* p, uint32_t room) {
        words_[0] = room;
        std::memcpy(&words_[1], &p, sizeof p);
        size_ |= kOnHeap;
    }
    ConstraintId* data() { return on_heap() ? heap() : words_; }
    const ConstraintId* data() const { return on_heap() ? heap() : words_; }

    void grow() {
        const uint32_t n = size();
        const uint32_t room = capacity() * 2;
        auto* bigger = new ConstraintId[room];
        std::memcpy(bigger, data(), n * sizeof(ConstraintId));
        release();
        size_ = n;
        set_heap(bigger, room);
    }
    void release() {
        if (on_heap()) delete[] heap();
        size_ &= ~kOnHeap;
    }
    // Into a list holding nothing.
    void assign(const ConstraintList& other) {
        const uint32_t n = other.size();
        size_ = n;
        if (other.on_heap()) set_heap(new ConstraintId[other.capacity()], other.capacity());
        std::memcpy(data(), other.data(), n * sizeof(ConstraintId));
    }
    void steal(ConstraintList& other) {
        size_ = other.size_;
        std::memcpy(words_, other.words_, sizeof words_);
        other.size_ = 0;
    }

    uint32_t size_ = 0;
    ConstraintId words_[kInline] = {};
};

static_assert(sizeof(ConstraintList) == 24);

}  // namespace mien
