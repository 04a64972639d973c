#!/usr/bin/env bash
# The pipeline tests' Python packages, from PyPI, into a venv: BUILD_DIR/pipeline-venv.
#   pyblish-base  the publishing framework the Pyblish validator plugs into (pure Python)
#   junitparser   a JUnit XML reader, to read mien-check's --junit reports as CI tools do
# Safe to run again: nothing is fetched when the pinned versions are present.
set -euo pipefail
build="${1:?usage: install_deps.sh BUILD_DIR}"
venv="$build/pipeline-venv"
requirements=(pyblish-base==1.8.12 junitparser==5.0.3)
if [ -x "$venv/bin/python" ] && "$venv/bin/python" -m pip show --quiet pyblish-base junitparser >/dev/null 2>&1 &&
   "$venv/bin/python" - "${requirements[@]}" <<'PY'
import sys
from importlib.metadata import version
sys.exit(any(version(r.split("==")[0]) != r.split("==")[1] for r in sys.argv[1:]))
PY
then
  echo "install-pipeline-deps: ${requirements[*]} present in $venv"
  exit 0
fi
echo "install-pipeline-deps: installing ${requirements[*]} into $venv"
mkdir -p "$build"
/usr/bin/python3 -m venv "$venv"
"$venv/bin/python" -m pip install --quiet --disable-pip-version-check "${requirements[@]}"
