// Reusable per-thread buffers for short-lived stores and work lists. A drag creates a store and
// a propagator per mouse move; with buffers sized to the whole model, allocating and clearing
// them would cost time proportional to the animation's length. Taken from a pool and
// invalidated by bumping an epoch instead, they cost only what is touched.
//
// The pool hands out its largest buffer (T::capacity()): a small one released last (a small
// model's, freed after a large one was built) would otherwise be grown to the large model's
// size again at its next drag, page by page.
#pragma once

#include <algorithm>
#include <memory>
#include <vector>

namespace mien {

template <typename T>
class ScratchPool {
public:
    static std::unique_ptr<T> acquire() {
        Pool* pool = free_list();
        if (!pool || pool->items.empty()) return std::make_unique<T>();
        std::unique_ptr<T> p = std::move(pool->items.back());
        pool->items.pop_back();
        return p;
    }
    static void release(std::unique_ptr<T> p) {
        Pool* pool = free_list();
        if (!p || !pool) return;
        auto& items = pool->items;  // ascending by capacity: the largest at the back
        if (items.size() == kKept) {
            if (items.front()->capacity() >= p->capacity()) return;
            items.erase(items.begin());  // the smallest makes room
        }
        auto at = std::upper_bound(items.begin(), items.end(), p->capacity(),
                                   [](size_t capacity, const std::unique_ptr<T>& item) { return capacity < item->capacity(); });
        items.insert(at, std::move(p));
    }

private:
    static constexpr size_t kKept = 8;
    struct Pool {
        std::vector<std::unique_ptr<T>> items;
        ~Pool() { gone() = true; }
    };
    // A model destroyed after its thread's pools (at process exit, from a static) frees its
    // buffers itself. The flag is trivially destructible, so it can still be read then.
    static bool& gone() {
        thread_local bool flag = false;
        return flag;
    }
    static Pool* free_list() {
        if (gone()) return nullptr;
        thread_local Pool pool;
        return &pool;
    }
};

}  // namespace mien
