#!/usr/bin/env bash
# Self-contained release builds of libmien (and mien-check, and the native tests for Windows)
# for the platforms Blender ships on, cross-compiled with zig:
#
#   bash tools/build-release.sh [PLATFORM...]      default: all four
#     linux-x64    libmien.so (glibc 2.28, no C++ runtime dependency), mien-check
#     windows-x64  mien.dll, mien-check.exe, the native GoogleTest suites, the DLL load test
#     macos-arm64  libmien.dylib (built and link-checked only)
#     macos-x64    libmien.dylib (built and link-checked only)
#
# Each platform is a CMake build in $MIEN_BUILD_DIR/release/PLATFORM (toolchain file
# cmake/toolchains/PLATFORM.cmake); its shipped files are copied into .../PLATFORM/dist/.
# zig comes from the ziglang package on PyPI, installed once into a virtual environment in
# $MIEN_BUILD_DIR/toolchains/zig (a second run installs nothing). zig compiles each target's
# C and C++ runtimes (libc++, MinGW, glibc stubs) on first use, several CPU-minutes per
# target: those are kept per user and zig version, so a fresh clone reuses them. Safe to run
# again: only what changed is rebuilt.
#   MIEN_BUILD_DIR  the development build folder these go under (default build/)
#   MIEN_JOBS       parallel compile jobs (default: cores)
#   MIEN_ZIG_CACHE  zig's cache of compiled runtimes
#                   (default ${XDG_CACHE_HOME:-~/.cache}/mien/zig-VERSION)
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"

ZIGLANG_VERSION=0.17.1
all_platforms=(linux-x64 windows-x64 macos-arm64 macos-x64)

platforms=("$@")
[ ${#platforms[@]} -eq 0 ] && platforms=("${all_platforms[@]}")
for p in "${platforms[@]}"; do
  if [ ! -f "$MIEN_ROOT/cmake/toolchains/$p.cmake" ]; then
    echo "build-release: unknown platform '$p' (known: ${all_platforms[*]})" >&2
    exit 2
  fi
done

# What each platform builds. The macOS libraries cannot run here, so nothing else is built
# for them; Windows builds its tests, which run under wine.
targets_for() {
  case "$1" in
    linux-x64) echo "mien mien-check" ;;
    windows-x64) echo "mien mien-check mien_core_tests mien_requirements_tests mien_check_tests mien_capi_tests mien_dll_load_test" ;;
    macos-*) echo "mien" ;;
  esac
}

zig_home="$MIEN_BUILD_DIR/toolchains/zig"
zig_cache="${MIEN_ZIG_CACHE:-${XDG_CACHE_HOME:-$HOME/.cache}/mien/zig-$ZIGLANG_VERSION}"
venv="$zig_home/venv"
zig_version() { "$venv/bin/python" -c 'import importlib.metadata as m; print(m.version("ziglang"))' 2>/dev/null; }
if [ "$(zig_version || true)" != "$ZIGLANG_VERSION" ]; then
  mien_log "installing ziglang $ZIGLANG_VERSION into $venv"
  started=$(mien_now)
  rm -rf "$venv"
  /usr/bin/python3 -m venv "$venv"
  "$venv/bin/python" -m pip install --quiet --disable-pip-version-check "ziglang==$ZIGLANG_VERSION"
  echo "ziglang installed: $(mien_elapsed "$started")"
fi
zig="$("$venv/bin/python" -c 'import os, ziglang; print(os.path.join(os.path.dirname(ziglang.__file__), "zig"))')"
[ -x "$zig" ] || { echo "build-release: the ziglang package has no zig executable at $zig" >&2; exit 1; }

for p in "${platforms[@]}"; do
  dir="$MIEN_BUILD_DIR/release/$p"
  mien_log "release build $p ($dir)"
  started=$(mien_now)
  # -O2 without debug information: what ships, and the lightest optimised compile.
  mien_configure "$dir" -DCMAKE_TOOLCHAIN_FILE="$MIEN_ROOT/cmake/toolchains/$p.cmake" \
    -DMIEN_ZIG="$zig" -DMIEN_ZIG_HOME="$zig_home" -DMIEN_ZIG_CACHE="$zig_cache" \
    -DCMAKE_BUILD_TYPE=Release "-DCMAKE_CXX_FLAGS_RELEASE=-O2 -DNDEBUG" \
    "-DCMAKE_C_FLAGS_RELEASE=-O2 -DNDEBUG"
  # shellcheck disable=SC2046
  mien_build "$dir" $(targets_for "$p")
  echo "release build $p: $(mien_elapsed "$started")"
done
