// The block pool: a freed model's full blocks serve the next model as they are, within the
// bound on what is kept; under AddressSanitizer nothing is kept.
#include <gtest/gtest.h>

#include <cstdint>
#include <optional>
#include <vector>

#include "core/block_pool.hpp"
#include "core/chunked_array.hpp"

namespace {

using mien::ChunkedArray;
namespace block_pool = mien::block_pool;

struct Item {
    int64_t a = 0;
    double b = 0;
};

// Each test starts from an empty pool: the tests before it in the same process (one process
// runs them all on some platforms) leave their models' blocks there.
constexpr unsigned kShift = 11;
using Array = ChunkedArray<Item, kShift>;
constexpr size_t kBlockBytes = (size_t{1} << kShift) * sizeof(Item);

void fill(Array& a, size_t n) {
    for (size_t i = 0; i < n; ++i) a.push_back({static_cast<int64_t>(i), 0.5 * static_cast<double>(i)});
}

TEST(BlockPool, AFreedArraysFullBlocksServeTheNextArray) {
    static_assert(kBlockBytes >= block_pool::kMinPooledBytes);
    block_pool::release_all();
    const size_t before = block_pool::kept_bytes();
    ASSERT_EQ(before, 0u);
    std::optional<Array> first(std::in_place);
    fill(*first, 4 * Array::kBlock);
    const Item* second_block = &(*first)[Array::kBlock];
    first.reset();
    if (!block_pool::keeps_blocks()) {
        EXPECT_EQ(block_pool::kept_bytes(), before);
        return;
    }
    // Blocks 1-3 were allocated whole; block 0 grew like a vector, its last size kept too.
    EXPECT_EQ(block_pool::kept_bytes(), before + 4 * kBlockBytes);
    Array next;
    fill(next, 4 * Array::kBlock);
    EXPECT_EQ(block_pool::kept_bytes(), before);
    bool reused = false;
    for (size_t b = 1; b < 4; ++b) reused = reused || &next[b * Array::kBlock] == second_block;
    EXPECT_TRUE(reused);
    for (size_t i = 0; i < next.size(); ++i) ASSERT_EQ(next[i].a, static_cast<int64_t>(i));
}

TEST(BlockPool, KeepsNoMoreThanItsBound) {
    constexpr size_t kBytes = size_t{3} << 20;
    block_pool::release_all();
    const size_t before = block_pool::kept_bytes();
    ASSERT_EQ(before, 0u);
    std::vector<void*> blocks;
    for (size_t kept = 0; kept <= block_pool::kKeptBytes + 4 * kBytes; kept += kBytes) blocks.push_back(block_pool::take(kBytes));
    for (void* b : blocks) block_pool::give(b, kBytes);  // the ones beyond the bound are freed
    const size_t kept = block_pool::kept_bytes();
    EXPECT_LE(kept, block_pool::kKeptBytes);
    if (block_pool::keeps_blocks()) EXPECT_GT(kept + kBytes, block_pool::kKeptBytes);
    else EXPECT_EQ(kept, before);
    for (size_t n = (kept - before) / kBytes; n > 0; --n) ::operator delete(block_pool::take(kBytes));
    EXPECT_EQ(block_pool::kept_bytes(), before);
}

}  // namespace
