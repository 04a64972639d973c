"""mien-check's two checkers of .csv takes give identical results: the one on columns (the
default) and the engine's model (--checker engine).

Every mien-check run of the .csv command tests (CsvTests, RobustTests and the bad-input test of
test_mien_check.py: the real captures, takes made there with gaps, drift, sub-frame times and
bytes that are not UTF-8, every requirement file they write) is made twice, once with each
checker, and the two must agree in exit status, printed summary, messages and JSON report, byte
for byte. Then every example requirement file on both real captures at two frame rates.
Then local requirements (their CPs named by frame, seconds and milliseconds, beside templates,
across tracking gaps, between rows and at half a frame) on both captures. The runs on columns
must really have been on columns (--timings says so) except for requirement files with errors,
which the engine's model reports.

Run by ctest (see check_tests.cmake) as `python3 test_column_check.py`; the environment of
test_mien_check.py. Standard library only.
"""
import glob
import os
import re
import sys
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import test_mien_check as commands  # noqa: E402

TIMING = re.compile(r"^mien-check: (?: +[0-9.]+ s  |Blender started ).*\n?", re.M)
ON_COLUMNS = "checked on columns"
ON_MODEL = "checking on the engine's model"


class Runs:
    """What the runs of both checkers showed."""
    both = 0        # runs compared
    columns = 0     # of those, .csv takes checked on columns
    fallbacks = []  # why the others were checked on the engine's model


original_run = commands.run


def run_both(*args, env=None):
    """One mien-check run as the test asked, on columns, after the same run with --checker
    engine; fails unless both agree. Returns the run on columns."""
    args = list(args)
    json_path = args[args.index("--json") + 1] if "--json" in args else None
    engine = original_run(*args, "--checker", "engine", env=env)
    engine_report = read(json_path) if json_path else None
    timed = "--timings" in args
    rc, stdout, stderr = original_run(*args, *([] if timed else ["--timings"]), env=env)
    columns_report = read(json_path) if json_path else None
    what = " ".join(str(a) for a in args)
    assert (rc, stdout) == engine[:2], "the checkers differ on %s:\n%r\n%r" % (what, (rc, stdout), engine[:2])
    if not timed:
        messages = TIMING.sub("", stderr)
        assert messages == engine[2], "the checkers' messages differ on %s:\n%s\n%s" % (what, messages, engine[2])
    assert columns_report == engine_report, "the checkers' reports differ on %s" % what
    Runs.both += 1
    Runs.columns += stderr.count(ON_COLUMNS)
    Runs.fallbacks += [(line, rc) for line in stderr.splitlines() if ON_MODEL in line]
    return rc, stdout, TIMING.sub("", stderr) if not timed else stderr


def read(path):
    if not os.path.exists(path):
        return None
    with open(path, "rb") as f:
        return f.read()


class CsvTests(commands.CsvTests):
    pass


class RobustTests(commands.RobustTests):
    pass


class BadInputTests(commands.Scratch):
    test_every_kind_of_bad_input_exits_2_with_a_message = \
        commands.BadInputTests.test_every_kind_of_bad_input_exits_2_with_a_message
    expect_bad = commands.BadInputTests.expect_bad


class ExampleRequirementTests(commands.Scratch):
    def test_every_example_file_on_both_captures(self):
        files = sorted(glob.glob(os.path.join(commands.SOURCE, "examples", "requirements", "*.toml")))
        self.assertGreaterEqual(len(files), 4)
        before = Runs.columns
        for take in ("facial", "apfel"):
            for fps in ("24", "30"):
                for reqs in files:
                    out = self.path("r.json")
                    rc, _, _ = run_both(os.path.join(commands.DATA, take + ".csv"), "-r", reqs, "--fps", fps,
                                        "--json", out)
                    self.assertEqual(rc, 1, (take, fps, reqs))
        self.assertEqual(Runs.columns - before, 2 * 2 * len(files))


# Local requirements beside templates: CPs by frame, seconds and milliseconds, on one channel
# and across channels, a name that resolves through the rig map, rates over a tracking gap
# (apfel), a time between two rows and one on a half frame (the nearer key, or the earlier).
LOCAL_REQUIREMENTS = """set = "local"
source = "animator"

[[requirement]]
name = "jaw held"
scope = "local"
cps = { A = "jawOpen@100", B = "JawOpen@200", C = "jawOpen@1000" }
constraints = ["B.v - A.v in [-0.01, 0.01]", "C.v - A.v in [-0.2, 0.2]"]

[[requirement]]
name = "smile before the jaw"
scope = "local"
cps = { S = "mouthSmileLeft@3s", J = "jawOpen@100" }
constraints = ["J.t - S.t in [0, 5]", "(J.v - S.v) / (J.t - S.t) in [-0.001, 0.001]"]

[[requirement]]
name = "brow between rows"
scope = "local"
cps = { A = "browInnerUp@1500ms", B = "browInnerUp@47.7", C = "eyeBlinkLeft@399.445" }
constraints = ["B.v - A.v in [0, 0.01]", "C.v in [0, 0.1]"]

[[requirement]]
name = "across the take"
scope = "local"
cps = { A = "eyeBlinkRight@10s", B = "eyeBlinkRight@50s" }
constraint = "(B.v - A.v) / (B.t - A.t) in [-0.0001, 0.0001]"

[[requirement]]
name = "jaw speed"
scope = "channel"
channel = "jawOpen"
constraint = "(v1 - v0) / (t1 - t0) in [-0.1, 0.1]"
"""


class LocalRequirementTests(commands.Scratch):
    def test_local_requirements_on_columns(self):
        reqs = self.write("local.toml", LOCAL_REQUIREMENTS)
        before = Runs.columns
        found = 0
        for take in ("facial", "apfel"):
            for fps in ("24", "30"):
                out = self.path("r.json")
                rc, _, _ = run_both(os.path.join(commands.DATA, take + ".csv"), "-r", reqs, "--fps", fps, "--json", out)
                self.assertEqual(rc, 1, (take, fps))
                with open(out, encoding="utf-8") as f:
                    report = commands.json.load(f)
                local = [v for v in report["inputs"][0]["violations"] if v.get("scope") == "local"]
                found += len(local)
                counts = {r["name"]: r["constraints"] for r in report["inputs"][0]["requirements"]}
                self.assertEqual((counts["jaw held"], counts["brow between rows"], counts["across the take"]), (2, 2, 1))
        self.assertGreater(found, 4)  # the limits are tight: local records are compared, not only counts
        self.assertEqual(Runs.columns - before, 4)


def main():
    commands.run = run_both
    suite = unittest.TestSuite()
    loader = unittest.defaultTestLoader
    for case in (CsvTests, RobustTests, BadInputTests, ExampleRequirementTests, LocalRequirementTests):
        suite.addTests(loader.loadTestsFromTestCase(case))
    result = unittest.TextTestRunner(verbosity=2).run(suite)
    print("%d runs compared, %d .csv takes checked on columns; on the engine's model:" % (Runs.both, Runs.columns))
    for line, rc in Runs.fallbacks:
        print("  exit %d: %s" % (rc, line))
    ok = result.wasSuccessful()
    # Only requirement files with errors (which the engine's model reports) may send a take to
    # the engine's model.
    if any(rc != 2 for line, rc in Runs.fallbacks):
        print("a take went to the engine's model for another reason")
        ok = False
    if Runs.columns < 40:
        print("too few runs on columns")
        ok = False
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
