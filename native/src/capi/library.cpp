// Library-level entry points: version, the per-thread error message, the memory kept for reuse.
#include <string>

#include "capi/handle.hpp"
#include "core/block_pool.hpp"

namespace mien {

namespace {
thread_local std::string g_last_error;
}

void set_last_error(const std::string& message) { g_last_error = message; }
void clear_last_error() { g_last_error.clear(); }

}  // namespace mien

extern "C" {

MIEN_API uint32_t mien_abi_version(void) { return MIEN_ABI_VERSION; }

MIEN_API const char* mien_version_string(void) { return MIEN_VERSION; }

MIEN_API const char* mien_last_error(void) { return mien::g_last_error.c_str(); }

MIEN_API int64_t mien_memory_kept(void) { return static_cast<int64_t>(mien::block_pool::kept_bytes()); }

MIEN_API void mien_memory_release(void) { mien::block_pool::release_all(); }

}  // extern "C"
