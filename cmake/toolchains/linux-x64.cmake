# Linux x86-64 on Blender's glibc baseline (2.28): libc++ and libunwind linked in statically.
set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR x86_64)
set(MIEN_ZIG_TARGET x86_64-linux-gnu.2.28)
include(${CMAKE_CURRENT_LIST_DIR}/zig.cmake)
# zig's prebuilt libc++ carries debug information (25 of the library's 32 MB): what ships
# drops it, the dynamic symbol table stays.
set(CMAKE_SHARED_LINKER_FLAGS_INIT "-Wl,--strip-debug")
set(CMAKE_EXE_LINKER_FLAGS_INIT "-Wl,--strip-debug")
