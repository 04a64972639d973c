"""Check lists every violation (requirement, source, channels, frames, measured, allowed); a row
jumps to its frame and selects its keys; Repair fixes everything as one step; a dry run only lists."""
import json

import bpy
import pytest

from conftest import fcurve, keys, load_requirements, make_face
from mien import sessions

REQ = '''
set = "face"
source = "repertoire"
[[requirement]]
name = "smile range"
scope = "channel"
channel = "Smile"
constraint = "v in [0, 0.7]"

[[requirement]]
name = "jaw speed"
source = "physical"
scope = "channel"
channel = "JawOpen"
constraint = "(v1 - v0) / (t1 - t0) in [-0.1, 0.1]"
'''


def scene_with_violations():
    return make_face({"JawOpen": [(1, 0.0), (3, 0.5), (20, 0.5), (40, 0.0)],
                      "Smile": [(1, 0.1), (15, 0.9), (30, 0.2)]})


def test_check_lists_exact_violations(enable):
    scene_with_violations()
    s = enable()
    load_requirements(s, REQ)
    assert bpy.ops.mien.check() == {'FINISHED'}
    props = bpy.context.scene.mien
    rows = sorted((v.requirement, v.source, v.channels, v.frames) for v in props.violations)
    assert rows == [("jaw speed", "physical", "JawOpen", "1, 3"),
                    ("smile range", "repertoire", "Smile", "15")]
    smile = next(v for v in props.violations if v.requirement == "smile range")
    assert smile.measured == pytest.approx(0.9, abs=1e-6)
    assert (smile.allowed_lo, smile.allowed_hi) == (0.0, pytest.approx(0.7))
    jaw = next(v for v in props.violations if v.requirement == "jaw speed")
    assert jaw.measured == pytest.approx(0.25, abs=1e-6)


def test_clicking_a_row_jumps_and_selects(enable):
    obj = scene_with_violations()
    s = enable()
    load_requirements(s, REQ)
    bpy.ops.mien.check()
    props = bpy.context.scene.mien
    i = next(i for i, v in enumerate(props.violations) if v.requirement == "smile range")
    props.violations_index = i  # what clicking the row in the list does
    assert bpy.context.scene.frame_current == 15
    sel = [k.select_control_point for k in fcurve(obj, "Smile").keyframe_points]
    assert sel == [False, True, False]
    assert not any(k.select_control_point for k in fcurve(obj, "JawOpen").keyframe_points)
    j = next(i for i, v in enumerate(props.violations) if v.requirement == "jaw speed")
    assert bpy.ops.mien.jump_to_violation(index=j) == {'FINISHED'}
    assert bpy.context.scene.frame_current == 1
    assert [k.select_control_point for k in fcurve(obj, "JawOpen").keyframe_points] == \
        [True, True, False, False]
    assert not any(k.select_control_point for k in fcurve(obj, "Smile").keyframe_points)


def test_dry_run_changes_nothing(enable):
    obj = scene_with_violations()
    s = enable()
    load_requirements(s, REQ)
    before = {c: keys(obj, c) for c in ("JawOpen", "Smile")}
    assert bpy.ops.mien.repair(dry_run=True) == {'FINISHED'}
    assert {c: keys(obj, c) for c in ("JawOpen", "Smile")} == before
    props = bpy.context.scene.mien
    assert props.repair_summary.startswith("Repair would change")
    lines = {ln.channel: ln for ln in props.repair_lines}
    assert "Smile" in lines and lines["Smile"].largest_value >= 0.2 - 1e-4
    assert "JawOpen" in lines and lines["JawOpen"].keys >= 1


def test_repair_yields_passing_animation(enable):
    obj = scene_with_violations()
    s = enable()
    load_requirements(s, REQ)
    assert bpy.ops.mien.repair() == {'FINISHED'}
    assert s.model.check()["violations"] == []
    assert max(v for _, v in keys(obj, "Smile")) <= 0.7 + 1e-4
    k = keys(obj, "JawOpen")
    assert all(abs((b[1] - a[1]) / (b[0] - a[0])) <= 0.1 + 1e-4 for a, b in zip(k, k[1:]))
    # the model and Blender agree after the repair
    ids, ts, vs = s.model.channel_get_cps(s.channels[0].cid)
    assert [(pytest.approx(t), pytest.approx(v, abs=1e-5)) for t, v in zip(ts, vs)] == k


def test_bezier_overshoot_reported_between_keys(enable):
    obj = make_face({"Smile": [(1, 0.0), (5, 0.7), (9, 0.0)]}, interpolation='BEZIER')
    kp = fcurve(obj, "Smile").keyframe_points
    # a handle that makes the curve overshoot 0.7 between the keys
    kp[1].handle_left_type = 'FREE'
    kp[1].handle_right_type = 'FREE'
    kp[1].handle_left = (3.5, 0.95)
    kp[1].handle_right = (6.5, 0.95)
    s = enable()
    load_requirements(s, REQ.split("[[requirement]]\nname = \"jaw speed\"")[0])
    bpy.ops.mien.check()
    props = bpy.context.scene.mien
    kinds = [(v.requirement, v.kind) for v in props.violations]
    assert ("smile range", "between_keys") in kinds, kinds
    # the frame and the peak of the overshoot, as Blender evaluates the curve
    fc = fcurve(obj, "Smile")
    peak_t = max((1 + 0.01 * i for i in range(801)), key=fc.evaluate)
    v = next(v for v in props.violations if v.kind == "between_keys")
    frames = json.loads(v.frames_json)
    assert len(frames) == 1 and abs(frames[0] - peak_t) <= 0.5, (frames, peak_t)
    assert v.measured > 0.7 and v.measured == pytest.approx(fc.evaluate(peak_t), abs=0.01)
    assert (v.allowed_lo, v.allowed_hi) == (0.0, pytest.approx(0.7))
    # between keys only: the keys themselves are inside the range
    assert all(val <= 0.7 + 1e-6 for _, val in keys(obj, "Smile"))


def test_keys_outside_slider_range_reported(enable):
    make_face({"Smile": [(1, 0.0), (5, 1.4), (9, 0.0)]})
    enable()
    bpy.ops.mien.check()
    rows = [(v.requirement, v.frames) for v in bpy.context.scene.mien.violations]
    assert ("slider range", "5") in rows


def test_repair_after_dry_run_repairs(enable):
    """Blender reuses an operator's last property values: Repair right after a Dry Run must
    still repair (dry_run is not remembered)."""
    obj = scene_with_violations()
    s = enable()
    load_requirements(s, REQ)
    assert bpy.ops.mien.repair(dry_run=True) == {'FINISHED'}
    assert bpy.ops.mien.repair() == {'FINISHED'}
    assert bpy.context.scene.mien.repair_summary.startswith("Repair changed")
    assert s.model.check()["violations"] == []


@pytest.mark.parametrize("policy", ["block_keep_timing", "block_keep_values", "block_left_to_right"])
def test_repair_keeps_what_the_blocking_policy_protects(enable, policy):
    """Repair under Keep Timing moves no key in time, under Keep Values changes no value, and
    under Left to Right leaves every key before the current frame (2: the first keys) alone."""
    obj = scene_with_violations()
    s = enable()
    if policy == "block_keep_values":
        # Smile's 0.9 breaks "smile range" whatever the timing: keep only what timing can fix
        head, jaw = REQ.split("[[requirement]]\nname = \"jaw speed\"")
        load_requirements(s, head.split("[[requirement]]")[0] + "[[requirement]]\nname = \"jaw speed\"" + jaw)
    else:
        load_requirements(s, REQ)
    props = bpy.context.scene.mien
    props.block_local = False
    setattr(props, policy, True)
    bpy.context.scene.frame_set(2)
    before = {name: keys(obj, name) for name in ("JawOpen", "Smile")}
    assert bpy.ops.mien.repair() == {'FINISHED'}
    assert s.model.check()["violations"] == []
    after = {name: keys(obj, name) for name in ("JawOpen", "Smile")}
    assert after != before
    for name in before:
        assert len(after[name]) == len(before[name])
        for (t0, v0), (t1, v1) in zip(before[name], after[name]):
            if policy == "block_keep_timing":
                assert t1 == pytest.approx(t0), (name, before[name], after[name])
            elif policy == "block_keep_values":
                assert v1 == pytest.approx(v0, abs=1e-6), (name, before[name], after[name])
            elif t0 < 2:
                assert (t1, v1) == (pytest.approx(t0), pytest.approx(v0, abs=1e-6)), (name, before[name], after[name])


def test_repair_next_to_a_protected_key_between_grid_points_passes_check(enable):
    """A captured value (0.09997) lies between the engine's value grid points: Left to Right
    from frame 3 protects it exactly, and the repaired keys after it must meet the speed limit
    against that exact value, so that Check finds nothing afterwards (the search alone, on grid
    points, put key 3 at 0.1 + 0.4 = 0.5: 0.40003 per frame)."""
    obj = make_face({"JawOpen": [(1, 0.0), (2, 0.09997), (3, 0.9), (4, 0.9)]})
    s = enable()
    load_requirements(s, '''
[[requirement]]
name = "jaw speed"
scope = "channel"
channel = "JawOpen"
constraint = "(v1 - v0) / (t1 - t0) in [-0.4, 0.4]"
''')
    props = bpy.context.scene.mien
    props.block_local = False
    props.block_left_to_right = True
    bpy.context.scene.frame_set(3)
    before = keys(obj, "JawOpen")
    assert bpy.ops.mien.repair() == {'FINISHED'}
    after = keys(obj, "JawOpen")
    assert after[:2] == before[:2]  # protected: exactly as they were
    assert after[2][1] < 0.5 and after[3][1] < 0.9, after
    assert s.model.check()["violations"] == []


def test_repair_keep_values_cannot_fix_a_value_out_of_range(enable):
    obj = scene_with_violations()
    s = enable()
    load_requirements(s, REQ)
    props = bpy.context.scene.mien
    props.block_local = False
    props.block_keep_values = True
    before = keys(obj, "Smile")
    with pytest.raises(RuntimeError):
        bpy.ops.mien.repair()
    assert keys(obj, "Smile") == before
    assert "smile range" in props.last_conflict_requirements, props.last_conflict


def test_repair_that_protected_keys_forbid_changes_nothing(enable):
    """JawOpen rises 0.5 in two frames before frame 10: with Left to Right from frame 10 those
    keys stay, so no repair exists, the error names the requirement and nothing moves."""
    obj = scene_with_violations()
    s = enable()
    load_requirements(s, REQ)
    props = bpy.context.scene.mien
    props.block_local = False
    props.block_left_to_right = True
    bpy.context.scene.frame_set(10)
    before = {name: keys(obj, name) for name in ("JawOpen", "Smile")}
    with pytest.raises(RuntimeError):
        bpy.ops.mien.repair()
    assert {name: keys(obj, name) for name in ("JawOpen", "Smile")} == before
    assert "jaw speed" in props.last_conflict_requirements, props.last_conflict
