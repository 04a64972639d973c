"""Runs the headless Blender suite, in Blender or in a Python that has bpy (Blender as a module):
    blender -b --factory-startup --python-exit-code 1 --python run.py [-- PYTEST ARGS]
    PYTHON run.py [PYTEST ARGS]            (bpy's Python: conftest.py imports bpy first)
e.g. -k insert. With $MIEN_HEADLESS_SUMMARY set, one line "Blender VERSION: P passed, F failed,
E errors" is written there (tools/test.sh prints them per Blender version)."""
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
sys.path.insert(0, os.path.join(ROOT, "addon"))
sys.path.insert(0, HERE)

import bpy  # noqa: E402,F401  (first, before pytest imports anything that imports gpu or mathutils)
import pytest  # noqa: E402  (Debian's python3-pytest inside Debian's Blender; the venv's on bpy)


class Count:
    def __init__(self):
        self.passed = self.failed = self.errors = 0

    def pytest_runtest_logreport(self, report):
        if report.when == "call":
            if report.passed:
                self.passed += 1
            elif report.failed:
                self.failed += 1
        elif report.failed:  # setup or teardown
            self.errors += 1

    def pytest_collectreport(self, report):
        if report.failed:
            self.errors += 1


if bpy.app.binary_path:
    args = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
else:
    args = sys.argv[1:]
count = Count()
rc = pytest.main([HERE, "-p", "no:cacheprovider", "-q", "-rA"] + args, plugins=[count])
summary = os.environ.get("MIEN_HEADLESS_SUMMARY")
if summary:
    kind = "Blender" if bpy.app.binary_path else "bpy"
    with open(summary, "w") as f:
        f.write("%s %s: %d passed, %d failed, %d errors\n"
                % (kind, bpy.app.version_string, count.passed, count.failed, count.errors))
sys.stdout.flush()
if bpy.app.binary_path:
    sys.exit(int(rc))
os._exit(int(rc))  # bpy's exit handlers would print Blender's leak report on stderr
