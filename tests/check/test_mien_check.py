"""Command tests of mien-check on the real Live Link Face captures, in both forms.

Run by ctest (see check_tests.cmake) as `python3 test_mien_check.py CLASS`; needs
  MIEN_CHECK       the mien-check binary
  MIEN_SOURCE_DIR  the source tree (for examples/requirements/livelinkface-take.toml)
  MIEN_SHARED_DIR  shared/ (data/livelinkface)
  MIEN_BLENDER     optional, the Blender to run (default: blender on PATH)
Standard library only. Nothing is skipped: a missing Blender fails the Blender tests.
"""
import json
import os
import shutil
import subprocess
import sys
import tempfile
import unittest

CHECK = os.environ.get("MIEN_CHECK", "mien-check")
SOURCE = os.environ.get("MIEN_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "..", ".."))
SHARED = os.environ.get("MIEN_SHARED_DIR", os.path.join(SOURCE, "..", "shared"))
DATA = os.path.join(SHARED, "data", "livelinkface")
REQS = os.path.join(SOURCE, "examples", "requirements", "livelinkface-take.toml")
BLENDER = os.environ.get("MIEN_BLENDER", "blender")
HERE = os.path.dirname(os.path.abspath(__file__))

# What the example requirements find in the real captures (measured when they were written;
# see the comments in livelinkface-take.toml). The .blend forms have no gap records: a scene's
# keys are checked for gaps only when a requirement file sets max_gap.
EXPECTED_BLEND = {
    "facial": {"slider range": 9},
    "apfel": {"slider range": 52, "jaw range": 8, "jaw speed": 1, "smile timing": 1, "blink symmetry": 1,
              "smile symmetry": 2},
}
EXPECTED = {"facial": EXPECTED_BLEND["facial"], "apfel": dict(EXPECTED_BLEND["apfel"], **{"max gap": 7})}
# apfel.csv's stretches without tracking longer than the default max_gap (100 ms), as the
# frames (rounded) of the keys around them: 133 ms to 300 ms each.
APFEL_GAPS = [[222, 226], [236, 241], [401, 405], [566, 573], [578, 587], [1228, 1232], [1442, 1451]]


def rounded(frames):
    """Frames of a .csv take's keys (their own, sub-frame times) as the .blend conversions place
    them: at the nearest frame."""
    return [round(f) for f in frames]


def run(*args, env=None):
    full_env = dict(os.environ)
    if env:
        full_env.update(env)
    p = subprocess.run([CHECK, *args], capture_output=True, text=True, env=full_env, timeout=300)
    return p.returncode, p.stdout, p.stderr


def counts(violations):
    out = {}
    for v in violations:
        out[v["requirement"]] = out.get(v["requirement"], 0) + 1
    return out


class Scratch(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.mkdtemp(prefix="mien-check-test-")
        self.addCleanup(shutil.rmtree, self.tmp, True)

    def path(self, name):
        return os.path.join(self.tmp, name)

    def write(self, name, text):
        with open(self.path(name), "w", encoding="utf-8") as f:
            f.write(text)
        return self.path(name)

    def report(self, *inputs, extra=(), env=None):
        out = self.path("report.json")
        rc, stdout, stderr = run(*inputs, "--requirements", REQS, "--json", out, *extra, env=env)
        with open(out, encoding="utf-8") as f:
            return rc, json.load(f), stdout, stderr

    def assert_same_records(self, csv_records, blend_records):
        """A take's .csv and .blend forms report the same records: requirement, channels, frames
        (the .csv's own sub-frame times rounded as the conversion placed the keys), interval, and
        the measured value to 0.1 % (a speed over 1.9995 frames in one, 2 in the other). The
        .csv's gap records have no counterpart: a scene is checked for gaps only on request."""
        csv_records = [v for v in csv_records if v["kind"] != "gap"]
        self.assertEqual(len(csv_records), len(blend_records))
        for c, b in zip(csv_records, blend_records):
            self.assertEqual((c["requirement"], c["channels"], rounded(c["frames"]), c["allowed"]),
                             (b["requirement"], b["channels"], rounded(b["frames"]), b["allowed"]))
            self.assertAlmostEqual(c["measured"], b["measured"], delta=1e-3 * max(1, abs(b["measured"])))

    def make_scene(self, kind):
        out = self.path(kind + ".blend")
        p = subprocess.run([BLENDER, "-b", "--factory-startup", "--python-exit-code", "1", "--python",
                            os.path.join(HERE, "make_scene.py"), "--", kind, out],
                           capture_output=True, text=True, timeout=300,
                           env=dict(os.environ, MIEN_SHARED_DIR=SHARED))
        self.assertEqual(p.returncode, 0, p.stdout + p.stderr)
        return out


class CsvTests(Scratch):
    def test_real_captures_exact_violations(self):
        for take in ("facial", "apfel"):
            rc, report, stdout, _ = self.report(os.path.join(DATA, take + ".csv"))
            self.assertEqual(rc, 1, stdout)
            (entry,) = report["inputs"]
            self.assertEqual(entry["status"], "violations")
            self.assertEqual(entry["channels"], 52)
            self.assertEqual(counts(entry["violations"]), EXPECTED[take], take)
            self.assertEqual(report["exit"], 1)
        # apfel in detail: the records a reviewer would act on.
        rc, report, stdout, _ = self.report(os.path.join(DATA, "apfel.csv"))
        vs = [v for v in report["inputs"][0]["violations"] if v["requirement"] != "slider range"]
        vs = [v for v in vs if v["kind"] != "gap"]
        summary = [(v["requirement"], v["channels"], rounded(v["frames"]), round(v["measured"], 4), v["allowed"])
                   for v in vs]
        self.assertEqual(summary[0], ("jaw speed", ["JawOpen"], [399, 400], 0.437, [-0.4, 0.4]))
        self.assertEqual(vs[0]["frames"], [398.945, 399.945])  # the samples' own times
        self.assertIn(("smile symmetry", ["MouthSmileLeft", "MouthSmileRight"], [411], 0.1219, [-0.12, 0.12]), summary)
        self.assertIn(("blink symmetry", ["EyeBlinkLeft", "EyeBlinkRight"], [1465], 0.2294, [-0.2, 0.2]), summary)
        self.assertIn(("smile timing", ["MouthSmileLeft"], [900, 901], -0.3275, [-0.3, 0.3]), summary)
        jaw = [round(v["frames"][0]) for v in vs if v["requirement"] == "jaw range"]
        self.assertEqual(jaw, [887, 888, 889, 890, 891, 892, 893, 894])
        for v in vs:
            self.assertEqual(v["set"], "livelinkface-take")
            self.assertTrue(v["origin"].endswith("livelinkface-take.toml"), v["origin"])
            self.assertGreater(v["line"], 0)
        self.assertIn("jaw speed [physical, channel, set livelinkface-take", stdout)
        self.assertIn("frame 398.945-399.945  JawOpen  speed 0.436989/frame not in [-0.4, 0.4]/frame", stdout)
        self.assertIn("35 rows without tracking", stdout)

    def test_passing_excerpt_exits_0(self):
        with open(os.path.join(DATA, "facial.csv"), encoding="utf-8") as f:
            lines = f.readlines()
        path = self.write("facial_first120.csv", "".join(lines[:121]))
        rc, report, stdout, stderr = self.report(path)
        self.assertEqual(rc, 0, stdout + stderr)
        self.assertIn("PASS", stdout)
        self.assertEqual(report["inputs"][0]["status"], "pass")
        self.assertEqual(report["inputs"][0]["keys"], 52 * 120)
        self.assertGreater(report["inputs"][0]["checked"], 0)
        self.assertEqual(report["exit"], 0)

    def test_output_is_stable(self):
        inputs = [os.path.join(DATA, "apfel.csv"), os.path.join(DATA, "facial.csv")]
        first = run(*inputs, "--requirements", REQS, "--json", self.path("a.json"), "--all")
        second = run(*inputs, "--requirements", REQS, "--json", self.path("b.json"), "--all")
        self.assertEqual(first, second)
        with open(self.path("a.json"), "rb") as a, open(self.path("b.json"), "rb") as b:
            self.assertEqual(a.read(), b.read())
        # Sorted by frame, then requirement, then channel.
        with open(self.path("a.json"), encoding="utf-8") as f:
            vs = json.load(f)["inputs"][0]["violations"]
        keys = [(v["frames"][0], v["requirement"], v["channels"]) for v in vs]
        self.assertEqual(keys, sorted(keys))

    def test_options_before_inputs(self):
        # --requirements takes one file each time: what follows it is an input again.
        rc, stdout, stderr = run("--requirements", REQS, "--requirements", REQS, os.path.join(DATA, "facial.csv"))
        self.assertEqual(rc, 1, stdout + stderr)
        self.assertIn("facial.csv: 52 channels", stdout)

    def test_many_inputs_one_bad(self):
        good = os.path.join(DATA, "facial.csv")
        rc, report, stdout, stderr = self.report(good, self.path("missing.csv"))
        self.assertEqual(rc, 2)
        self.assertEqual([i["status"] for i in report["inputs"]], ["violations", "error"])
        self.assertIn("missing.csv: error: cannot read it: no such file", stderr)
        self.assertIn("facial.csv: 52 channels", stdout)

    def test_fps_places_frames(self):
        # At 60 fps every 30 Hz sample lands two frames apart: speeds per frame halve, and the
        # requirements (written per second) still hold the same way.
        rc, report, _, _ = self.report(os.path.join(DATA, "apfel.csv"), extra=("--fps", "60"))
        self.assertEqual(rc, 1)
        entry = report["inputs"][0]
        self.assertEqual(entry["fps"], 60)
        self.assertEqual(counts(entry["violations"]), EXPECTED["apfel"])
        jaw = [v for v in entry["violations"] if v["requirement"] == "jaw speed"][0]
        self.assertEqual(rounded(jaw["frames"]), [797, 799])
        self.assertAlmostEqual(jaw["measured"], 0.436989 / 2, places=5)


class BadInputTests(Scratch):
    def expect_bad(self, args, message, env=None):
        rc, stdout, stderr = run(*args, env=env)
        self.assertEqual(rc, 2, stdout + stderr)
        self.assertIn(message, stderr)
        return stderr

    def test_every_kind_of_bad_input_exits_2_with_a_message(self):
        facial = os.path.join(DATA, "facial.csv")
        header = "Timecode,BlendShapeCount,JawOpen\n"
        bad_number = self.write("bad_number.csv", header + "00:00:00:00.0,1,0.5\n00:00:00:02.0,1,x\n")
        wrong_header = self.write("wrong_header.csv", "frame,JawOpen\n1,0.5\n")
        empty = self.write("empty.csv", "")
        fake_blend = self.write("fake.blend", "not a blend file\n")
        bad_toml = self.write("bad.toml", 'set = "x"\n[[requirement]\nname = "y"\n')
        unknown_channel = self.write("unknown.toml",
                                     'set = "x"\n[[requirement]]\nname = "y"\nscope = "channel"\n'
                                     'channel = "jawOpne"\nconstraint = "v <= 0.5"\n')
        bad_constraint = self.write("badc.toml", 'set = "x"\n[[requirement]]\nname = "y"\nconstraint = "v <== 1"\n')
        r = ["--requirements", REQS]
        self.expect_bad([self.path("nope.csv"), *r], "nope.csv: error: cannot read it: no such file")
        # A folder stands for the takes in it: the bad ones among them are named.
        self.expect_bad([self.tmp, *r], "bad_number.csv: error: " + bad_number + ":3")
        self.expect_bad([self.write("take.txt", "x"), *r], "unknown kind of input '.txt'")
        self.expect_bad([bad_number, *r], "bad_number.csv:3: column 3 (JawOpen): 'x' is not a number")
        self.expect_bad([wrong_header, *r], "wrong_header.csv:1: not a Live Link Face take")
        self.expect_bad([empty, *r], "empty.csv:1: empty file")
        self.expect_bad([facial, "--requirements", self.path("none.toml")],
                        "cannot read requirements file " + self.path("none.toml") + ": no such file")
        self.expect_bad([facial, "--requirements", bad_toml], "bad requirements: " + bad_toml + ":2")
        self.expect_bad([facial, "--requirements", unknown_channel], "jawOpne")
        self.expect_bad([facial, "--requirements", bad_constraint], bad_constraint + ":4")
        os.mkdir(self.path("folder.csv"))
        self.expect_bad([self.path("folder.csv"), *r], "folder.csv holds no take (.csv or .blend)")
        short_row = self.write("short_row.csv", header + "00:00:00:00.0,1,0.5\n00:00:00:02.0,1\n")
        self.expect_bad([short_row, *r], "short_row.csv:3: expected 3 comma-separated fields as in the header, found 2")
        with open(facial, encoding="utf-8") as f:
            cut = self.write("cut.csv", f.read(3000))  # a take cut off in its third row
        self.expect_bad([cut, *r], "cut.csv:4: expected 63 comma-separated fields as in the header, found 39")
        backwards = self.write("backwards.csv", header + "00:00:00:02.0,1,0.5\n00:00:00:00.0,1,0.6\n")
        self.expect_bad([backwards, *r], "backwards.csv:3: timecode 00:00:00:00.0 is not later than the previous")
        jaw_only = self.write("jaw_only.csv", header + "00:00:00:00.0,1,0.5\n00:00:00:02.0,1,0.6\n")
        # A requirement on a channel the take does not have cannot be checked: bad requirements.
        self.expect_bad([jaw_only, *r], "jaw_only.csv: error: bad requirements: " + REQS)
        self.expect_bad([jaw_only, *r], "no channel matches 'eyeBlinkLeft'")
        self.expect_bad([facial, "--requirements", self.tmp], "cannot read requirements file " + self.tmp)
        self.expect_bad([facial, *r, "--json", self.path("no/such/folder/r.json")],
                        "cannot write the report to " + self.path("no/such/folder/r.json"))
        self.expect_bad([facial], "--requirements is required")
        self.expect_bad([*r], "INPUT is required")
        self.expect_bad([facial, *r, "--fps", "-3"], "--fps")
        self.expect_bad([facial, *r, "--bogus"], "--bogus")
        # .blend inputs
        self.expect_bad([fake_blend, *r], "fake.blend: error: Blender cannot open it")
        self.expect_bad([self.path("nope.blend"), *r], "nope.blend: error: cannot read it: no such file")
        self.expect_bad([os.path.join(DATA, "facial_30fps.blend"), *r, "--object", "Nobody"],
                        "no object named 'Nobody' (objects with shape keys: LLF_Face)")
        self.expect_bad([os.path.join(DATA, "facial_30fps.blend"), *r], "cannot run Blender '/nonexistent/blender'",
                        env={"MIEN_BLENDER": "/nonexistent/blender"})
        self.expect_bad([os.path.join(DATA, "facial_30fps.blend"), *r], "MIEN_BLENDER_EXPORT",
                        env={"MIEN_BLENDER_EXPORT": self.path("missing.py")})

    def test_a_wrong_blender_option_exits_2_before_anything_runs(self):
        blend = os.path.join(DATA, "facial_30fps.blend")
        r = ["--requirements", REQS]
        plain = self.write("not_executable", "#!/bin/sh\n")
        for value, why in ((self.path("no/blender"), "no such file"), ("no-such-blender-here", "not found on PATH"),
                           (self.tmp, "not a file"), (plain, "not executable"), ("", "it is empty")):
            stderr = self.expect_bad([blend, *r, "--blender", value], "--blender '%s': %s" % (value, why))
            self.assertNotIn("LLF_Face", stderr)
        # --blender wins over $MIEN_BLENDER
        self.expect_bad([blend, *r, "--blender", self.path("no/blender")], "no such file",
                        env={"MIEN_BLENDER": BLENDER})

    def test_several_animated_objects_need_object(self):
        two = self.make_scene("two")
        # The example set names channels this scene lacks: that is bad requirements for it.
        self.expect_bad([two, "--requirements", REQS, "--object", "FaceA"], "no channel matches 'eyeBlinkLeft'")
        self.expect_bad([two, "--requirements", REQS],
                        "several objects have animated shape keys (FaceA, FaceB): choose one with --object")
        self.expect_bad([two, "--requirements", REQS, "--object", "Plain"], "object 'Plain' has no shape keys")
        jaw = self.write("jaw.toml", 'set = "jaw"\n[[requirement]]\nname = "jaw range"\nscope = "channel"\n'
                                     'channel = "jawOpen"\nconstraint = "v in [0, 0.95]"\n')
        rc, stdout, stderr = run(two, "--requirements", jaw, "--object", "FaceB")
        self.assertEqual(rc, 0, stdout + stderr)
        self.assertIn("object FaceB, 1 channels", stdout)


class BlendTests(Scratch):
    def test_both_forms_give_the_same_violations(self):
        for take in ("facial", "apfel"):
            rc, report, stdout, stderr = self.report(os.path.join(DATA, take + ".csv"),
                                                     os.path.join(DATA, take + "_30fps.blend"))
            self.assertEqual(rc, 1, stdout + stderr)
            csv_entry, blend_entry = report["inputs"]
            self.assertEqual(blend_entry["status"], "violations")
            self.assertEqual(blend_entry["object"], "LLF_Face")
            self.assertEqual(blend_entry["samples"], 0)  # LINEAR keys: nothing to check between them
            self.assertEqual(counts(blend_entry["violations"]), EXPECTED_BLEND[take])
            # The scenes were made with each row on the nearest frame (a row that rounds onto the
            # previous one's frame is lost there); the .csv keeps every row at its own time. Up to
            # that the two agree record for record: requirement, channels, frames (rounded),
            # intervals, and the measured values to 0.1 % (speeds over 1.9995 frames, not 2).
            self.assertLessEqual(blend_entry["keys"], csv_entry["keys"])
            self.assertLessEqual(csv_entry["keys"] - blend_entry["keys"], 52)
            self.assert_same_records(csv_entry["violations"], blend_entry["violations"])

    def test_every_scope_on_a_blend(self):
        # Expression-scope requirements (the default library) and local ones name a scene's keys too.
        blend = os.path.join(DATA, "apfel_30fps.blend")
        repertoire = os.path.join(SOURCE, "examples", "requirements", "repertoire.toml")
        local = self.write("local.toml", '[[requirement]]\nname = "jaw peak"\nscope = "local"\n'
                                         'cps = { A = "jawOpen@399", B = "jawOpen@400" }\nconstraint = "B.v - A.v <= 0.4"\n')
        out = self.path("r.json")
        rc, stdout, stderr = run(blend, "-r", repertoire, "-r", local, "--json", out, "--no-slider-check")
        self.assertEqual(rc, 1, stdout + stderr)
        with open(out, encoding="utf-8") as f:
            entry = json.load(f)["inputs"][0]
        found = counts(entry["violations"])
        self.assertEqual(found["jaw peak"], 1)
        self.assertIn("sleepy-lids", found)
        self.assertNotIn("max gap", found)

    def test_passing_blend_excerpt_exits_0(self):
        excerpt = self.make_scene("excerpt")
        rc, report, stdout, stderr = self.report(excerpt)
        self.assertEqual(rc, 0, stdout + stderr)
        self.assertEqual(report["inputs"][0]["keys"], 52 * 120)
        self.assertIn("PASS", stdout)

    def test_subframe_keys_and_scene_frame_rate(self):
        scene = self.make_scene("subframe")
        reqs = self.write("speed.toml", 'set = "s"\n[[requirement]]\nname = "jaw speed"\nscope = "channel"\n'
                                        'channel = "jawOpen"\nconstraint = "(v1 - v0) / (t1 - t0) in [-24/s, 24/s]"\n')
        out = self.path("r.json")
        rc, stdout, stderr = run(scene, "--requirements", reqs, "--json", out)
        self.assertEqual(rc, 1, stdout + stderr)
        with open(out, encoding="utf-8") as f:
            entry = json.load(f)["inputs"][0]
        self.assertEqual(entry["fps"], 24)  # the scene's rate converts 24/s to 1 per frame
        self.assertEqual([(v["frames"], round(v["measured"], 6), v["allowed"]) for v in entry["violations"]],
                         [([1.0, 1.5], 1.6, [-1.0, 1.0])])

    def test_installed_layout_finds_the_export_script(self):
        # Installed by the build: <prefix>/bin/mien-check and <prefix>/share/mien/mien_check_export.py.
        build = os.environ.get("MIEN_BUILD_DIR")
        self.assertTrue(build, "MIEN_BUILD_DIR (the build tree to install) is not set")
        p = subprocess.run([os.environ.get("MIEN_CMAKE", "cmake"), "--install", build, "--prefix", self.path("prefix")],
                           capture_output=True, text=True, timeout=300)
        self.assertEqual(p.returncode, 0, p.stdout + p.stderr)
        exe = self.path("prefix/bin/mien-check")
        self.assertTrue(os.access(exe, os.X_OK), exe)
        blend = os.path.join(DATA, "facial_30fps.blend")
        env = dict(os.environ)
        env.pop("MIEN_BLENDER_EXPORT", None)
        p = subprocess.run([exe, blend, "--requirements", REQS], capture_output=True, text=True, env=env, timeout=300)
        self.assertEqual(p.returncode, 1, p.stdout + p.stderr)
        self.assertIn("object LLF_Face, 52 channels, 99476 keys", p.stdout)
        os.remove(self.path("prefix/share/mien/mien_check_export.py"))
        p = subprocess.run([exe, blend, "--requirements", REQS], capture_output=True, text=True, env=env, timeout=300)
        self.assertEqual(p.returncode, 2)
        self.assertIn("cannot find mien_check_export.py", p.stderr)
        self.assertIn("set $MIEN_BLENDER_EXPORT", p.stderr)

    def test_bezier_overshoot_between_keys(self):
        scene = self.make_scene("overshoot")
        with open(scene + ".truth.json", encoding="utf-8") as f:
            truth = {(a, b): (frame, value) for a, b, frame, value in json.load(f)}
        reqs = self.write("jaw.toml", 'set = "jaw"\nsource = "physical"\n[[requirement]]\nname = "jaw range"\n'
                                      'scope = "channel"\nchannel = "jawOpen"\nconstraint = "v in [0, 0.95]"\n')
        out = self.path("r.json")
        rc, stdout, stderr = run(scene, "--requirements", reqs, "--json", out)
        self.assertEqual(rc, 1, stdout + stderr)
        with open(out, encoding="utf-8") as f:
            entry = json.load(f)["inputs"][0]
        vs = entry["violations"]
        # The keys (0, 0.9, 0.9, 0) hold; the curve between 11 and 21 leaves both ranges, the
        # one between 21 and 31 (a handle longer than the segment, shortened) only the jaw's.
        self.assertEqual([(v["kind"], v["requirement"], v["between"], v["allowed"]) for v in vs],
                         [("between_keys", "jaw range", [11.0, 21.0], [0, 0.95]),
                          ("between_keys", "slider range", [11.0, 21.0], [0, 1]),
                          ("between_keys", "jaw range", [21.0, 31.0], [0, 0.95])])
        for v in vs:
            frame, value = truth[tuple(v["between"])]
            self.assertEqual(v["channels"], ["JawOpen"])
            self.assertEqual(len(v["cps"]), 2)
            # The exact peak: Blender's curve, evaluated every 0.001 frame, tops out there.
            self.assertAlmostEqual(v["measured"], value, delta=1e-6)
            self.assertAlmostEqual(v["frames"][0], frame, delta=0.01)
        self.assertNotAlmostEqual(vs[0]["frames"][0], 16.0, delta=0.05)  # unequal handles: not mid-way
        self.assertGreater(entry["samples"], 0)
        self.assertIn("jaw range between keys", stdout)
        self.assertIn("(between keys at 11 and 21)", stdout)

    def test_easing_overshoot_from_blender_samples(self):
        # BACK easing is not Bezier: Blender samples it (--samples-per-frame), mien-check checks
        # the samples; the peak is the highest sample, within a sample spacing of the true top.
        scene = self.make_scene("easing")
        with open(scene + ".truth.json", encoding="utf-8") as f:
            (start, end, frame, value), _ = json.load(f)
        self.assertGreater(value, 0.95)
        reqs = self.write("jaw.toml", 'set = "jaw"\n[[requirement]]\nname = "jaw range"\nscope = "channel"\n'
                                      'channel = "jawOpen"\nconstraint = "v in [0, 0.95]"\n')
        for spf in (4, 20):
            out = self.path("r%d.json" % spf)
            rc, stdout, stderr = run(scene, "--requirements", reqs, "--json", out, "--samples-per-frame", str(spf))
            self.assertEqual(rc, 1, stdout + stderr)
            with open(out, encoding="utf-8") as f:
                entry = json.load(f)["inputs"][0]
            (v,) = entry["violations"]
            self.assertEqual((v["kind"], v["requirement"], v["between"]), ("between_keys", "jaw range", [start, end]))
            self.assertEqual(entry["samples"], 10 * spf - 1)  # the BACK segment only, not the LINEAR one
            self.assertAlmostEqual(v["frames"][0] * spf, round(v["frames"][0] * spf), places=4)  # a sample
            self.assertLessEqual(abs(v["frames"][0] - frame), 1.0 / spf)
            self.assertLessEqual(v["measured"], value + 1e-6)
            self.assertGreater(v["measured"], 0.95)

    def test_bezier_take_peaks_match_blender_and_output_is_stable(self):
        # A real take as an animator's Bezier curves (AUTO handles overshoot around extremes).
        scene = self.make_scene("bezier_take")
        first = run(scene, "--requirements", REQS, "--json", self.path("a.json"), "--all")
        second = run(scene, "--requirements", REQS, "--json", self.path("b.json"), "--all")
        self.assertEqual(first[0], 1, first[1] + first[2])
        self.assertEqual(first, second)
        with open(self.path("a.json"), "rb") as a, open(self.path("b.json"), "rb") as b:
            self.assertEqual(a.read(), b.read())
        with open(self.path("a.json"), encoding="utf-8") as f:
            entry = json.load(f)["inputs"][0]
        between = [v for v in entry["violations"] if v["kind"] == "between_keys"]
        self.assertGreater(len(between), 100)
        # At the keys it is the same take: the same records as its CSV form.
        _, report, _, _ = self.report(os.path.join(DATA, "facial.csv"))
        self.assert_same_records(report["inputs"][0]["violations"],
                                 [v for v in entry["violations"] if v["kind"] != "between_keys"])
        # Every peak is where Blender's own evaluation puts it, and nothing between the keys
        # goes further.
        p = subprocess.run([BLENDER, "-b", "--factory-startup", "--python-exit-code", "1", "--python",
                            os.path.join(HERE, "verify_peaks.py"), "--", scene, self.path("a.json")],
                           capture_output=True, text=True, timeout=300)
        self.assertEqual(p.returncode, 0, p.stdout + p.stderr)
        self.assertIn("verified %d between-key peaks" % len(between), p.stdout)

    def test_short_blender_start_gives_identical_reports(self):
        # mien-check starts Blender without its UI scripts and add-ons (BLENDER_SYSTEM_SCRIPTS
        # holding only bpy's modules): the reports must be byte for byte those of a usual start,
        # on the real takes, on Bezier handles (exported) and on easing (sampled by fc.evaluate).
        jaw = self.write("jaw.toml", 'set = "jaw"\n[[requirement]]\nname = "jaw range"\nscope = "channel"\n'
                                     'channel = "jawOpen"\nconstraint = "v in [0, 0.95]"\n')
        cases = [(REQS, [os.path.join(DATA, "facial_30fps.blend"), os.path.join(DATA, "apfel_30fps.blend")]),
                 (jaw, [self.make_scene("overshoot"), self.make_scene("easing")])]
        for k, (reqs, inputs) in enumerate(cases):
            a, b = self.path("short%d.json" % k), self.path("full%d.json" % k)
            short = run(*inputs, "--requirements", reqs, "--json", a, "--all", "--timings")
            full = run(*inputs, "--requirements", reqs, "--json", b, "--all", "--timings",
                       env={"MIEN_BLENDER_FULL_START": "1"})
            self.assertEqual(short[0], 1, short[1] + short[2])
            self.assertIn("Blender started short (bpy modules only)", short[2])
            self.assertIn("Blender started as usual", full[2])
            self.assertEqual(short[:2], full[:2])
            with open(a, "rb") as fa, open(b, "rb") as fb:
                self.assertEqual(fa.read(), fb.read())
            with open(a, encoding="utf-8") as f:
                entries = json.load(f)["inputs"]
            if k == 0:
                self.assertEqual([counts(e["violations"]) for e in entries], [EXPECTED_BLEND["facial"], EXPECTED_BLEND["apfel"]])
            else:
                self.assertEqual([e["samples"] > 0 and len(e["violations"]) > 0 for e in entries], [True, True])

    def test_short_start_that_fails_falls_back_to_a_usual_start(self):
        # A Blender whose scripts folder (found beside it) holds a broken bpy: the short start
        # never reaches the export, so mien-check runs Blender as usual and the report is right.
        real = shutil.which(BLENDER)
        self.assertTrue(real, "no Blender: " + BLENDER)
        os.makedirs(self.path("fake/bin"))
        os.makedirs(self.path("fake/share/blender/scripts/modules/bpy"))
        os.makedirs(self.path("fake/share/blender/scripts/startup/bl_ui"))
        self.write("fake/share/blender/scripts/modules/bpy/__init__.py", "raise ImportError('not this Blender')\n")
        wrapper = self.write("fake/bin/blender", '#!/bin/sh\nexec "%s" "$@"\n' % os.path.realpath(real))
        os.chmod(wrapper, 0o755)
        blend = os.path.join(DATA, "facial_30fps.blend")
        rc, report, stdout, stderr = self.report(blend, extra=("--timings",), env={"MIEN_BLENDER": wrapper})
        self.assertEqual(rc, 1, stdout + stderr)
        self.assertIn("short Blender start did not reach the export; running Blender as usual", stderr)
        self.assertIn("Blender started as usual", stderr)
        self.assertEqual(counts(report["inputs"][0]["violations"]), EXPECTED_BLEND["facial"])

    def test_blender_option_chooses_the_blender(self):
        # A Blender that notes each start, then runs the real one: --blender starts it, over a
        # $MIEN_BLENDER that cannot run, and the report is the usual one.
        real = shutil.which(BLENDER)
        self.assertTrue(real, "no Blender: " + BLENDER)
        log = self.path("started.log")
        os.makedirs(self.path("studio"))
        wrapper = self.write("studio/blender-x", '#!/bin/sh\necho started >> "%s"\nexec "%s" "$@"\n'
                             % (log, os.path.realpath(real)))
        os.chmod(wrapper, 0o755)
        blend = os.path.join(DATA, "facial_30fps.blend")
        rc, report, stdout, stderr = self.report(blend, extra=("--blender", wrapper),
                                                 env={"MIEN_BLENDER": self.path("nonexistent/blender")})
        self.assertEqual(rc, 1, stdout + stderr)
        self.assertEqual(counts(report["inputs"][0]["violations"]), EXPECTED_BLEND["facial"])
        with open(log) as f:
            self.assertIn("started", f.read())

    def test_blend_output_is_stable(self):
        blend = os.path.join(DATA, "apfel_30fps.blend")
        first = run(blend, "--requirements", REQS, "--json", self.path("a.json"), "--all")
        second = run(blend, "--requirements", REQS, "--json", self.path("b.json"), "--all")
        self.assertEqual(first[0], 1, first[1] + first[2])
        self.assertEqual(first, second)
        with open(self.path("a.json"), "rb") as a, open(self.path("b.json"), "rb") as b:
            self.assertEqual(a.read(), b.read())


HEADER = "Timecode,BlendShapeCount,JawOpen,MouthSmileLeft\n"


def rows(*samples, start=0):
    """Live Link Face rows: (timecode frame at 60 fps, jaw, smile) or (frame, None) for a row
    without tracking."""
    out = []
    for frame, *values in samples:
        frame += start
        tc = "00:00:%02d:%06.3f" % (frame // 60, frame % 60)
        out.append(tc + (",0" if values[0] is None else ",61," + ",".join("%g" % v for v in values)) + "\n")
    return "".join(out)


class RobustTests(Scratch):
    """Bad bytes, every scope, gaps, exact times, the smaller options: small takes made here and
    the real captures; .csv only (no Blender)."""

    def check(self, *args):
        out = self.path("r.json")
        if os.path.exists(out):
            os.remove(out)
        rc, stdout, stderr = run(*args, "--json", out)
        self.assertIn(rc, (0, 1, 2), stdout + stderr)
        report = None
        if os.path.exists(out):
            with open(out, "rb") as f:
                data = f.read()
            data.decode("utf-8")  # strict: raises on a byte that is not UTF-8
            report = json.loads(data)
        return rc, report, stdout, stderr

    def reqs(self, text, name="r.toml"):
        return self.write(name, text)

    def test_bytes_that_are_not_utf8_are_escaped_and_named(self):
        r = self.reqs('[[requirement]]\nname = "jaw"\nconstraint = "v in [0, 1]"\n')
        good = HEADER + rows((0, 0.1, 0.2), (2, 0.2, 0.2))
        cases = {
            "value.csv": (HEADER + rows((0, 0.1, 0.2)) + "00:00:00:02.000,61,0.\xe9,0.2\n").encode("latin-1"),
            "column.csv": ("Timecode,BlendShapeCount,Jaw\xe9Open\n" + rows((0, 0.1))).encode("latin-1"),
            "utf16.csv": good.encode("utf-16"),
            "utf16be.csv": good.encode("utf-16-be"),
            "binary.csv": bytes(range(256)) * 4,
        }
        for name, data in cases.items():
            with open(self.path(name), "wb") as f:
                f.write(data)
            rc, report, stdout, stderr = self.check(self.path(name), "-r", r)
            self.assertEqual(rc, 2, name + stdout + stderr)
            (entry,) = report["inputs"]
            self.assertEqual(entry["status"], "error", name)
            self.assertIn(name + ":", entry["error"])
        _, report, _, _ = self.check(self.path("value.csv"), "-r", r)
        self.assertIn("'0.\\xE9' is not a number", report["inputs"][0]["error"])
        self.assertIn("escaped", report)
        _, report, _, stderr = self.check(self.path("column.csv"), "-r", r)
        self.assertIn("the name of column 3, 'Jaw\\xE9Open', is not UTF-8 (byte 4 is 0xE9", report["inputs"][0]["error"])
        self.assertIn("Jaw\\xE9Open", stderr)
        _, report, _, _ = self.check(self.path("utf16.csv"), "-r", r)
        self.assertIn("UTF-16", report["inputs"][0]["error"])
        _, report, _, _ = self.check(self.path("utf16be.csv"), "-r", r)
        self.assertIn("a NUL byte at offset 0", report["inputs"][0]["error"])
        # A valid take whose file name is Latin-1: checked, and named with the byte escaped.
        latin = os.path.join(os.fsencode(self.tmp), b"take_\xe9.csv")
        with open(latin, "wb") as f:
            f.write(good.encode())
        rc, report, stdout, _ = self.check(os.fsdecode(latin), "-r", r)
        self.assertEqual(rc, 0, stdout)
        self.assertTrue(report["inputs"][0]["input"].endswith("take_\\xE9.csv"), report["inputs"][0]["input"])
        self.assertEqual(report["escaped"], "1 string held bytes that are not UTF-8; each such byte is written as \\xNN")
        self.assertIn("take_\\xE9.csv: 2 channels", stdout)

    def test_local_requirements_name_the_keys_of_the_take(self):
        take = self.write("t.csv", HEADER + rows((0, 0.1, 0.2), (2, 0.5, 0.2), (4, 0.3, 0.9)))
        r = self.reqs('[[requirement]]\nname = "hold"\nscope = "local"\n'
                      'cps = { A = "JawOpen@2", B = "MouthSmileLeft@3" }\nconstraint = "B.v - A.v in [0, 0.2]"\n')
        rc, report, stdout, stderr = self.check(take, "-r", r)
        self.assertEqual(rc, 1, stdout + stderr)
        (v,) = report["inputs"][0]["violations"]
        self.assertEqual((v["requirement"], v["scope"], v["frames"]), ("hold", "local", [2.0, 3.0]))
        self.assertAlmostEqual(v["measured"], 0.4, places=6)
        # On a real take the samples lie between frames: a CP is named by the frame it shows on.
        r = self.reqs('[[requirement]]\nname = "jaw peak"\nscope = "local"\ncps = { A = "JawOpen@399", '
                      'B = "JawOpen@400" }\nconstraint = "B.v - A.v <= 0.4"\n', "real.toml")
        rc, report, stdout, stderr = self.check(os.path.join(DATA, "apfel.csv"), "-r", r, "--no-slider-check")
        self.assertEqual(rc, 1, stdout + stderr)
        local = [v for v in report["inputs"][0]["violations"] if v["kind"] != "gap"]
        self.assertEqual([(v["requirement"], v["frames"]) for v in local], [("jaw peak", [398.945, 399.945])])
        self.assertAlmostEqual(local[0]["measured"], 0.436989, places=6)
        # A CP that is not there is bad requirements, naming it.
        missing = self.reqs('[[requirement]]\nname = "x"\nscope = "local"\ncps = { A = "JawOpen@9" }\n'
                            'constraint = "A.v <= 1"\n', "missing.toml")
        rc, report, _, stderr = self.check(take, "-r", missing)
        self.assertEqual(rc, 2)
        self.assertIn("JawOpen", report["inputs"][0]["error"])

    def test_general_and_coupled_scopes_report_exactly(self):
        # Frames 1-4: jaw 0.1, 0.7, 0.3, 0.6; smile 0.2, 0.2, 0.9, 0.65.
        take = self.write("t.csv", HEADER + rows((0, 0.1, 0.2), (2, 0.7, 0.2), (4, 0.3, 0.9), (6, 0.6, 0.65)))
        r = self.reqs('[[requirement]]\nname = "cap"\nscope = "general"\nconstraint = "v <= 0.65"\n'
                      '[[requirement]]\nname = "pace"\nscope = "general"\n'
                      'constraint = "(v1 - v0) / (t1 - t0) in [-0.45, 0.45]"\n'
                      '[[requirement]]\nname = "together"\nscope = "coupled"\n'
                      'channels = ["JawOpen", "MouthSmileLeft"]\nconstraint = "v0 - v1 in [-0.3, 0.3]"\n')
        rc, report, stdout, stderr = self.check(take, "-r", r)
        self.assertEqual(rc, 1, stdout + stderr)
        found = sorted((v["requirement"], v["scope"], v["channels"], v["frames"], round(v["measured"], 6), v["allowed"])
                       for v in report["inputs"][0]["violations"])
        self.assertEqual(found, [
            ("cap", "general", ["JawOpen"], [2.0], 0.7, [None, 0.65]),
            ("cap", "general", ["MouthSmileLeft"], [3.0], 0.9, [None, 0.65]),
            ("pace", "general", ["JawOpen"], [1.0, 2.0], 0.6, [-0.45, 0.45]),
            ("pace", "general", ["MouthSmileLeft"], [2.0, 3.0], 0.7, [-0.45, 0.45]),
            ("together", "coupled", ["JawOpen", "MouthSmileLeft"], [2.0], 0.5, [-0.3, 0.3]),
            ("together", "coupled", ["JawOpen", "MouthSmileLeft"], [3.0], -0.6, [-0.3, 0.3]),
        ], stdout)

    def test_expression_requirements_with_the_library(self):
        facial = os.path.join(DATA, "facial.csv")
        repertoire = os.path.join(SOURCE, "examples", "requirements", "repertoire.toml")
        # The library beside the tool (the source tree's, for a build) is the default.
        rc, report, stdout, stderr = self.check(facial, "-r", repertoire)
        self.assertIn(rc, (0, 1), stdout + stderr)
        self.assertGreater(report["inputs"][0]["checked"], 0)
        rc2, report2, _, _ = self.check(facial, "-r", repertoire, "--expressions", os.path.join(SOURCE, "expressions"))
        self.assertEqual((rc2, report2["inputs"][0]["violations"]), (rc, report["inputs"][0]["violations"]))
        # A library without the expression the requirements name: bad requirements, said so.
        lib = os.path.join(self.tmp, "lib")
        os.mkdir(lib)
        shutil.copy(os.path.join(SOURCE, "expressions", "smile.toml"), lib)
        rc, report, _, stderr = self.check(facial, "-r", repertoire, "--expressions", lib)
        self.assertEqual(rc, 2)
        self.assertIn("blink", report["inputs"][0]["error"])
        rc, _, _, stderr = self.check(facial, "-r", repertoire, "--expressions", self.path("none"))
        self.assertEqual(rc, 2)
        self.assertIn("--expressions " + self.path("none") + ": no such file or folder", stderr)

    def test_no_sample_is_lost_at_any_frame_rate(self):
        apfel = os.path.join(DATA, "apfel.csv")
        for fps in ("24", "25", "30", "60"):
            rc, report, _, _ = self.check(apfel, "-r", REQS, "--fps", fps)
            entry = report["inputs"][0]
            self.assertEqual(entry["keys"], 52 * 1891, fps)  # every tracked row is a key
            self.assertEqual(entry["rows"], 1926)
            # The out-of-range values are the same keys at every rate: 52 above the slider.
            self.assertEqual(len([v for v in entry["violations"] if v["requirement"] == "slider range"]), 52, fps)
        # Timecode drift: a row half a frame off keeps its own time.
        take = self.write("drift.csv", HEADER + rows((0, 0.1, 0.1), (2, 0.1, 0.1), (3.1, 0.2, 0.1), (6, 0.1, 0.1)))
        r = self.reqs('[[requirement]]\nname = "jaw"\nscope = "channel"\nchannel = "JawOpen"\n'
                      'constraint = "v <= 0.15"\n')
        rc, report, stdout, _ = self.check(take, "-r", r)
        self.assertEqual(rc, 1, stdout)
        self.assertEqual(report["inputs"][0]["keys"], 8)
        self.assertEqual([v["frames"] for v in report["inputs"][0]["violations"]], [[2.55]])

    def test_tracking_gaps_are_findings(self):
        # 30 Hz samples, tracking lost for 1 s (30 rows) while the jaw opens: a gap, not a speed.
        before = [(2 * i, 0.1, 0.1) for i in range(5)]
        lost = [(10 + 2 * i, None) for i in range(30)]
        after = [(70 + 2 * i, 0.9, 0.1) for i in range(5)]
        take = self.write("gap.csv", HEADER + rows(*before, *lost, *after))
        speed = ('[[requirement]]\nname = "jaw speed"\nscope = "channel"\nchannel = "JawOpen"\n'
                 'constraint = "(v1 - v0) / (t1 - t0) in [-0.5/s, 0.5/s]"\n')
        rc, report, stdout, stderr = self.check(take, "-r", self.reqs(speed))
        self.assertEqual(rc, 1, stdout + stderr)
        entry = report["inputs"][0]
        (gap,) = entry["violations"]
        self.assertEqual((gap["kind"], gap["requirement"], gap["frames"]), ("gap", "max gap", [5.0, 36.0]))
        self.assertEqual(gap["measured"], 31.0)
        self.assertAlmostEqual(gap["measured_seconds"], 31 / 30)
        self.assertEqual(gap["allowed"], [0.0, 3.0])  # 100 ms at 30 fps
        self.assertEqual(entry["across_gaps"], 1)
        self.assertIn("frame 5-36  no keys for 31 frames (1.03 s), more than 3 frames (0.1 s)", stdout)
        self.assertIn("1 rate constraint across tracking gaps not evaluated", stdout)
        # The requirement file sets the threshold: a 2 s gap is allowed, and the jump is a speed again.
        rc, report, _, _ = self.check(take, "-r", self.reqs('max_gap = "2s"\n' + speed, "g.toml"))
        self.assertEqual(rc, 1)
        (v,) = report["inputs"][0]["violations"]
        self.assertEqual((v["requirement"], v["frames"]), ("jaw speed", [5.0, 36.0]))
        self.assertEqual(report["inputs"][0]["max_gap"], 60.0)
        # The real capture with lost tracking.
        rc, report, stdout, _ = self.check(os.path.join(DATA, "apfel.csv"), "-r", REQS)
        gaps = [v for v in report["inputs"][0]["violations"] if v["kind"] == "gap"]
        self.assertEqual([rounded(g["frames"]) for g in gaps], APFEL_GAPS)
        self.assertIn("max gap (tracking gaps) [physical, general]: 7 violations in the take (7)", stdout)

    def test_empty_requirement_set_is_an_error_unless_allowed(self):
        empty = self.reqs('set = "nothing"\n')
        take = os.path.join(DATA, "facial.csv")
        rc, report, stdout, stderr = self.check(take, "-r", empty)
        self.assertEqual(rc, 2, stdout)
        self.assertIn("the requirement set is empty", stderr)
        rc, report, stdout, _ = self.check(take, "-r", empty, "--allow-empty", "--no-slider-check")
        self.assertEqual(rc, 0, stdout)
        self.assertEqual(report["inputs"][0]["checked"], 0)

    def test_outputs_that_are_inputs_are_refused(self):
        take = self.write("t.csv", HEADER + rows((0, 0.1, 0.2), (2, 0.2, 0.2)))
        r = self.reqs('[[requirement]]\nname = "jaw"\nconstraint = "v in [0, 1]"\n')
        for target in (take, r, os.path.join(self.tmp, ".", "t.csv")):
            with open(take, "rb") as f:
                before = f.read()
            rc, stdout, stderr = run(take, "-r", r, "--json", target)
            self.assertEqual(rc, 2)
            self.assertIn("is one of the files being read", stderr)
            with open(take, "rb") as f:
                self.assertEqual(f.read(), before)

    def test_no_slider_check(self):
        facial = os.path.join(DATA, "facial.csv")
        rc, report, _, _ = self.check(facial, "-r", REQS, "--no-slider-check")
        self.assertEqual(rc, 0)
        self.assertEqual(report["inputs"][0]["violations"], [])
        # Beside a value range on the same keys, a key is reported once (by the requirement).
        r = self.reqs('[[requirement]]\nname = "range"\nconstraint = "v in [0, 1]"\n')
        rc, report, _, _ = self.check(facial, "-r", r)
        self.assertEqual(counts(report["inputs"][0]["violations"]), {"range": 9})

    def test_undefined_constants_are_parse_errors(self):
        take = self.write("t.csv", HEADER + rows((0, 0.1, 0.2), (2, 0.2, 0.2)))
        for constraint, column in (("v / 0 <= 1", 19), ("(v1 - v0) / (t1 - t1) in [-1, 1]", 31)):
            r = self.reqs('[[requirement]]\nname = "x"\nconstraint = "%s"\n' % constraint)
            rc, _, stderr = run(take, "-r", r)
            self.assertEqual(rc, 2)
            self.assertIn("r.toml:3:%d: division by zero" % column, stderr)

    def test_during_counts_from_the_first_row(self):
        # Frames 1-5; "the first 0.1 s" is frames 1 to 4 (3 frames after the first).
        take = self.write("t.csv", HEADER + rows((0, 0.1, 0.1), (2, 0.1, 0.1), (4, 0.1, 0.1), (6, 0.9, 0.1),
                                                 (8, 0.9, 0.1)))
        r = self.reqs('[[requirement]]\nname = "calm start"\nscope = "channel"\nchannel = "JawOpen"\n'
                      'during = ["0s", "100ms"]\nconstraint = "v <= 0.5"\n')
        rc, report, stdout, _ = self.check(take, "-r", r)
        self.assertEqual(rc, 1, stdout)
        self.assertEqual([v["frames"] for v in report["inputs"][0]["violations"]], [[4.0]])
        # Frames are frames: during = [1, 3] leaves frame 4 out.
        r = self.reqs('[[requirement]]\nname = "calm start"\nscope = "channel"\nchannel = "JawOpen"\n'
                      'during = [1, 3]\nconstraint = "v <= 0.5"\n', "frames.toml")
        rc, report, stdout, _ = self.check(take, "-r", r)
        self.assertEqual(rc, 0, stdout)

    def test_json_carries_units(self):
        rc, report, _, _ = self.check(os.path.join(DATA, "apfel.csv"), "-r", REQS)
        entry = report["inputs"][0]
        self.assertIn("speed", entry["units"])
        jaw = [v for v in entry["violations"] if v["requirement"] == "jaw speed"][0]
        self.assertEqual(jaw["unit"], "per frame")
        self.assertAlmostEqual(jaw["measured_per_second"], jaw["measured"] * 30)
        self.assertEqual(jaw["allowed_per_second"], [-12.0, 12.0])


class BpyBlendTests(BlendTests):
    """BlendTests with a bpy build's launcher as $MIEN_BLENDER (check_tests.cmake), leaving out
    the short start: that is how mien-check starts a Blender executable whose scripts folder lies
    beside it (BLENDER_SYSTEM_SCRIPTS), and bpy has none; the launcher gets a usual start."""
    test_short_blender_start_gives_identical_reports = None
    test_short_start_that_fails_falls_back_to_a_usual_start = None


if __name__ == "__main__":
    unittest.main(verbosity=2)
