// An array that grows by fixed blocks of 2^kShift elements instead of by doubling. The model's
// per-variable and per-constraint arrays are most of its memory, and a doubling vector holds
// up to twice what it uses and copies all of it at each growth: on a take of 100,000 keys,
// a third of the model's heap was spare capacity. Here the spare part is at most one block
// (or what truncate is told to keep), and elements never move once added. The first block
// grows like a vector, so a small model stays small. The blocks' memory comes from the block
// pool, which keeps it for the next model when this one is freed.
#pragma once

#include <algorithm>
#include <cstddef>
#include <utility>
#include <vector>

#include "core/block_pool.hpp"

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
        const size_t block = size_ >> kShift;
        if (block == blocks_.size()) {
            blocks_.emplace_back();
            if (block > 0) blocks_.back().reserve(kBlock);
        }
        T& added = blocks_[block].emplace_back(std::forward<Args>(args)...);
        ++size_;
        return added;
    }
    void push_back(const T& value) { emplace_back(value); }
    void push_back(T&& value) { emplace_back(std::move(value)); }
    // Keeps the block it empties (truncate frees it).
    void pop_back() {
        --size_;
        blocks_[size_ >> kShift].pop_back();
    }

    // Drops the elements from index n on. Blocks left empty are freed, except that the array
    // keeps its first `kept` blocks allocated, to grow into again without fresh pages.
    void truncate(size_t n, size_t kept = 0) {
        if (n < size_) {
            const size_t used = blocks_for(n);
            for (size_t b = used; b < blocks_for(size_); ++b) blocks_[b].clear();
            if (used > 0) {
                auto& last = blocks_[used - 1];
                last.erase(last.begin() + static_cast<std::ptrdiff_t>(n - ((used - 1) << kShift)), last.end());
            }
            size_ = n;
        }
        const size_t keep = std::max(blocks_for(size_), kept);
        if (blocks_.size() > keep) blocks_.resize(keep);
    }

private:
    static size_t blocks_for(size_t n) { return (n + kBlock - 1) >> kShift; }

    std::vector<std::vector<T, PooledAllocator<T>>> blocks_;
    size_t size_ = 0;
};

}  // namespace mien
