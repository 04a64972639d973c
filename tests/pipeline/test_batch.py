"""mien-check on batches: folders of takes, -j, one line per take and a total, the worst exit
status, --junit read back by junitparser (a JUnit reader from PyPI, as CI tools read it),
--exit-zero and --gate. On the real Live Link Face captures and on small files made here.

Run by ctest with the pipeline venv's Python (tests/pipeline/install_deps.sh):
  python test_batch.py
Needs MIEN_CHECK, MIEN_SOURCE_DIR, MIEN_SHARED_DIR.
"""
import json
import os
import shutil
import subprocess
import sys
import tempfile
import unittest
import xml.etree.ElementTree as ET

import junitparser

HERE = os.path.dirname(os.path.abspath(__file__))
SOURCE = os.environ.get("MIEN_SOURCE_DIR", os.path.join(HERE, "..", ".."))
SHARED = os.environ.get("MIEN_SHARED_DIR", os.path.join(SOURCE, "..", "shared"))
DATA = os.path.join(SHARED, "data", "livelinkface")
REQS = os.path.join(SOURCE, "examples", "requirements", "livelinkface-take.toml")
CHECK = os.environ.get("MIEN_CHECK", "mien-check")

# What the example requirements find in the real captures (tests/check/test_mien_check.py).
APFEL = {"slider range": 52, "jaw range": 8, "max gap": 7, "jaw speed": 1, "smile timing": 1, "blink symmetry": 1, "smile symmetry": 2}


def run(*args):
    p = subprocess.run([CHECK, *args], capture_output=True, timeout=300)
    return p.returncode, p.stdout.decode("utf-8", "replace"), p.stderr.decode("utf-8", "replace")


def requirement_names(path):
    names = []
    with open(path, encoding="utf-8") as f:
        for line in f:
            if line.startswith("name = "):
                names.append(json.loads(line[len("name = "):]))
    return names


def cases(suite):
    """{test case name: "pass" | "failure" | "error"} of a junitparser suite."""
    out = {}
    for case in suite:
        kinds = {type(r).__name__ for r in case.result}
        out[case.name] = "error" if "Error" in kinds else "failure" if "Failure" in kinds else "pass"
    return out


class Batch(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.mkdtemp(prefix="mien-batch-test-")
        self.addCleanup(shutil.rmtree, self.tmp, True)

    def path(self, *parts):
        return os.path.join(self.tmp, *parts)

    def write(self, name, text):
        os.makedirs(os.path.dirname(self.path(name)), exist_ok=True)
        with open(self.path(name), "w", encoding="utf-8") as f:
            f.write(text)
        return self.path(name)

    def excerpt(self, take, rows, name):
        with open(os.path.join(DATA, take), encoding="utf-8") as f:
            lines = f.readlines()
        return self.write(name, "".join(lines[:rows + 1]))

    def shots(self):
        """takes/sh010: two passing excerpts; takes/sh020: the real apfel take; besides them a
        hidden take and a text file that are not checked."""
        self.excerpt("facial.csv", 120, "takes/sh010/facial_a.csv")
        self.excerpt("facial.csv", 60, "takes/sh010/facial_b.csv")
        os.makedirs(self.path("takes", "sh020"))
        shutil.copy(os.path.join(DATA, "apfel.csv"), self.path("takes", "sh020", "apfel.csv"))
        self.write("takes/sh020/.apfel_backup.csv", "not a take")
        self.write("takes/sh020/notes.txt", "not a take either")
        return self.path("takes")

    def test_a_folder_of_shots_one_line_per_take_and_a_total(self):
        takes = self.shots()
        rc, out, err = run(takes, "-j", "2", "-r", REQS, "--json", self.path("r.json"), "--junit", self.path("r.xml"))
        self.assertEqual(rc, 1, err)
        lines = out.splitlines()
        self.assertEqual(len(lines), 4, out)
        self.assertRegex(lines[0], r"sh010/facial_a\.csv: 52 channels, 6240 keys, \d+ constraints checked: PASS$")
        self.assertRegex(lines[1], r"sh010/facial_b\.csv: 52 channels, 3120 keys, \d+ constraints checked: PASS$")
        self.assertRegex(lines[2], r"sh020/apfel\.csv: 52 channels, \d+ keys, \d+ constraints checked: 72 violations "
                                   r"\(slider range 52, jaw range 8, max gap 7, smile symmetry 2, ")
        self.assertEqual(lines[3], "3 inputs: 2 pass, 1 with violations (72 in all), 0 bad")
        with open(self.path("r.json"), encoding="utf-8") as f:
            report = json.load(f)
        self.assertEqual([os.path.basename(i["input"]) for i in report["inputs"]], ["facial_a.csv", "facial_b.csv", "apfel.csv"])
        self.assertEqual(report["exit"], 1)

    def test_threads_change_nothing_but_the_time(self):
        takes = [os.path.join(DATA, "apfel.csv"), os.path.join(DATA, "facial.csv"),
                 self.excerpt("apfel.csv", 450, "apfel_jaw.csv")]
        outputs = []
        for jobs in ("1", "3"):
            rc, out, err = run(*takes, "-j", jobs, "-r", REQS, "--json", self.path(jobs + ".json"),
                               "--junit", self.path(jobs + ".xml"))
            self.assertEqual(rc, 1, err)
            with open(self.path(jobs + ".json"), "rb") as j, open(self.path(jobs + ".xml"), "rb") as x:
                outputs.append((out, err, j.read(), x.read()))
        self.assertEqual(outputs[0], outputs[1])
        # Each take's records in the batch are those of checking it alone.
        with open(self.path("3.json"), encoding="utf-8") as f:
            batch = json.load(f)["inputs"]
        for take, entry in zip(takes, batch):
            run(take, "-r", REQS, "--json", self.path("alone.json"))
            with open(self.path("alone.json"), encoding="utf-8") as f:
                self.assertEqual(json.load(f)["inputs"][0], entry, take)

    def test_exit_status_is_the_worst_take(self):
        good = self.excerpt("facial.csv", 60, "good.csv")
        bad_values = self.excerpt("apfel.csv", 450, "findings.csv")
        broken = self.write("broken.csv", "Timecode,BlendShapeCount,JawOpen\nnot a take\n")
        self.assertEqual(run(good, good, "-r", REQS)[0], 0)
        self.assertEqual(run(good, bad_values, "-r", REQS)[0], 1)
        rc, out, err = run(broken, good, bad_values, "-j", "2", "-r", REQS)
        self.assertEqual(rc, 2)
        self.assertIn("broken.csv: error: ", err)
        self.assertIn("3 inputs: 1 pass, 1 with violations (", out)
        self.assertTrue(out.rstrip().endswith("1 bad"), out)

    def test_junit_report_as_ci_reads_it(self):
        takes = self.shots()
        broken = self.write("broken.csv", "Timecode,BlendShapeCount,JawOpen\nnot a take\n")
        rc, _, _ = run(takes, broken, "-r", REQS, "--junit", self.path("junit.xml"))
        self.assertEqual(rc, 2)
        ET.parse(self.path("junit.xml"))  # well-formed XML (expat)
        xml = junitparser.JUnitXml.fromfile(self.path("junit.xml"))
        suites = list(xml)
        self.assertEqual([os.path.basename(s.name) for s in suites], ["facial_a.csv", "facial_b.csv", "apfel.csv", "broken.csv"])
        names = requirement_names(REQS)
        for suite in suites[:2]:
            self.assertEqual(list(cases(suite)), names + ["slider range"])
            self.assertEqual(set(cases(suite).values()), {"pass"})
        apfel = cases(suites[2])
        self.assertEqual({n for n, r in apfel.items() if r == "failure"}, set(APFEL))
        self.assertEqual(len(apfel), len(names) + 2)  # and the built-in slider range and max gap
        self.assertEqual(cases(suites[3]), {"read and check": "error"})
        # The counts CI shows are the counts of the cases.
        for suite in suites:
            results = list(cases(suite).values())
            self.assertEqual((suite.tests, suite.failures, suite.errors),
                             (len(results), results.count("failure"), results.count("error")), suite.name)
        self.assertEqual(xml.tests, sum(s.tests for s in suites))
        self.assertEqual(xml.failures, len(APFEL))
        # A failure's message counts the records and its text lists them.
        (jaw,) = [c for c in suites[2] if c.name == "jaw range"]
        self.assertEqual(jaw.classname, os.path.join(takes, "sh020", "apfel.csv"))
        self.assertRegex(jaw.result[0].message, r"^8 violations in JawOpen \(8\); first: frame 88[67][.\d]*  JawOpen  value")
        self.assertEqual(len([l for l in jaw.result[0].text.splitlines() if l.startswith("frame ")]), 8)

    def test_junit_names_survive_markup_and_bytes_that_are_not_utf8(self):
        reqs = self.write("odd.toml", '[[requirement]]\nname = "jaw <range> & \\"co\\" \'x\'"\nscope = "channel"\n'
                                      'channel = "jawOpen"\nconstraint = "v in [0, 0.3]"\n')
        take = self.excerpt("apfel.csv", 450, "take.csv")
        latin1 = os.path.join(os.fsencode(self.tmp), b"take_\xe9.csv")
        shutil.copy(take, latin1)
        rc, _, err = run(os.fsdecode(latin1), "-r", reqs, "--junit", self.path("odd.xml"))
        self.assertEqual(rc, 1, err)
        (suite,) = list(junitparser.JUnitXml.fromfile(self.path("odd.xml")))
        self.assertTrue(suite.name.endswith("take_\\xE9.csv"), suite.name)
        self.assertEqual(list(cases(suite)), ["jaw <range> & \"co\" 'x'", "slider range", "max gap"])
        self.assertEqual(cases(suite)["jaw <range> & \"co\" 'x'"], "failure")

    def test_bad_batches_are_refused_before_anything_is_checked(self):
        take = self.excerpt("facial.csv", 60, "take.csv")
        with open(take, "rb") as f:
            before = f.read()
        rc, _, err = run(take, "-r", REQS, "--junit", take)
        self.assertEqual(rc, 2)
        self.assertIn("--junit " + take + " is an input", err)
        with open(take, "rb") as f:
            self.assertEqual(f.read(), before)
        os.makedirs(self.path("empty", "sub"))
        self.write("empty/readme.txt", "no takes here")
        rc, _, err = run(self.path("empty"), "-r", REQS)
        self.assertEqual(rc, 2)
        self.assertIn("holds no take (.csv or .blend)", err)
        rc, _, err = run(take, "-r", REQS, "--junit", self.path("no", "folder", "j.xml"))
        self.assertEqual(rc, 2)
        self.assertIn("cannot write the JUnit report " + self.path("no", "folder", "j.xml"), err)
        self.assertFalse(os.path.exists(self.path("no")), "no folder is made")
        rc, _, err = run(take, "-j", "many", "-r", REQS)
        self.assertEqual(rc, 2)
        self.assertIn("--jobs", err)
        rc, _, err = run(take)
        self.assertEqual(rc, 2)
        self.assertIn("--requirements is required", err)


class FarmModes(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.mkdtemp(prefix="mien-gate-test-")
        self.addCleanup(shutil.rmtree, self.tmp, True)
        with open(os.path.join(DATA, "facial.csv"), encoding="utf-8") as f:
            lines = f.readlines()
        self.good = os.path.join(self.tmp, "good.csv")
        with open(self.good, "w", encoding="utf-8") as f:
            f.writelines(lines[:61])
        self.findings = os.path.join(self.tmp, "findings.csv")
        shutil.copy(os.path.join(DATA, "apfel.csv"), self.findings)

    def path(self, name):
        return os.path.join(self.tmp, name)

    def test_exit_zero_reports_the_verdict_and_exits_0_once_the_check_ran(self):
        rc, _, _ = run(self.findings, "-r", REQS, "--json", self.path("f.json"), "--exit-zero")
        self.assertEqual(rc, 0)
        with open(self.path("f.json"), encoding="utf-8") as f:
            self.assertEqual(json.load(f)["exit"], 1)
        # Could not run at all: not zero, so a farm retries it elsewhere.
        rc, _, err = run(self.findings, "-r", self.path("absent.toml"), "--exit-zero")
        self.assertEqual(rc, 2)
        self.assertIn("absent.toml", err)

    def test_gate_exits_with_the_worst_verdict_of_the_reports(self):
        self.assertEqual(run(self.good, "-r", REQS, "--json", self.path("good.json"), "--exit-zero")[0], 0)
        self.assertEqual(run(self.findings, "-r", REQS, "--json", self.path("findings.json"), "--exit-zero")[0], 0)
        rc, out, _ = run("--gate", self.path("good.json"))
        self.assertEqual(rc, 0)
        self.assertRegex(out, r"good\.csv: 52 channels, 3120 keys, \d+ constraints checked: PASS\n1 inputs: 1 pass")
        rc, out, _ = run("--gate", self.path("good.json"), self.path("findings.json"), "--junit", self.path("job.xml"))
        self.assertEqual(rc, 1)
        self.assertIn("2 inputs: 1 pass, 1 with violations (72 in all), 0 bad", out)
        suites = list(junitparser.JUnitXml.fromfile(self.path("job.xml")))
        self.assertEqual([os.path.basename(s.name) for s in suites], ["good.csv", "findings.csv"])
        # A report that is missing (its task never ran) or is not a report is a bad input.
        with open(self.path("other.json"), "w", encoding="utf-8") as f:
            f.write('{"tool": "something else"}')
        rc, out, err = run("--gate", self.path("good.json"), self.path("missing.json"), self.path("other.json"))
        self.assertEqual(rc, 2)
        self.assertIn("missing.json: error: no report: no such file (did its check run?)", err)
        self.assertIn("other.json: error: not a mien-check --json report", err)
        self.assertIn("3 inputs: 1 pass, 0 with violations (0 in all), 2 bad", out)


if __name__ == "__main__":
    unittest.main(argv=[sys.argv[0]] + sys.argv[1:])
