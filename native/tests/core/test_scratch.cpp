// The per-thread buffer pool hands out its largest buffer, whatever order they came back in.
#include <gtest/gtest.h>

#include <thread>

#include "core/scratch.hpp"

namespace {

struct Buffer {
    std::vector<int> data;
    size_t capacity() const { return data.capacity(); }
};

std::unique_ptr<Buffer> buffer_of(size_t n) {
    auto b = std::make_unique<Buffer>();
    b->data.reserve(n);
    return b;
}

}  // namespace

TEST(ScratchPool, TheLargestBufferIsHandedOutFirstWhateverOrderTheyCameBackIn) {
    std::thread([] {  // a thread of its own: a pool of its own
        using Pool = mien::ScratchPool<Buffer>;
        Pool::release(buffer_of(1000));
        Pool::release(buffer_of(10));  // released last: the old pool handed this one out
        Pool::release(buffer_of(100));
        EXPECT_GE(Pool::acquire()->capacity(), 1000u);
        EXPECT_GE(Pool::acquire()->capacity(), 100u);
        EXPECT_GE(Pool::acquire()->capacity(), 10u);
        EXPECT_EQ(Pool::acquire()->capacity(), 0u);  // empty: a new one
    }).join();
}

TEST(ScratchPool, AFullPoolKeepsItsLargestBuffers) {
    std::thread([] {
        using Pool = mien::ScratchPool<Buffer>;
        for (size_t n = 1; n <= 20; ++n) Pool::release(buffer_of(n * 100));
        Pool::release(buffer_of(50));  // smaller than every kept one: dropped
        std::vector<size_t> got;
        for (auto p = Pool::acquire(); p->capacity() > 0; p = Pool::acquire()) got.push_back(p->capacity());
        ASSERT_EQ(got.size(), 8u);
        EXPECT_GE(got.front(), 2000u);
        EXPECT_GE(got.back(), 1300u);
        EXPECT_LT(got.back(), 1400u);
    }).join();
}
