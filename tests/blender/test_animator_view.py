"""What the animator is told: markers whose colours mean one thing per coordinate, repairs that
reach beyond the grabbed keys said out loud, old violations kept (or fixed) by choice, and
requirements that can be loaded before enforcement is switched on."""
import os

import bpy
import pytest

from conftest import REQ_JAW_LIMIT_SPEED, deselect_all, fcurve, keys, make_face, move_key, select, update
from mien import key_status, overlay, sessions


def captured_jaw():
    """A key on every frame 1-41 with a captured peak over the limit (0.9 on frames 13-31)."""
    pts = [(f, 0.9 if 13 <= f <= 31 else 0.3) for f in range(1, 42)]
    return make_face({"JawOpen": pts, "Smile": [(1, 0.1), (20, 0.3), (41, 0.1)]})


def drag_key_next_to_peak(obj, s, keep_violations, keep_timing=False):
    props = bpy.context.scene.mien
    props.keep_violations = keep_violations
    props.block_keep_timing = keep_timing
    s.model.requirements_load_string(REQ_JAW_LIMIT_SPEED, "limits.toml")
    s.model_changed()
    deselect_all(obj)
    select(obj, "JawOpen", {8})  # frame 9, four frames before the peak
    for v in (0.32, 0.35):
        move_key(obj, "JawOpen", 8, 9, v)
        update()
    assert s.pending is not None


def peak_values(obj):
    return [v for t, v in keys(obj, "JawOpen") if 13 <= t <= 31]


def test_kept_violations_leave_the_captured_peak_and_say_so(enable):
    obj = captured_jaw()
    s = enable()
    drag_key_next_to_peak(obj, s, keep_violations=True)
    sessions.flush()
    assert keys(obj, "JawOpen")[8][1] == pytest.approx(0.35, abs=1e-4)
    assert peak_values(obj) == [pytest.approx(0.9)] * 19
    assert "left jaw limit broken as before" in s.status, s.status
    assert "also moved" not in s.status


def test_enforcing_every_requirement_flattens_the_peak_and_names_what_it_did(enable):
    obj = captured_jaw()
    s = enable()
    drag_key_next_to_peak(obj, s, keep_violations=False)
    sessions.flush()
    assert peak_values(obj) == [pytest.approx(0.7, abs=1e-4)] * 19
    assert ("also moved 19 keys in JawOpen to meet jaw limit (broken there before this edit)"
            in s.status), s.status


def test_a_repaired_key_is_marked_repaired_not_blocking(enable):
    """Time held by Keep Timing, value moved by the repair: the ring says blocking (the time),
    the fill says repaired (the value); neither says frozen or free."""
    obj = captured_jaw()
    s = enable()
    drag_key_next_to_peak(obj, s, keep_violations=False, keep_timing=True)
    grabbed, _bands, statuses = overlay.selection_overlay(s)
    assert [cp for cp, _t, _v in grabbed] == [s.channels[0].good.ids[8]]
    marks = overlay.key_markers(s, grabbed, statuses, 0, 50)
    by_frame = {round(t): (ring, fill) for ring, fill, t, _v in marks}
    assert by_frame[9] == (key_status.SET, key_status.SET)
    for f in range(13, 32):
        assert by_frame[f] == (key_status.BLOCKING, key_status.REPAIRED), f
    # keys the repair left where they were are not drawn as repaired
    assert all(fill != key_status.REPAIRED for ring, fill, t, _v in marks if t < 13 and t != 9)
    sessions.flush()


def test_marker_size_follows_key_density():
    every_frame = list(range(100))
    assert key_status.marker_sizes(every_frame, 0.5) == (key_status.RING_MIN, key_status.RING_MIN)
    ring, fill = key_status.marker_sizes([1, 20, 40], 0.1)
    assert ring == key_status.RING_MAX and fill == key_status.RING_MAX - key_status.FILL_INSET
    ring, fill = key_status.marker_sizes([0, 1, 2], 1 / 8.0)  # 8 px apart: 7 px markers
    assert ring == pytest.approx(7.0) and fill == pytest.approx(4.0)
    assert key_status.marker_sizes([5], 0.5)[0] == key_status.RING_MAX


def test_marker_statuses_per_coordinate():
    assert key_status.marker(key_status.FROZEN, key_status.FROZEN, True, False) == (
        key_status.REPAIRED, key_status.FROZEN)
    assert key_status.marker(key_status.SET, key_status.SET, True, True) == (
        key_status.SET, key_status.SET)
    assert key_status.marker(key_status.FREE, key_status.BLOCKING) == (
        key_status.FREE, key_status.BLOCKING)


def test_an_empty_insertion_region_says_why():
    assert "every visible frame of JawOpen holds a key" in overlay.empty_region_note([], "JawOpen")
    assert "without breaking" in overlay.empty_region_note([(3.0, 0.5, 0.2)], "JawOpen")
    assert overlay.empty_region_note([(3.0, 0.1, 0.2)], "JawOpen") == ""


def test_requirements_loaded_before_enforcement_are_enforced_when_it_is_switched_on(tmp_path):
    obj = make_face({"JawOpen": [(1, 0.1), (10, 0.5), (20, 0.1)]})
    path = os.path.join(str(tmp_path), "limits.toml")
    with open(path, "w") as f:
        f.write(REQ_JAW_LIMIT_SPEED)
    props = bpy.context.scene.mien
    assert not props.enabled
    before = keys(obj, "JawOpen")
    assert bpy.ops.mien.load_requirements(filepath=path) == {'FINISHED'}
    assert keys(obj, "JawOpen") == before  # loading changes no key
    props.enabled = True
    s = sessions.get_session()
    names = [r["name"] for r in s.model.requirements()["requirements"] if r["posed"]]
    assert names == ["jaw limit", "jaw speed"]
    # a script edit over the limit must go exactly where it was put, so it is refused
    fcurve(obj, "JawOpen").keyframe_points[1].co = (10, 0.95)
    update()
    sessions.flush()
    assert keys(obj, "JawOpen") == before
    assert "no acceptable repair" in s.status and "jaw limit" in s.status, s.status
