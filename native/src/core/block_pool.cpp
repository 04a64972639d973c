#include "core/block_pool.hpp"

#include <algorithm>
#include <mutex>
#include <vector>

namespace mien::block_pool {

namespace {

#if defined(__SANITIZE_ADDRESS__)
constexpr bool kKeeps = false;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
constexpr bool kKeeps = false;
#else
constexpr bool kKeeps = true;
#endif
#else
constexpr bool kKeeps = true;
#endif

struct Shelf {
    size_t bytes;
    std::vector<void*> blocks;
};

struct Pool {
    std::mutex mutex;
    std::vector<Shelf> shelves;  // one per block size: a handful (the chunked arrays' element sizes)
    size_t kept = 0;
};

// Never destroyed: a model freed during static destruction still finds it, and the blocks it
// keeps stay reachable (no leak to report).
Pool& pool() {
    static Pool* const p = new Pool;
    return *p;
}

}  // namespace

void* take(size_t bytes) {
    if (kKeeps) {
        Pool& p = pool();
        std::lock_guard lock(p.mutex);
        for (Shelf& shelf : p.shelves)
            if (shelf.bytes == bytes && !shelf.blocks.empty()) {
                void* block = shelf.blocks.back();
                shelf.blocks.pop_back();
                p.kept -= bytes;
                return block;
            }
    }
    return ::operator new(bytes);
}

void give(void* block, size_t bytes) {
    if (block == nullptr) return;
    if (kKeeps) {
        Pool& p = pool();
        std::lock_guard lock(p.mutex);
        if (p.kept + bytes <= kKeptBytes) {
            try {
                auto shelf = std::find_if(p.shelves.begin(), p.shelves.end(), [&](const Shelf& s) { return s.bytes == bytes; });
                if (shelf == p.shelves.end()) shelf = p.shelves.insert(p.shelves.end(), Shelf{bytes, {}});
                shelf->blocks.push_back(block);
                p.kept += bytes;
                return;
            } catch (const std::bad_alloc&) {
                // no room to note it: freed below
            }
        }
    }
    ::operator delete(block);
}

size_t kept_bytes() {
    Pool& p = pool();
    std::lock_guard lock(p.mutex);
    return p.kept;
}

void release_all() {
    Pool& p = pool();
    std::lock_guard lock(p.mutex);
    for (Shelf& shelf : p.shelves)
        for (void* block : shelf.blocks) ::operator delete(block);
    p.shelves.clear();
    p.kept = 0;
}

bool keeps_blocks() { return kKeeps; }

}  // namespace mien::block_pool
