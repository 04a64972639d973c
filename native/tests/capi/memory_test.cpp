// The memory the engine keeps of destroyed models (mien_memory_kept, mien_memory_release): a
// model loaded after another reuses its blocks and holds the same take.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "core/block_pool.hpp"  // whether this build keeps blocks (not under AddressSanitizer)
#include "mien/mien.h"

namespace {

constexpr int kKeys = 20000;

struct Loaded {
    std::vector<double> times, values;
};

// A model of one channel of kKeys keys, destroyed after its keys are read back.
Loaded load_and_destroy() {
    mien_model_options o;
    mien_model_options_default(&o);
    mien_model* m = nullptr;
    EXPECT_EQ(mien_model_create(&o, &m), MIEN_OK);
    mien_channel_id c = -1;
    EXPECT_EQ(mien_channel_add(m, "jawOpen", 0, 1, 0, &c), MIEN_OK);
    std::vector<double> t(kKeys), v(kKeys);
    for (int j = 0; j < kKeys; ++j) {
        t[static_cast<size_t>(j)] = 2.0 * j;
        v[static_cast<size_t>(j)] = 0.5 + 0.4 * std::sin(0.05 * j);
    }
    std::vector<mien_cp_id> ids(kKeys);
    EXPECT_EQ(mien_channel_set_cps(m, c, t.data(), v.data(), kKeys, ids.data()), MIEN_OK) << mien_last_error();
    Loaded out{std::vector<double>(kKeys), std::vector<double>(kKeys)};
    EXPECT_EQ(mien_channel_get_cps(m, c, ids.data(), out.times.data(), out.values.data(), kKeys), MIEN_OK);
    mien_model_destroy(m);
    return out;
}

TEST(Memory, ADestroyedModelsBlocksServeTheNextModelUntilReleased) {
    mien_memory_release();
    EXPECT_EQ(mien_memory_kept(), 0);
    const Loaded first = load_and_destroy();
    const int64_t kept = mien_memory_kept();
    if (mien::block_pool::keeps_blocks()) EXPECT_GT(kept, 100 * 1024);  // the variables', CPs' and constraints' blocks
    else EXPECT_EQ(kept, 0);
    const Loaded second = load_and_destroy();  // takes the kept blocks, then gives them back
    EXPECT_EQ(mien_memory_kept(), kept);
    EXPECT_EQ(first.times, second.times);
    EXPECT_EQ(first.values, second.values);
    mien_memory_release();
    EXPECT_EQ(mien_memory_kept(), 0);
}

}  // namespace
