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
    static constexpr uint32_t kInline = 6;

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
    const ConstraintId* end() const { return data() + size_; }
    uint32_t size() const { return size_; }
    bool empty() const { return size_ == 0; }
    std::span<const ConstraintId> view() const { return {data(), size_}; }
    bool contains(ConstraintId id) const { return std::find(begin(), end(), id) != end(); }

    void push_back(ConstraintId id) {
        if (size_ == capacity_) grow();
        data()[size_++] = id;
    }
    // Remove one occurrence: the last entry takes its place. Returns where it was, or -1 if
    // absent.
    int32_t erase(ConstraintId id) {
        ConstraintId* d = data();
        ConstraintId* it = std::find(d, d + size_, id);
        if (it == d + size_) return -1;
        *it = d[--size_];
        return static_cast<int32_t>(it - d);
    }
    // Undo erase(id) that returned `position`: the list is exactly as before it.
    void unerase(ConstraintId id, int32_t position) {
        if (static_cast<uint32_t>(position) == size_) {
            push_back(id);
            return;
        }
        push_back(data()[position]);
        data()[position] = id;
    }
    void pop_back() { --size_; }

private:
    bool on_heap() const { return capacity_ > kInline; }
    ConstraintId* data() { return on_heap() ? heap_ : inline_; }
    const ConstraintId* data() const { return on_heap() ? heap_ : inline_; }

    void grow() {
        const uint32_t capacity = capacity_ * 2;
        auto* bigger = new ConstraintId[capacity];
        std::memcpy(bigger, data(), size_ * sizeof(ConstraintId));
        release();
        heap_ = bigger;
        capacity_ = capacity;
    }
    void release() {
        if (on_heap()) delete[] heap_;
        capacity_ = kInline;
    }
    void assign(const ConstraintList& other) {
        size_ = other.size_;
        if (other.on_heap()) {
            heap_ = new ConstraintId[other.capacity_];
            capacity_ = other.capacity_;
        }
        std::memcpy(data(), other.data(), size_ * sizeof(ConstraintId));
    }
    void steal(ConstraintList& other) {
        size_ = other.size_;
        capacity_ = other.capacity_;
        if (other.on_heap()) heap_ = other.heap_;
        else std::memcpy(inline_, other.inline_, size_ * sizeof(ConstraintId));
        other.size_ = 0;
        other.capacity_ = kInline;
    }

    uint32_t size_ = 0;
    uint32_t capacity_ = kInline;
    union {
        ConstraintId inline_[kInline];
        ConstraintId* heap_;
    };
};

static_assert(sizeof(ConstraintList) == 32);

}  // namespace mien
