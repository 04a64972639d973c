// An array that grows by fixed blocks of 2^kShift elements instead of by doubling. The model's
// per-variable and per-constraint arrays are most of its memory, and a doubling vector holds
// up to twice what it uses and copies all of it at each growth: on a take of 100,000 keys,
// a third of the model's heap was spare capacity. Here the spare part is at most one block,
// and elements never move once added. The first block grows like a vector, so a small model
// stays small.
#pragma once

#include <cstddef>
#include <utility>
#include <vector>

namespace mien {

template <class T, unsigned kShift = 12>
class ChunkedArray {
public:
    static constexpr size_t kBlock = size_t{1} << kShift;

    size_t size() const { return size_; }
    bool empty() const { return size_ == 0; }
    T& operator[](size_t i) { return blocks_[i >> kShift][i & (kBlock - 1)]; }
    const T& operator[](size_t i) const { return blocks_[i >> kShift][i & (kBlock - 1)]; }
    T& back() { return (*this)[size_ - 1]; }
    const T& back() const { return (*this)[size_ - 1]; }

    template <class... Args>
    T& emplace_back(Args&&... args) {
        if ((size_ >> kShift) == blocks_.size()) {
            blocks_.emplace_back();
            if (blocks_.size() > 1) blocks_.back().reserve(kBlock);
        }
        T& added = blocks_.back().emplace_back(std::forward<Args>(args)...);
        ++size_;
        return added;
    }
    void push_back(const T& value) { emplace_back(value); }
    void push_back(T&& value) { emplace_back(std::move(value)); }

    // Drops the elements from index n on.
    void truncate(size_t n) {
        if (n >= size_) return;
        blocks_.resize((n + kBlock - 1) >> kShift);
        if (!blocks_.empty()) {
            auto& last = blocks_.back();
            last.erase(last.begin() + static_cast<std::ptrdiff_t>(n - ((blocks_.size() - 1) << kShift)), last.end());
        }
        size_ = n;
    }

private:
    std::vector<std::vector<T>> blocks_;
    size_t size_ = 0;
};

}  // namespace mien
