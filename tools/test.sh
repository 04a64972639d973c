#!/usr/bin/env bash
# Every Mien test, from a fresh clone: bash tools/test.sh
#
#  1. installs the Debian packages that are missing (tools/install-deps.sh; needs root then)
#  2. a sanitizer build (AddressSanitizer + UndefinedBehaviorSanitizer) of the engine in
#     build-asan/ and its native tests, through ctest
#  3. the main build in build/ (engine, mien-check, native tests and benchmarks, the add-on)
#     and every suite through ctest: native tests, headless Blender tests (on Debian's Blender
#     and on each bpy of tests/bpy/versions.txt), real-window tests under Xvfb, and the release
#     builds (tools/build-release.sh: zig cross builds for Linux, Windows and macOS) with their
#     packaging checks, the Windows tests under wine and the extension zips; then how many
#     headless tests passed per Blender version.
# Safe to run again: each build folder is reused and only what changed is rebuilt.
#   MIEN_BUILD_DIR, MIEN_ASAN_BUILD_DIR  build folders (default build/ and build-asan/)
#   MIEN_JOBS                            parallel jobs for building and for ctest (default: cores)
#   MIEN_SKIP_ASAN=1                     skip step 2 (quick local runs; CI never sets it)
# Exit status: 0 when every test of both runs passed and the main build printed no compiler
# warning (3 when the tests passed but there were warnings).
set -uo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
MIEN_ASAN_BUILD_DIR="${MIEN_ASAN_BUILD_DIR:-$MIEN_ROOT/build-asan}"
start=$(mien_now)

mien_deps || exit 1

asan_rc=0
if [ "${MIEN_SKIP_ASAN:-0}" != 1 ]; then
  mien_log "sanitizer build ($MIEN_ASAN_BUILD_DIR): -DMIEN_SANITIZE=ON"
  t=$(mien_now)
  # -O1 -g1: the sanitizers' usual optimisation level, with line tables for the reports, and a
  # lighter compile than -O2 -g (the sanitizer build is the longest step of a CI run).
  if mien_configure "$MIEN_ASAN_BUILD_DIR" -DMIEN_SANITIZE=ON -DCMAKE_BUILD_TYPE=RelWithDebInfo \
       "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O1 -g1" \
       -DMIEN_BUILD_BENCHMARKS=OFF -DMIEN_BUILD_BLENDER_TESTS=OFF -DMIEN_BUILD_FUZZERS=OFF &&
     mien_build "$MIEN_ASAN_BUILD_DIR"; then
    echo "sanitizer build: $(mien_elapsed "$t")"
    mien_log "native tests under ASan + UBSan"
    t=$(mien_now)
    ASAN_OPTIONS="detect_leaks=1:halt_on_error=1:detect_stack_use_after_return=1" \
    UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1" \
      ctest --test-dir "$MIEN_ASAN_BUILD_DIR" -L native --output-on-failure \
            --no-tests=error -j "$MIEN_JOBS" || asan_rc=$?
    echo "sanitizer tests: $(mien_elapsed "$t"), exit $asan_rc"
  else
    asan_rc=1
    echo "mien: the sanitizer build failed" >&2
  fi
fi

mien_log "main build ($MIEN_BUILD_DIR)"
t=$(mien_now)
if ! mien_configure "$MIEN_BUILD_DIR" -DCMAKE_BUILD_TYPE=RelWithDebInfo; then
  exit 1
fi
mien_build "$MIEN_BUILD_DIR" 2>&1 | tee "$MIEN_BUILD_DIR/build.log"
if [ "${PIPESTATUS[0]}" != 0 ]; then
  echo "mien: the main build failed" >&2
  exit 1
fi
echo "main build: $(mien_elapsed "$t")"
# Warnings are on (-Wall -Wextra and more) and must stay clean. Only what was compiled in this
# run is seen, which on CI's fresh clone is everything.
warnings=$(grep -c 'warning:' "$MIEN_BUILD_DIR/build.log" || true)
if [ "$warnings" != 0 ]; then
  echo "mien: $warnings compiler warning(s) in the main build (see above); failing after the tests" >&2
fi

if [ "$asan_rc" != 0 ]; then
  echo "mien: the sanitizer run FAILED (exit $asan_rc, output above); running the main suites anyway" >&2
fi
mien_log "all suites (ctest in $MIEN_BUILD_DIR); total so far $(mien_elapsed "$start")"
rc=0
scratch="$MIEN_BUILD_DIR/tests/scratch"
rm -f "$scratch"/headless*/summary.txt
ctest --test-dir "$MIEN_BUILD_DIR" --output-on-failure --no-tests=error -j "$MIEN_JOBS" || rc=$?
# The headless suite per Blender version (tests/blender/run.py writes each line).
mien_log "headless Blender tests per version"
for d in "$scratch/headless" $(awk '/^bpy/ { print "'"$scratch"'/headless-" $1 }' "$MIEN_ROOT/tests/bpy/versions.txt"); do
  if [ -s "$d/summary.txt" ]; then
    cat "$d/summary.txt"
  else
    echo "${d##*/}: did not run (see its ctest output above)"
  fi
done
[ "$rc" = 0 ] && rc=$asan_rc
[ "$rc" = 0 ] && [ "$warnings" != 0 ] && rc=3
exit "$rc"
