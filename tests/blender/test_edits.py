"""Every edit path Python can drive: script edits, transform-like moves of selected keys (one and
many, across channels, with mid-drag re-sorting), typed values (co_ui), keyframe_insert and
deletion; repair within the policy and exact revert when there is no acceptable repair."""
import bpy
import pytest

from conftest import (REQ_JAW_STEP as REQ_STEP, REQ_KEY_GAP as REQ_GAP, deselect_all, fcurve, handles,
                      keys, load_requirements, make_face, move_key, select, session, update, violations)
from mien import engine, sessions



def jaw(pts=((1, 0.0), (10, 0.2), (20, 0.0), (60, 0.0))):
    return make_face({"JawOpen": list(pts), "Smile": [(1, 0.1), (15, 0.3), (40, 0.1)]})


def test_script_edit_within_requirements_is_kept(enable):
    obj = jaw()
    s = enable()
    fcurve(obj, "JawOpen").keyframe_points[1].co = (10, 0.25)
    update()
    assert keys(obj, "JawOpen")[1] == (10, pytest.approx(0.25))
    sessions.flush()
    assert s.model.cp_get(s.channels[0].good.ids[1])[1] == pytest.approx(0.25, abs=1e-4)


def test_script_edit_out_of_domain_reverts_exactly(enable):
    obj = jaw()
    s = enable()
    before_k, before_h = keys(obj, "JawOpen"), handles(obj, "JawOpen")
    fcurve(obj, "JawOpen").keyframe_points[1].co = (10, 1.7)  # slider max is 1
    update()
    assert keys(obj, "JawOpen") == before_k
    assert handles(obj, "JawOpen") == before_h
    assert "no acceptable repair" in s.status


def test_script_edit_is_repaired_around(enable):
    obj = jaw()
    s = enable()
    load_requirements(s, REQ_STEP)
    fcurve(obj, "JawOpen").keyframe_points[1].co = (10, 0.5)  # neighbours at 0 must follow
    update()
    k = keys(obj, "JawOpen")
    assert k[1] == (10, pytest.approx(0.5))
    assert k[0][1] >= 0.2 - 1e-4 and k[2][1] >= 0.2 - 1e-4
    sessions.flush()
    assert violations(s) == []


def test_selected_drag_stops_at_boundary(enable):
    obj = jaw()
    s = enable()
    load_requirements(s, REQ_STEP)
    deselect_all(obj)
    select(obj, "JawOpen", {1})
    # per mouse move, as the transform does it: the key moves with its handles
    for v in (0.3, 0.5, 0.9, 1.4, 2.0):
        move_key(obj, "JawOpen", 1, 10, v)
        update()
        assert keys(obj, "JawOpen")[1][1] <= 1.0 + 1e-6
    k = keys(obj, "JawOpen")
    assert k[1] == (10, pytest.approx(0.6, abs=1e-3))  # neighbours reach 0.3, they are capped by
    # their own neighbours (60 is outside the window and blocks frame 20 at <= 0.3)
    sessions.flush()
    assert violations(s) == []


def test_drag_result_depends_only_on_position(enable):
    obj = jaw()
    s = enable()
    load_requirements(s, REQ_STEP)
    deselect_all(obj)
    select(obj, "JawOpen", {1})
    for v in (0.6, 0.1, 0.55, 0.45):
        move_key(obj, "JawOpen", 1, 10, v)
        update()
    wiggly = keys(obj, "JawOpen")
    sessions.flush()
    bpy.ops.wm.read_homefile(use_empty=True)
    sessions.drop_sessions()
    obj = jaw()
    s = enable()
    load_requirements(s, REQ_STEP)
    deselect_all(obj)
    select(obj, "JawOpen", {1})
    move_key(obj, "JawOpen", 1, 10, 0.45)
    update()
    assert keys(obj, "JawOpen") == wiggly


def test_drag_past_neighbour_with_resort(enable):
    obj = jaw()
    s = enable()
    load_requirements(s, REQ_GAP)
    deselect_all(obj)
    select(obj, "JawOpen", {1})
    # Blender re-sorts the array while the key passes frame 20: emulate with FCurve.update()
    move_key(obj, "JawOpen", 1, 25, 0.2)
    fcurve(obj, "JawOpen").update()
    update()
    k = keys(obj, "JawOpen")
    sessions.flush()
    assert violations(s) == []
    times = sorted(t for t, _ in k)
    assert all(b - a >= 4 for a, b in zip(times, times[1:]))
    assert len(k) == 4


def test_multi_channel_selection_move(enable):
    obj = jaw()
    s = enable()
    load_requirements(s, REQ_GAP)
    deselect_all(obj)
    select(obj, "JawOpen", {1})
    select(obj, "Smile", {1})
    move_key(obj, "JawOpen", 1, 12, 0.2)
    move_key(obj, "Smile", 1, 17, 0.3)
    update()
    assert s.pending is not None and len(s.pending.grabbed) == 2
    assert keys(obj, "JawOpen")[1] == (12, pytest.approx(0.2))
    assert keys(obj, "Smile")[1] == (17, pytest.approx(0.3))
    sessions.flush()
    assert violations(s) == []


def test_typed_value_co_ui(enable):
    obj = jaw()
    s = enable()
    deselect_all(obj)
    select(obj, "JawOpen", {2})
    fcurve(obj, "JawOpen").keyframe_points[2].co_ui = (20, 3.0)  # what the sidebar field sets
    update()
    assert keys(obj, "JawOpen")[2][1] == pytest.approx(1.0)  # stopped at the slider max
    sessions.flush()
    assert violations(s) == []


def test_keyframe_insert_accepted(enable):
    obj = jaw()
    s = enable()
    load_requirements(s, REQ_GAP)
    kb = obj.data.shape_keys.key_blocks["JawOpen"]
    kb.value = 0.4
    kb.keyframe_insert("value", frame=40)
    update()
    k = keys(obj, "JawOpen")
    assert (40.0, pytest.approx(0.4)) in k
    ch = s.channels[s.by_name["JawOpen"]]
    assert s.model.channel_cp_count(ch.cid) == 5
    assert ch.good.n == 5


def test_repair_moves_keys_in_time_as_the_same_keys(enable):
    obj = jaw(((1, 0.0), (10, 0.2), (12, 0.3), (20, 0.0), (60, 0.0)))
    s = enable()
    kp = fcurve(obj, "JawOpen").keyframe_points
    for j in (1, 2):
        kp[j].interpolation = 'CONSTANT'  # what only these keys themselves carry
    for k in kp:
        k.handle_left_type = k.handle_right_type = 'FREE'  # handles Blender leaves where put
    load_requirements(s, REQ_GAP)  # frames 10 and 12 are too close: Repair moves one in time
    assert violations(s)
    hl0, _hr0 = handles(obj, "JawOpen")
    t0 = [t for t, _v in keys(obj, "JawOpen")]
    s.apply_edit(s.model.solve(engine.CHOICE_BEST, 0))
    assert violations(s) == []
    k = keys(obj, "JawOpen")
    ch = s.channels[s.by_name["JawOpen"]]
    ids, ts, vs = s.model.channel_get_cps(ch.cid)
    assert [(pytest.approx(t), pytest.approx(v, abs=1e-4)) for t, v in zip(ts, vs)] == k
    assert len(k) == 5 and [t for t, _v in k] != t0
    kp = fcurve(obj, "JawOpen").keyframe_points
    assert [kp[j].interpolation for j in range(5)].count('CONSTANT') == 2  # moved, not made anew
    hl1, _hr1 = handles(obj, "JawOpen")
    for j in range(5):  # each key's handles moved with it
        assert hl1[2 * j] == pytest.approx(hl0[2 * j] + k[j][0] - t0[j], abs=1e-4)
    assert ch.good.n == 5 and list(ch.good.ids) == ids


def test_keyframe_insert_conflict_removes_key(enable):
    obj = jaw()
    s = enable()
    load_requirements(s, REQ_GAP)
    before = keys(obj, "JawOpen")
    kb = obj.data.shape_keys.key_blocks["JawOpen"]
    kb.value = 0.4
    # frame 12 is 2 frames after a key: the policy may move neighbours, but the inserted key is
    # set and frames 10 and 20 are both within 8 of it; with keep timing nothing can move
    bpy.context.scene.mien.block_keep_timing = True
    kb.keyframe_insert("value", frame=12)
    update()
    assert keys(obj, "JawOpen") == before
    assert s.model.channel_cp_count(0) == 4
    assert "no acceptable repair" in s.status
    # libmien's cp_insert may find the new key room elsewhere (frame 14) rather than report a
    # conflict; the add-on refuses a key that cannot stay where it was put, so the message
    # names the frame, not the requirement
    assert "frame 12" in s.status or "key gap" in s.status


def test_insert_on_unanimated_shape_key(enable):
    obj = jaw()
    obj.shape_key_add(name="Blink", from_mix=False)
    s = enable()
    kb = obj.data.shape_keys.key_blocks["Blink"]
    kb.value = 0.7
    kb.keyframe_insert("value", frame=5)
    update()
    ch = s.channels[s.by_name["Blink"]]
    assert s.model.channel_cp_count(ch.cid) == 1
    assert keys(obj, "Blink") == [(5.0, pytest.approx(0.7))]


def test_delete_key(enable):
    obj = jaw()
    s = enable()
    kp = fcurve(obj, "JawOpen").keyframe_points
    kp.remove(kp[2])
    update()
    assert s.model.channel_cp_count(0) == 3
    assert [t for t, _ in keys(obj, "JawOpen")] == [1.0, 10.0, 60.0]


def test_delete_key_repairs(enable):
    obj = jaw(((1, 0.0), (10, 0.25), (20, 0.5), (30, 0.25), (60, 0.0)))
    s = enable()
    load_requirements(s, REQ_STEP)
    assert violations(s) == []
    kp = fcurve(obj, "JawOpen").keyframe_points
    kp.remove(kp[1])  # 0 -> 0.6 in one step now: repaired or refused, never left violating
    update()
    sessions.flush()
    assert violations(s) == []
    k = keys(obj, "JawOpen")
    assert len(k) in (4, 5)


def test_enforcement_off_does_nothing(enable):
    obj = jaw()
    s = enable()
    bpy.context.scene.mien.enabled = False
    fcurve(obj, "JawOpen").keyframe_points[1].co = (10, 1.7)
    update()
    assert keys(obj, "JawOpen")[1] == (10, pytest.approx(1.7))


def test_local_constraint_same_time(enable):
    obj = jaw()
    s = enable()
    deselect_all(obj)
    select(obj, "JawOpen", {1})
    select(obj, "Smile", {1})
    r = bpy.ops.mien.add_local_constraint(kind='SAME_TIME', lo=0, hi=0, name="sync")
    assert r == {'FINISHED'}
    sessions.flush()
    kj, ks = keys(obj, "JawOpen"), keys(obj, "Smile")
    assert kj[1][0] == ks[1][0]
    assert violations(s) == []
    # moving one of them now moves the other (or stops)
    deselect_all(obj)
    select(obj, "JawOpen", {1})
    t0 = keys(obj, "JawOpen")[1][0]
    move_key(obj, "JawOpen", 1, t0 + 2, keys(obj, "JawOpen")[1][1])
    update()
    sessions.flush()
    assert keys(obj, "JawOpen")[1][0] == keys(obj, "Smile")[1][0]
    assert violations(s) == []


def test_local_constraint_needs_right_selection(enable):
    obj = jaw()
    enable()
    deselect_all(obj)
    select(obj, "JawOpen", {1})
    with pytest.raises(RuntimeError):
        bpy.ops.mien.add_local_constraint(kind='TIME_DIFF', lo=1, hi=5)


def test_repaired_neighbours_move_with_their_handles(enable):
    obj = make_face({"JawOpen": [(1, 0.0), (10, 0.2), (20, 0.0), (60, 0.0)]},
                    interpolation='BEZIER')
    s = enable()
    load_requirements(s, REQ_STEP)
    hl0, hr0 = handles(obj, "JawOpen")
    k0 = keys(obj, "JawOpen")
    deselect_all(obj)
    select(obj, "JawOpen", {1})
    move_key(obj, "JawOpen", 1, 10, 0.5)
    update()
    k1 = keys(obj, "JawOpen")
    hl1, hr1 = handles(obj, "JawOpen")
    assert k1[2][1] == pytest.approx(0.2, abs=1e-4)  # repaired: 0.5 - 0.3
    for j in range(4):  # every key's handles moved by exactly its key's offset
        dt, dv = k1[j][0] - k0[j][0], k1[j][1] - k0[j][1]
        assert hl1[2 * j] == pytest.approx(hl0[2 * j] + dt, abs=1e-5)
        assert hl1[2 * j + 1] == pytest.approx(hl0[2 * j + 1] + dv, abs=1e-5)
        assert hr1[2 * j] == pytest.approx(hr0[2 * j] + dt, abs=1e-5)
        assert hr1[2 * j + 1] == pytest.approx(hr0[2 * j + 1] + dv, abs=1e-5)
    sessions.flush()


def test_drag_moves_read_only_the_grabbed_keys(enable, monkeypatch):
    """A mouse move of a drag reads the grabbed keys, not whole channels: its cost does not grow
    with the take. Only when a key passes a neighbour (Blender re-sorts) is the channel read."""
    from mien import curves as smod
    long = [(f, 0.0) for f in range(1, 2001, 2)]
    obj = make_face({"JawOpen": long, "Smile": [(1, 0.1), (15, 0.3), (40, 0.1)]})
    s = enable()
    load_requirements(s, REQ_STEP)
    deselect_all(obj)
    select(obj, "JawOpen", {500})
    move_key(obj, "JawOpen", 500, 1001, 0.2)  # the key at frame 1001
    update()
    assert s.pending is not None
    reads = []
    for name in ("read_fcurve", "read_co", "read_sel", "read_full"):
        orig = getattr(smod, name)
        monkeypatch.setattr(smod, name, lambda *a, _o=orig, _n=name, **k: (reads.append(_n), _o(*a, **k))[1])
    for v in (0.3, 0.5, 0.9, 0.4):
        move_key(obj, "JawOpen", 500, 1001, v)
        update()
    assert reads == []
    assert keys(obj, "JawOpen")[500] == (1001.0, pytest.approx(0.4))
    assert keys(obj, "JawOpen")[499][1] == pytest.approx(0.1, abs=1e-4)
    # past the neighbour at 1003: Blender re-sorts, the channel is read and matched
    move_key(obj, "JawOpen", 500, 1004, 0.0)
    fcurve(obj, "JawOpen").update()
    update()
    assert "read_fcurve" in reads
    monkeypatch.undo()
    sessions.flush()
    assert violations(s) == []
    times = [t for t, _ in keys(obj, "JawOpen")]
    assert times == sorted(times) and len(times) == 1000


def test_cancelled_drag_shows_the_good_state(enable):
    """Right-click / Esc: Blender puts the grabbed keys back (not the repaired ones); Mien then
    shows the good state exactly and ends the edit."""
    obj = jaw()
    s = enable()
    load_requirements(s, REQ_STEP)
    before_k, before_h = keys(obj, "JawOpen"), handles(obj, "JawOpen")
    deselect_all(obj)
    select(obj, "JawOpen", {1})
    move_key(obj, "JawOpen", 1, 10, 0.55)
    update()
    assert keys(obj, "JawOpen")[0][1] > 0.2  # neighbours repaired during the drag
    move_key(obj, "JawOpen", 1, 10, 0.2)  # the cancel restores the grabbed key only
    update()
    assert keys(obj, "JawOpen") == before_k
    assert handles(obj, "JawOpen") == before_h
    assert s.pending is None


def test_edits_made_while_off_are_kept_when_turned_on(enable):
    """Turning enforcement on again starts from the curves as they are: what was edited while it
    was off is not taken for a new edit (and reverted) at the next update."""
    obj = jaw()
    s = enable()
    bpy.context.scene.mien.enabled = False
    fcurve(obj, "JawOpen").keyframe_points[1].co = (10, 1.7)
    update()
    bpy.context.scene.mien.enabled = True
    fcurve(obj, "Smile").keyframe_points[1].co = (15, 0.35)  # any later edit
    update()
    assert keys(obj, "JawOpen")[1] == (10, pytest.approx(1.7))
    assert keys(obj, "Smile")[1] == (15, pytest.approx(0.35))
    s2 = session()
    assert s2.model.cp_get(s2.channels[0].good.ids[1])[1] == pytest.approx(1.7)
