#!/usr/bin/env bash
# The Mien demo, from a fresh clone: bash tools/demo.sh
#
# Installs what is missing (tools/install-deps.sh), builds libmien, mien-check and the add-on,
# installs the add-on into Blender's user add-on folder (so `blender --addons mien` enables it
# afterwards), then runs examples/demo/demo.py in Blender in the background: a procedural head
# with the ARKit shape keys, an example requirement set posed, expressions laid on a timeline
# (default and random actions), the result checked, and the outputs written to
#   build/demo/   (or $MIEN_DEMO_OUT)
#     mien_demo.blend         the scene, to open in Blender (Mien's state is saved in it)
#     check_report.json/.txt  the check of the animation against the posed requirements
#     mien-check.json/.txt    the same .blend checked by the pipeline command mien-check
#     face_smile.png          a rendered frame, mid-smile (Cycles on the CPU)
#     curves.png              the shape-key curves with their feasible bands
#     demo_summary.json       what was done, with timings
# Safe to run again: the build is reused and the outputs are replaced.
#   MIEN_BUILD_DIR  build folder (default build/);  MIEN_DEMO_OUT  output folder
#   BLENDER_USER_SCRIPTS  where Blender's user add-ons are (Blender's own variable: the add-on is
#                   installed there instead of ~/.config/blender/VERSION/scripts)
#   MIEN_BLENDER    the Blender to run (default: blender on PATH, Debian's); a bpy build through
#                   its launcher, e.g. MIEN_BLENDER=build/bpy/bpy53/blender (tools/install-bpy.sh)
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
out="${MIEN_DEMO_OUT:-$MIEN_BUILD_DIR/demo}"
blender="${MIEN_BLENDER:-blender}"
start=$(mien_now)

mien_deps

mien_log "build ($MIEN_BUILD_DIR)"
if [ -f "$MIEN_BUILD_DIR/CMakeCache.txt" ]; then
  mien_configure "$MIEN_BUILD_DIR"            # keep the folder's own settings
else
  mien_configure "$MIEN_BUILD_DIR" -DCMAKE_BUILD_TYPE=RelWithDebInfo
fi
targets=(mien mien-addon mien-addon-zip)
if cmake --build "$MIEN_BUILD_DIR" --target help | grep -q '^mien-check:'; then
  targets+=(mien-check)
fi
mien_build "$MIEN_BUILD_DIR" "${targets[@]}"

mien_log "install the add-on into Blender ($blender)"
# what the install-blender-addon target does, with the chosen Blender
"$blender" -b --factory-startup --python-exit-code 1 --python "$MIEN_ROOT/tools/install_blender_addon.py" \
  -- "$MIEN_BUILD_DIR/stage/share/mien/addon/mien"

mien_log "demo scene (examples/demo/demo.py) -> $out"
mkdir -p "$out"
( cd "$out" && rm -f mien_demo.blend mien_demo.blend1 check_report.json check_report.txt \
    mien-check.json mien-check.txt face_smile.png curves.png demo_summary.json )
"$blender" -b --factory-startup --python-exit-code 1 \
  --python "$MIEN_ROOT/examples/demo/demo.py" -- --out "$out" --repo "$MIEN_ROOT"

mien_check="$MIEN_BUILD_DIR/native/tools/mien-check"
if [ -x "$mien_check" ]; then
  # The pipeline command on the saved scene, with the expression library for repertoire.toml's
  # expression-scope requirement.
  mien_log "mien-check on the saved scene (exit 0: every requirement holds)"
  "$mien_check" "$out/mien_demo.blend" --blender "$blender" \
    -r "$MIEN_ROOT/examples/requirements/arkit-physical.toml" \
    -r "$MIEN_ROOT/examples/requirements/storyboard.toml" \
    -r "$MIEN_ROOT/examples/requirements/repertoire.toml" --expressions "$MIEN_ROOT/expressions" \
    --json "$out/mien-check.json" | tee "$out/mien-check.txt"
fi

missing=()
for f in mien_demo.blend check_report.json check_report.txt face_smile.png curves.png demo_summary.json; do
  [ -s "$out/$f" ] || missing+=("$f")
done
if [ ${#missing[@]} -ne 0 ]; then
  echo "mien: the demo did not write: ${missing[*]}" >&2
  exit 1
fi
mien_log "done in $(mien_elapsed "$start"); outputs in $out"
ls -l "$out"
