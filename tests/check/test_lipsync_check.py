"""mien-check --lipsync on Live Link Face takes written here: a take that opens the jaw in
every open-mouth cue passes (exit 0), a take that misses cues fails (exit 1) naming each missed
cue's line in the track, and a bad track or a missing mapping is an input error (exit 2).
Python standard library only."""
import json
import math
import os
import shutil
import subprocess
import tempfile
import unittest

CHECK = os.environ.get("MIEN_CHECK", "mien-check")
SOURCE = os.environ.get("MIEN_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "..", ".."))
MAPPING = os.path.join(SOURCE, "lipsync", "default.toml")

# Rhubarb TSV: open shapes of the jaw-only visemes (B, C, D, H) between pauses.
TRACK = "0.00\tX\n0.40\tD\n0.70\tX\n1.10\tC\n1.40\tX\n1.80\tH\n2.10\tX\n2.50\tB\n2.80\tX\n3.40\tX\n"
PEAKS = {"D": 0.6, "C": 0.3, "H": 0.36, "B": 0.12}


def jaw_at(t, cues, skip=()):
    """A raised-cosine opening centred in each open cue, peaking at PEAKS[shape]."""
    for i, (a, b, shape) in enumerate(cues):
        if shape in PEAKS and i not in skip and a - 0.1 <= t <= b + 0.1:
            x = (t - (a + b) / 2) / ((b - a) / 2 + 0.1)
            return PEAKS[shape] * 0.5 * (1 + math.cos(math.pi * max(-1.0, min(1.0, x))))
    return 0.0


def cues_of(track):
    rows = [line.split("\t") for line in track.strip().splitlines()]
    return [(float(a[0]), float(b[0]), a[1]) for a, b in zip(rows, rows[1:])]


def take(cues, skip=()):
    """A 60 Hz Live Link Face take of the jaw."""
    out = ["Timecode,BlendShapeCount,JawOpen\n"]
    for n in range(int(cues[-1][1] * 60) + 1):
        tc = "00:00:%02d:%06.3f" % (n // 60, n % 60)
        out.append("%s,61,%.4f\n" % (tc, jaw_at(n / 60, cues, skip)))
    return "".join(out)


class LipsyncTests(unittest.TestCase):
    def setUp(self):
        self.dir = tempfile.mkdtemp(prefix="mien-lipsync-check-")

    def tearDown(self):
        shutil.rmtree(self.dir)

    def write(self, name, text):
        path = os.path.join(self.dir, name)
        with open(path, "w", newline="") as f:
            f.write(text)
        return path

    def run_check(self, *args):
        p = subprocess.run([CHECK, *args], capture_output=True, text=True, timeout=300)
        return p.returncode, p.stdout, p.stderr

    def test_a_take_that_shows_every_cue_passes(self):
        track = self.write("line.tsv", TRACK)
        csv = self.write("take.csv", take(cues_of(TRACK)))
        out = os.path.join(self.dir, "r.json")
        rc, stdout, stderr = self.run_check(csv, "--lipsync", track, "--lipsync-map", MAPPING, "--json", out)
        self.assertEqual(rc, 0, stdout + stderr)
        self.assertIn("9 cues checked, all shown", stdout)  # 4 cues and 5 pauses
        with open(out) as f:
            lipsync = json.load(f)["inputs"][0]["lipsync"]
        self.assertEqual(lipsync["missed"], 0)
        self.assertEqual([c["line"] for c in lipsync["checked"] if not c["rest"]], [2, 4, 6, 8])

    def test_missed_cues_are_named_by_their_line(self):
        track = self.write("line.tsv", TRACK)
        cues = cues_of(TRACK)
        csv = self.write("take.csv", take(cues, skip=(3,)))  # the C of line 4 never opens
        rc, stdout, stderr = self.run_check(csv, "--lipsync", track, "--lipsync-map", MAPPING)
        self.assertEqual(rc, 1, stdout + stderr)
        self.assertIn("1 missed", stdout)
        self.assertIn("missed: line 4 'C' at 1.10-1.40 s: jawOpen is 0 to 0 there, not in [0.2, 0.4]", stdout)
        self.assertNotIn("missed: line 2", stdout)

    def test_a_bad_track_or_no_mapping_is_an_input_error(self):
        bad = self.write("bad.tsv", "0.00\tX\n0.40\tD\n0.30\tX\n")
        csv = self.write("take.csv", take(cues_of(TRACK)))
        rc, stdout, stderr = self.run_check(csv, "--lipsync", bad, "--lipsync-map", MAPPING)
        self.assertEqual(rc, 2, stdout + stderr)
        self.assertIn("bad.tsv:3:1: 0.300 s is before the time of line 2", stderr)
        rc, stdout, stderr = self.run_check(csv, "--lipsync", bad)
        self.assertEqual(rc, 2)
        self.assertIn("--lipsync-map", stderr)


if __name__ == "__main__":
    unittest.main(verbosity=2)
