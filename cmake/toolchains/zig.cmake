# Shared part of the cross toolchains: zig's bundled clang, libc++ and C libraries build for
# every platform Blender ships on from this one machine. Included by the per-platform files,
# which set MIEN_ZIG_TARGET, CMAKE_SYSTEM_NAME and CMAKE_SYSTEM_PROCESSOR first.
#   -DMIEN_ZIG=/path/to/zig    the zig executable (tools/build-release.sh installs one)
#   -DMIEN_ZIG_HOME=DIR        where the tool scripts go (default: zig's folder)
#   -DMIEN_ZIG_CACHE=DIR       zig's cache of compiled runtimes (default: MIEN_ZIG_HOME/cache)

if(NOT MIEN_ZIG AND DEFINED ENV{MIEN_ZIG})
  set(MIEN_ZIG "$ENV{MIEN_ZIG}")
endif()
if(NOT MIEN_ZIG OR NOT EXISTS "${MIEN_ZIG}")
  message(FATAL_ERROR "zig not found: pass -DMIEN_ZIG=/path/to/zig (tools/build-release.sh "
                      "installs it from the ziglang package into the build folder)")
endif()
get_filename_component(_mien_zig_dir "${MIEN_ZIG}" DIRECTORY)
if(NOT MIEN_ZIG_HOME AND DEFINED ENV{MIEN_ZIG_HOME})
  set(MIEN_ZIG_HOME "$ENV{MIEN_ZIG_HOME}")
elseif(NOT MIEN_ZIG_HOME)
  set(MIEN_ZIG_HOME "${_mien_zig_dir}")
endif()
if(NOT MIEN_ZIG_CACHE AND DEFINED ENV{MIEN_ZIG_CACHE})
  set(MIEN_ZIG_CACHE "$ENV{MIEN_ZIG_CACHE}")
elseif(NOT MIEN_ZIG_CACHE)
  set(MIEN_ZIG_CACHE "${MIEN_ZIG_HOME}/cache")
endif()
# try_compile projects run this file again and must see the same zig.
set(ENV{MIEN_ZIG} "${MIEN_ZIG}")
set(ENV{MIEN_ZIG_HOME} "${MIEN_ZIG_HOME}")
set(ENV{MIEN_ZIG_CACHE} "${MIEN_ZIG_CACHE}")

# CMake wants one executable per tool; zig takes the tool as its first argument, so each tool
# is a small script, one set per target. zig compiles the C and C++ runtimes of each target
# once, into its cache (MIEN_ZIG_CACHE).
# zig builds those runtimes once per optimisation mode, and CMake's compiler checks pass no -O
# (zig's Debug mode, which adds UBSan's runtime too): every command starts at -O2, so the
# checks and the build share one runtime; the build's own -O flags come later and win.
set(_mien_wrappers "${MIEN_ZIG_HOME}/wrappers/${MIEN_ZIG_TARGET}")
foreach(_tool cc c++ ar ranlib)
  set(_script "${_mien_wrappers}/zig-${_tool}")
  if(_tool STREQUAL "cc" OR _tool STREQUAL "c++")
    set(_args "${_tool} -target ${MIEN_ZIG_TARGET} -O2")
  else()
    set(_args "${_tool}")
  endif()
  set(_text "#!/bin/sh\nexport ZIG_GLOBAL_CACHE_DIR=\"${MIEN_ZIG_CACHE}\"\nexec \"${MIEN_ZIG}\" ${_args} \"$@\"\n")
  if(EXISTS "${_script}")
    file(READ "${_script}" _old)
  else()
    set(_old "")
  endif()
  if(NOT _old STREQUAL _text)
    file(MAKE_DIRECTORY "${_mien_wrappers}")
    file(WRITE "${_script}.tmp" "${_text}")
    file(CHMOD "${_script}.tmp" PERMISSIONS OWNER_READ OWNER_WRITE OWNER_EXECUTE
         GROUP_READ GROUP_EXECUTE WORLD_READ WORLD_EXECUTE)
    file(RENAME "${_script}.tmp" "${_script}")
  endif()
endforeach()

# zig's macOS <math.h> includes <float.h> asking only for INFINITY and NAN, and libc++'s
# <float.h> is guarded: a later <cfloat> then leaves FLT_RADIX, FLT_EPSILON and the rest
# undefined (toml++ needs them). clang's own header of those macros, included first, defines
# them whatever comes after.
if(CMAKE_SYSTEM_NAME STREQUAL "Darwin")
  string(APPEND CMAKE_C_FLAGS_INIT " -include __float_float.h")
  string(APPEND CMAKE_CXX_FLAGS_INIT " -include __float_float.h")
endif()

set(CMAKE_C_COMPILER "${_mien_wrappers}/zig-cc")
set(CMAKE_CXX_COMPILER "${_mien_wrappers}/zig-c++")
set(CMAKE_AR "${_mien_wrappers}/zig-ar" CACHE FILEPATH "" FORCE)
set(CMAKE_RANLIB "${_mien_wrappers}/zig-ranlib" CACHE FILEPATH "" FORCE)

# Only zig's own headers and libraries for the target: the host's /usr/include and
# /usr/lib must never leak in. The header-only dependencies come from a folder of their own
# (cmake/PortableDeps.cmake).
set(CMAKE_FIND_ROOT_PATH "${_mien_zig_dir}/lib")
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE ONLY)

# A self-contained build: header-only dependencies, only the library, mien-check and the
# native tests.
set(MIEN_PORTABLE_BUILD ON CACHE BOOL "" FORCE)
