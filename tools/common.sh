# Shared by tools/demo.sh and tools/test.sh: set-up and the main build. Source it; do not run it.
#   MIEN_BUILD_DIR   build folder (default: build/ in the repository)
#   MIEN_JOBS        parallel build jobs (default: the number of cores)
#   MIEN_SKIP_DEPS=1 do not run tools/install-deps.sh (the packages are known to be there)

MIEN_ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
MIEN_BUILD_DIR="${MIEN_BUILD_DIR:-$MIEN_ROOT/build}"
MIEN_JOBS="${MIEN_JOBS:-$(nproc 2>/dev/null || echo 2)}"

mien_log() { printf '\n== %s\n' "$*"; }

mien_now() { date +%s.%N; }
mien_elapsed() { awk -v a="$1" -v b="$(mien_now)" 'BEGIN { printf "%.1f s", b - a }'; }

mien_deps() {
  if [ "${MIEN_SKIP_DEPS:-0}" = 1 ]; then
    return 0
  fi
  mien_log "dependencies (tools/install-deps.sh)"
  MIEN_BUILD_DIR="$MIEN_BUILD_DIR" bash "$MIEN_ROOT/tools/install-deps.sh"
}

# mien_configure BUILD_DIR [cmake -D options...]
# Configures once; later runs only re-run CMake when the options changed (cached) or the
# folder is not a CMake build of this tree (then it is configured afresh in place).
mien_configure() {
  local dir="$1"; shift
  local cache="$dir/CMakeCache.txt"
  if [ -f "$cache" ] && ! grep -q "^CMAKE_HOME_DIRECTORY:INTERNAL=$MIEN_ROOT\$" "$cache"; then
    echo "mien: $dir was configured for another source tree; configuring it again" >&2
    rm -f "$cache"
    rm -rf "$dir/CMakeFiles"
  fi
  mkdir -p "$dir"
  cmake -S "$MIEN_ROOT" -B "$dir" -G Ninja "$@" >"$dir/configure.log" 2>&1 || {
    cat "$dir/configure.log" >&2
    echo "mien: configuring $dir failed (log above, also in $dir/configure.log)" >&2
    return 1
  }
  tail -n 1 "$dir/configure.log"
}

# mien_build BUILD_DIR [targets...]
mien_build() {
  local dir="$1"; shift
  local targets=()
  for t in "$@"; do targets+=(--target "$t"); done
  cmake --build "$dir" -j "$MIEN_JOBS" "${targets[@]}"
}
