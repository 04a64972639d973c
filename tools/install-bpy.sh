#!/usr/bin/env bash
# Installs the bpy builds of tests/bpy/versions.txt (Blender as a Python module, from PyPI),
# each into its own virtual environment BUILD/bpy/LABEL/venv with pytest and matplotlib (the
# demo's plot), and writes BUILD/bpy/LABEL/blender, a stand-in for Blender's executable
# (tools/bpy_blender.py run by that environment's Python).
#   bash tools/install-bpy.sh [BUILD]      (default: $MIEN_BUILD_DIR, else build/)
# Called by tools/install-deps.sh. Cached: an environment that finished installing is marked
# (BUILD/bpy/LABEL/installed holds what it was made from) and not touched again, so a second
# run installs nothing and needs no network. Each bpy wheel needs exactly one CPython minor
# version: it is taken from pyenv (pyenv root/versions/X.Y.*) or pythonX.Y on PATH. When one
# cannot be installed this says why and goes on with the others; ctest then registers a
# failing test in its place (tests/CMakeLists.txt), so a missing bpy never passes silently.
# Exit status: 0 when all are installed, 1 when any is missing.
set -uo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD="$(mkdir -p "${1:-${MIEN_BUILD_DIR:-$ROOT/build}}" && cd "${1:-${MIEN_BUILD_DIR:-$ROOT/build}}" && pwd)"
VERSIONS="$ROOT/tests/bpy/versions.txt"
EXTRA=(pytest matplotlib)

find_python() {  # X.Y -> path of a CPython X.Y interpreter, or nothing
  local want="$1" py
  if command -v pyenv >/dev/null 2>&1; then
    for py in $(ls -d "$(pyenv root)/versions/$want".* 2>/dev/null | sort -V -r); do
      [ -x "$py/bin/python$want" ] && { echo "$py/bin/python$want"; return; }
    done
  fi
  py="$(command -v "python$want" 2>/dev/null)" && [ -n "$py" ] && echo "$py"
}

failed=0
while read -r label version python; do
  case "$label" in ''|'#'*) continue ;; esac
  dir="$BUILD/bpy/$label"
  spec="bpy==$version ${EXTRA[*]} python$python"
  if [ -f "$dir/installed" ] && [ "$(head -1 "$dir/installed")" = "$spec" ] && [ -x "$dir/venv/bin/python" ]; then
    echo "install-bpy: $label: bpy $version present ($dir)"
    continue
  fi
  py="$(find_python "$python")"
  if [ -z "$py" ]; then
    echo "install-bpy: $label: NOT INSTALLED: bpy $version needs CPython $python, and there is none" \
         "(pyenv install $python.x, or python$python on PATH)" >&2
    failed=1
    continue
  fi
  echo "install-bpy: $label: installing bpy $version with $py ($("$py" -V 2>&1)) into $dir/venv"
  start=$(date +%s)
  rm -rf "$dir"
  mkdir -p "$dir"
  # --no-compile: the wheel's thousands of bundled scripts would be byte-compiled at install
  # (a third of the install time); Python compiles the few that are imported on first use.
  if ! { "$py" -m venv "$dir/venv" &&
         "$dir/venv/bin/python" -m pip install -q --no-compile "bpy==$version" "${EXTRA[@]}"; } \
       >"$dir/install.log" 2>&1; then
    tail -n 20 "$dir/install.log" >&2
    echo "install-bpy: $label: NOT INSTALLED: pip failed (log: $dir/install.log)" >&2
    failed=1
    continue
  fi
  if ! got="$("$dir/venv/bin/python" -c 'import bpy; print(bpy.app.version_string)' 2>>"$dir/install.log")"; then
    echo "install-bpy: $label: NOT INSTALLED: bpy $version does not import (log: $dir/install.log)" >&2
    failed=1
    continue
  fi
  cat >"$dir/blender" <<EOF
#!/bin/sh
# Blender $version as a module, behind Blender's command line (tools/bpy_blender.py).
exec "$dir/venv/bin/python" "$ROOT/tools/bpy_blender.py" "\$@"
EOF
  chmod +x "$dir/blender"
  printf '%s\n%s\n' "$spec" "$got" >"$dir/installed"
  echo "install-bpy: $label: bpy $got installed in $(( $(date +%s) - start )) s, $(du -sh "$dir" | cut -f1)"
done <"$VERSIONS"
exit "$failed"
