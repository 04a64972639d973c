"""The add-on's Check and mien-check report the same violations on the same eased .blend: both
read the curves through curves.py and take the same between-key samples (its sampling rule), so
an easing overshoot is found at the same frame with the same value by both, and a Bezier peak is
evaluated exactly by both.

Needs the mien-check binary ($MIEN_CHECK) and, on bpy (which has no Blender executable), the
launcher mien-check starts Blender with ($MIEN_CHECK_BLENDER); tests/CMakeLists.txt sets both."""
import json
import os
import subprocess

import bpy
import pytest

from conftest import FACE_SET, fcurve, make_face
from mien import curves

REQUIREMENTS = FACE_SET + '''[[requirement]]
name = "jaw range"
scope = "channel"
channel = "JawOpen"
constraint = "v in [0, 0.8]"

[[requirement]]
name = "smile range"
scope = "channel"
channel = "Smile"
constraint = "v in [0, 0.5]"
'''


def eased_scene():
    """JawOpen: BACK easing over 1-11 overshoots 0.75; free Bezier handles push 11-21 above 0.8;
    ELASTIC easing over 21-31 swings below 0. Smile: SINE and QUAD easing inside its range."""
    obj = make_face({"JawOpen": [(1, 0.0), (11, 0.75), (21, 0.75), (31, 0.0), (40, 0.0)],
                     "Smile": [(1, 0.1), (9, 0.45), (30, 0.2)]}, interpolation='LINEAR')
    kp = fcurve(obj, "JawOpen").keyframe_points
    kp[0].interpolation, kp[0].easing, kp[0].back = 'BACK', 'EASE_OUT', 1.70158
    kp[1].interpolation = 'BEZIER'
    for k in (kp[1], kp[2]):
        k.handle_left_type = k.handle_right_type = 'FREE'
    kp[1].handle_right = (13, 1.0)
    kp[2].handle_left = (18, 0.95)
    kp[2].interpolation, kp[2].easing = 'ELASTIC', 'EASE_OUT'
    kp[2].amplitude, kp[2].period = 0.8, 4.0
    smile = fcurve(obj, "Smile").keyframe_points
    smile[0].interpolation, smile[1].interpolation = 'SINE', 'QUAD'
    return obj


def records(violations):
    """(requirement, kind, channels, frames, measured) of each violation, in a stable order."""
    return sorted((v["requirement"], v["kind"], tuple(v["channels"]), tuple(v["frames"]),
                   v["measured"]) for v in violations)


def addon_records(props):
    return records({"requirement": v.requirement, "kind": v.kind,
                    "channels": [c.strip() for c in v.channels.split(",") if c.strip()],
                    "frames": json.loads(v.frames_json), "measured": v.measured}
                   for v in props.violations)


def mien_check(blend, requirements, out):
    check = os.environ.get("MIEN_CHECK")
    blender = os.environ.get("MIEN_CHECK_BLENDER") or bpy.app.binary_path
    assert check and os.path.isfile(check), "MIEN_CHECK names no mien-check binary: %r" % check
    assert blender, "no Blender for mien-check to read the .blend with (MIEN_CHECK_BLENDER)"
    p = subprocess.run([check, blend, "--requirements", requirements, "--json", out, "--all",
                        "--blender", blender], capture_output=True, text=True, timeout=300)
    assert p.returncode == 1, p.stdout + p.stderr  # 1: violations found
    with open(out, encoding="utf-8") as f:
        (entry,) = json.load(f)["inputs"]
    return entry


def test_check_and_mien_check_report_the_same_violations(enable, tmp_path):
    eased_scene()
    fcurve(bpy.context.object, "JawOpen").update()
    reqs = tmp_path / "face.toml"
    reqs.write_text(REQUIREMENTS)
    blend = str(tmp_path / "eased.blend")
    bpy.ops.wm.save_as_mainfile(filepath=blend)
    enable()
    assert bpy.ops.mien.load_requirements(filepath=str(reqs)) == {'FINISHED'}
    assert bpy.ops.mien.check() == {'FINISHED'}
    ours = addon_records(bpy.context.scene.mien)
    theirs = records(mien_check(blend, str(reqs), str(tmp_path / "report.json"))["violations"])
    kinds = {(r[0], r[1]) for r in ours}
    # all three JawOpen segments leave [0, 0.8] (the ELASTIC one its slider range too); Smile
    # stays inside
    assert len([r for r in ours if r[:2] == ("jaw range", "between_keys")]) == 3, ours
    assert ("slider range", "between_keys") in kinds and not any(r[0] == "smile range" for r in ours)
    assert [r[:3] for r in ours] == [r[:3] for r in theirs], (ours, theirs)
    for a, b in zip(ours, theirs):
        # the same sample or peak: frames within float32 rounding of the exported numbers
        assert a[3] == pytest.approx(b[3], abs=1e-4), (a, b)
        assert a[4] == pytest.approx(b[4], abs=1e-5), (a, b)
    # the eased peaks are samples of the shared rule: on the 1/SAMPLES_PER_FRAME grid
    eased = [r for r in ours if r[0] == "jaw range" and not 11 < r[3][0] < 21]
    assert len(eased) == 2
    for r in eased:
        assert r[3][0] * curves.SAMPLES_PER_FRAME == pytest.approx(round(r[3][0] * curves.SAMPLES_PER_FRAME))
