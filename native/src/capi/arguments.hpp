// Arguments of the C ABI converted and checked in one place each, so every entry point that
// takes one accepts and refuses the same values with the same message.
#pragma once

#include <cmath>
#include <cstdint>
#include <fmt/format.h>

#include "core/error.hpp"
#include "core/model.hpp"
#include "core/repair.hpp"
#include "mien/mien.h"

namespace mien {

// Every MIEN_BLOCK_* flag.
inline constexpr uint32_t kBlockingFlags = MIEN_BLOCK_LOCAL | MIEN_BLOCK_LEFT_TO_RIGHT | MIEN_BLOCK_KEEP_TIMING |
                                           MIEN_BLOCK_KEEP_VALUES | MIEN_BLOCK_KEEP_VIOLATIONS;

// Blocking flags given to an entry point (`what`: "blocking", "keep"): unknown ones are refused.
inline void check_blocking_flags(uint32_t flags, const char* what) {
    if (flags & ~kBlockingFlags) fail(MIEN_ERROR_INVALID_ARGUMENT, fmt::format("unknown {} flags 0x{:x}", what, flags));
}

// A blocking policy: NULL is the default (local, 24 frames); unknown flags and a window that
// is not a finite number of frames, 0 or more, are refused.
inline BlockingPolicy policy_of(const mien_blocking_policy* p) {
    BlockingPolicy policy;
    if (p) {
        policy.flags = p->flags;
        policy.window = p->window;
    }
    check_blocking_flags(policy.flags, "blocking");
    if (!(policy.window >= 0) || std::isinf(policy.window))
        fail(MIEN_ERROR_INVALID_ARGUMENT, "the local window must be a finite number of frames, 0 or more");
    return policy;
}

// A channel index of the model.
inline void check_channel(const Model& m, mien_channel_id c) {
    if (!m.valid_channel(c))
        fail(MIEN_ERROR_NOT_FOUND, fmt::format("no channel with index {} (the model has {})", c, m.channel_count()));
}

// An output array of `capacity` entries must hold `needed`.
inline void check_capacity(int32_t capacity, size_t needed, const char* what) {
    if (capacity < 0) fail(MIEN_ERROR_INVALID_ARGUMENT, "capacity is negative");
    if (static_cast<size_t>(capacity) < needed)
        fail(MIEN_ERROR_BUFFER_TOO_SMALL, fmt::format("{}: the arrays hold {} entries, {} are needed", what, capacity, needed));
}

}  // namespace mien
