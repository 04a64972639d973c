#!/usr/bin/env bash
# Installs every Debian 12 package Mien needs to build, test and run its demo, then the bpy
# builds the suites also run on (tools/install-bpy.sh, from PyPI, into $MIEN_BUILD_DIR/bpy).
# Safe to run again: apt-get skips what is already there; nothing is fetched when all is present.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"

packages=(
  build-essential cmake ninja-build pkg-config git
  libgtest-dev libgmock-dev libbenchmark-dev    # native tests and benchmarks
  libtomlplusplus-dev                           # requirement and expression files
  libcli11-dev                                  # mien-check's command line
  libfmt-dev                                    # messages and reports
  nlohmann-json3-dev                            # JSON reports
  clang libclang-rt-14-dev                      # fuzzing (libFuzzer) and sanitizers
  blender                                       # the add-on's host (3.4 on Debian 12)
  xvfb xauth mesa-utils libgl1-mesa-dri         # real-window tests
  python3-pytest python3-numpy python3-matplotlib python3-kiwisolver
  python3-scipy                                 # the drag oracle's linear programs (HiGHS), tests only
  imagemagick                                   # screenshots to look at
  tesseract-ocr tesseract-ocr-eng               # real-window tests read the panel (OCR)
  python3-venv                                  # release builds: zig from PyPI (ziglang) in a venv
  googletest                                    # GoogleTest's sources, built for Windows
  llvm                                          # packaging check: llvm-readobj/-nm/-objdump (ELF, PE, Mach-O)
  wine64                                        # the Windows build's tests run under wine
  nodejs                                        # the Flamenco job type's tests (Node 18 or newer)
)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages present"
elif [ "$(id -u)" -ne 0 ]; then
  echo "install-deps: missing packages: ${missing[*]}; run as root or install them with apt-get" >&2
  exit 1
else
  echo "install-deps: installing ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

# A bpy that cannot be installed is reported here and fails its tests in ctest; the rest of
# the run goes on.
bash "$ROOT/tools/install-bpy.sh" "${MIEN_BUILD_DIR:-$ROOT/build}" || true
# The pipeline tests' packages (pyblish-base, junitparser) into a venv in the build folder;
# likewise reported here and failing their tests when they cannot be installed.
bash "$ROOT/tests/pipeline/install_deps.sh" "${MIEN_BUILD_DIR:-$ROOT/build}" || true
