// The memory of the chunked arrays' full blocks, kept for the next model when a model is freed.
// A long take's model is some hundred MB in blocks of 64-200 KB, which the C++ heap hands back
// to the system when they are freed (glibc's and jemalloc's large allocations, Blender's heap
// on Linux); the next model's blocks are then fresh pages, each a page fault on first touch:
// a third of the time to load a take again (opening another file, a rebuilt session). Blocks
// kept here are reused as they are. Bounded by kKeptBytes in all; the blocks of a size beyond
// it are freed. Thread-safe: models live on any thread. Under AddressSanitizer nothing is kept,
// so a use after free stays visible to it.
#pragma once

#include <cstddef>
#include <new>

namespace mien {

namespace block_pool {

inline constexpr size_t kKeptBytes = size_t{256} << 20;
// Smaller allocations are left to the heap, which reuses them without fresh pages.
inline constexpr size_t kMinPooledBytes = size_t{32} << 10;

void* take(size_t bytes);             // a kept block of exactly `bytes`, or a new one
void give(void* block, size_t bytes);  // a block from take(bytes), kept or freed
size_t kept_bytes();                  // what is kept now
void release_all();                   // frees what is kept
bool keeps_blocks();                  // false under AddressSanitizer

}  // namespace block_pool

// An allocator that routes large allocations through the pool (and smaller ones to the heap).
template <class T>
struct PooledAllocator {
    using value_type = T;
    PooledAllocator() = default;
    template <class U>
    PooledAllocator(const PooledAllocator<U>&) {}

    T* allocate(size_t n) {
        static_assert(alignof(T) <= __STDCPP_DEFAULT_NEW_ALIGNMENT__, "the pool's blocks have operator new's alignment");
        const size_t bytes = n * sizeof(T);
        if (bytes < block_pool::kMinPooledBytes) return static_cast<T*>(::operator new(bytes));
        return static_cast<T*>(block_pool::take(bytes));
    }
    void deallocate(T* p, size_t n) {
        const size_t bytes = n * sizeof(T);
        if (bytes < block_pool::kMinPooledBytes) {
            ::operator delete(p);
            return;
        }
        block_pool::give(p, bytes);
    }
    template <class U>
    bool operator==(const PooledAllocator<U>&) const {
        return true;
    }
};

}  // namespace mien
