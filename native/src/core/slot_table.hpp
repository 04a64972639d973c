// Values by index whose removed entries cost one pointer: each value has its own heap block,
// and removing one frees it while its index stays taken (ids are never reused). A model that
// adds and removes thousands of local constraints in a session keeps only the index.
#pragma once

#include <cstddef>
#include <memory>
#include <utility>
#include <vector>

namespace mien {

template <class T>
class SlotTable {
public:
    SlotTable() = default;
    SlotTable(const SlotTable& other) { copy_from(other); }
    SlotTable& operator=(const SlotTable& other) {
        if (this != &other) {
            slots_.clear();
            copy_from(other);
        }
        return *this;
    }
    SlotTable(SlotTable&&) noexcept = default;
    SlotTable& operator=(SlotTable&&) noexcept = default;

    size_t size() const { return slots_.size(); }
    bool holds(size_t i) const { return slots_[i] != nullptr; }
    // Only for an index that holds a value.
    T& operator[](size_t i) { return *slots_[i]; }
    const T& operator[](size_t i) const { return *slots_[i]; }

    void push_back(T value) { slots_.push_back(std::make_unique<T>(std::move(value))); }
    // Takes the value out; the index stays taken and holds nothing.
    std::unique_ptr<T> release(size_t i) { return std::move(slots_[i]); }
    void restore(size_t i, std::unique_ptr<T> value) { slots_[i] = std::move(value); }
    // Drops the indices from n on.
    void truncate(size_t n) {
        if (n < slots_.size()) slots_.erase(slots_.begin() + static_cast<std::ptrdiff_t>(n), slots_.end());
    }

private:
    void copy_from(const SlotTable& other) {
        slots_.reserve(other.slots_.size());
        for (const auto& slot : other.slots_) slots_.push_back(slot ? std::make_unique<T>(*slot) : nullptr);
    }
    std::vector<std::unique_ptr<T>> slots_;
};

}  // namespace mien
