"""Undo and redo keep the session when the restored curves and state are ones it can take back
(resync.py): a drag, a typed value, a deleted and an inserted key come back by edits of the
model, with no channel loaded again; the kept model is exactly what a build from the restored
file gives (the same keys, the same state, the same check), and it enforces the requirements
afterwards. Undo of a change of the requirements themselves: test_state_commits.py."""
import array

import bpy

from conftest import (REQ_JAW_STEP, REQ_KEY_GAP, deselect_all, fcurve, handles, keys, load_requirements,
                      make_face, move_key, push_undo_before_the_handler, select, update)
from mien import persistence, resync, sessions
from mien.session import Session



def ready(enable, jaw=((1, 0.0), (10, 0.2), (20, 0.0), (30, 0.1), (60, 0.0))):
    """A face with the jaw step posed, its undo step pushed: (object, session, its keys)."""
    obj = make_face({"JawOpen": list(jaw), "Smile": [(1, 0.1), (15, 0.3), (40, 0.1)]})
    s = enable()
    load_requirements(s, REQ_JAW_STEP)
    bpy.ops.ed.undo_push(message="ready")
    return obj, s, blender_keys(obj)


def drag_jaw_key(obj, value):
    """The jaw's second key dragged to `value` and confirmed, its undo step pushed."""
    deselect_all(obj)
    select(obj, "JawOpen", {1})
    move_key(obj, "JawOpen", 1, 10, value)
    update()
    sessions.flush()
    bpy.ops.ed.undo_push(message="Move Keyframes")
    return blender_keys(obj)


def blender_keys(obj):
    return {name: keys(obj, name) for name in ("JawOpen", "Smile")}


def assert_like_a_build(s):
    """The kept session's model equals one built from scratch from what Blender shows now."""
    fresh = Session(bpy.context.view_layer.objects.active, sessions._settings_fn)
    assert fresh.build_error == ""
    assert s.model.state_json() == fresh.model.state_json()
    for ch, fch in zip(s.channels, fresh.channels):
        _ids, ts, vs = s.model.channel_get_cps(ch.cid)
        _fids, fts, fvs = fresh.model.channel_get_cps(fch.cid)
        # a build reads Blender's float32 keys; the kept model may hold the grid value they
        # round from, as after any commit
        assert (f32s(ts), f32s(vs)) == (f32s(fts), f32s(fvs)), ch.name
        assert list(ch.good.co) == list(fch.good.co), ch.name
        assert sorted(ch.good.ids) == sorted(cp for cp, i in s.cp_channel.items() if s.channels[i] is ch)
    assert without_ids(s.model.check()) == without_ids(fresh.model.check())
    fresh.model.close()


def f32s(xs):
    return list(array.array("f", xs))


def without_ids(x):
    """A check's JSON without CP ids (a build numbers its CPs anew), numbers as float32."""
    if isinstance(x, dict):
        return {k: without_ids(v) for k, v in x.items() if k not in ("cp", "cps")}
    if isinstance(x, list):
        return [without_ids(v) for v in x]
    if isinstance(x, float):
        return f32s([x])[0]
    return x


def undo_and_redo(s, obj, before, after):
    """Ctrl+Z shows `before` exactly, Ctrl+Shift+Z `after`, each with the same session kept."""
    for op, want in ((bpy.ops.ed.undo, before), (bpy.ops.ed.redo, after)):
        assert op() == {'FINISHED'}
        update()
        obj = bpy.data.objects["Face"]
        assert blender_keys(obj) == want
        assert sessions.get_session() is s, "the session was built again"
        assert resync.reloaded == []
        assert_like_a_build(s)
    return obj


def test_drag_undo_and_redo_keep_the_session(enable):
    obj, s, before = ready(enable)
    after = drag_jaw_key(obj, 0.6)  # the jaw step pulls its neighbours up
    assert after["JawOpen"][0][1] > 0.0
    obj = undo_and_redo(s, obj, before, after)
    # still enforcing: a typed value far above its neighbours pulls them along
    fcurve(obj, "JawOpen").keyframe_points[1].co = (10, 0.9)
    update()
    k = keys(obj, "JawOpen")
    assert abs(k[1][1] - 0.9) < 1e-4 and k[2][1] > 0.3, k
    assert all(abs(b[1] - a[1]) <= 0.3 + 1e-4 for a, b in zip(k, k[1:])), k


def test_redo_of_a_one_shot_edit_shows_its_repair_again(enable, monkeypatch):
    """A typed value's undo step is pushed before Mien repairs (as Blender's UI does), so it
    holds the unrepaired keys; once a later step is pushed, the repair is in no step. Redo to
    the typed value's step shows the repair Mien remembered, keys and handles exactly."""
    obj, s, before = ready(enable)
    select(obj, "JawOpen", {1})
    move_key(obj, "JawOpen", 1, 10, 0.9)
    push_undo_before_the_handler("Value")
    assert keys(obj, "JawOpen")[2][1] == 0.0  # the step holds the keys as typed
    update()
    sessions.flush()
    repaired = blender_keys(obj)
    repaired_handles = {name: handles(obj, name) for name in repaired}
    assert repaired["JawOpen"][1][1] > 0.89 and repaired["JawOpen"][2][1] > 0.55, repaired
    fcurve(obj, "Smile").keyframe_points[1].co = (15, 0.35)  # a later edit, its own step
    update()
    bpy.ops.ed.undo_push(message="Value")
    shown = []
    reapply = persistence.reapply_repair
    monkeypatch.setattr(persistence, "reapply_repair", lambda *a, **k: shown.append(reapply(*a, **k)) or shown[-1])
    for _ in range(2):
        assert bpy.ops.ed.undo() == {'FINISHED'}
        update()
    assert blender_keys(bpy.data.objects["Face"]) == before
    assert bpy.ops.ed.redo() == {'FINISHED'}
    obj = bpy.data.objects["Face"]
    assert shown and shown[-1] is True, "redo did not show the remembered repair"
    assert blender_keys(obj) == repaired
    assert {name: handles(obj, name) for name in repaired} == repaired_handles
    update()
    assert blender_keys(obj) == repaired
    assert sessions.get_session() is s
    assert_like_a_build(s)


def test_undo_brings_back_values_between_grid_points(enable):
    """A capture's values lie between the value grid's points, where mien_change would round
    them: the repaired neighbours come back exactly all the same."""
    obj, s, before = ready(enable, jaw=((1, 0.0123456), (10, 0.2087654), (20, 0.0345678),
                                        (30, 0.1012345), (60, 0.0)))
    after = drag_jaw_key(obj, 0.7)
    assert after["JawOpen"][2] != before["JawOpen"][2]
    undo_and_redo(s, obj, before, after)


def test_delete_and_insert_undo_keep_the_session(enable):
    obj, s, before = ready(enable)
    kp = fcurve(obj, "JawOpen").keyframe_points
    kp.remove(kp[3], fast=True)
    update()
    bpy.ops.ed.undo_push(message="Delete Keyframes")
    deleted = blender_keys(obj)
    assert len(deleted["JawOpen"]) == 4
    obj = undo_and_redo(s, obj, before, deleted)
    kb = obj.data.shape_keys.key_blocks["JawOpen"]
    kb.value = 0.5
    kb.keyframe_insert("value", frame=40)
    update()
    bpy.ops.ed.undo_push(message="Insert Keyframe")
    inserted = blender_keys(obj)
    assert len(inserted["JawOpen"]) == 5
    undo_and_redo(s, obj, deleted, inserted)


def test_undo_of_replaced_requirements_keeps_the_session(enable):
    """Requirements loaded again under the same origin replace the text: undo and redo restore
    the other text on the same model."""
    obj, s, _before = ready(enable)
    load_requirements(s, REQ_KEY_GAP)
    bpy.ops.ed.undo_push(message="Load Requirements")
    after = blender_keys(obj)
    loaded = [r["name"] for r in s.model.requirements()["requirements"]]
    assert loaded != ["jaw step"]
    assert bpy.ops.ed.undo() == {'FINISHED'}
    assert sessions.get_session() is s
    assert [r["name"] for r in s.model.requirements()["requirements"]] == ["jaw step"]
    assert_like_a_build(s)
    assert bpy.ops.ed.redo() == {'FINISHED'}
    assert sessions.get_session() is s
    assert [r["name"] for r in s.model.requirements()["requirements"]] == loaded
    assert blender_keys(bpy.data.objects["Face"]) == after
    assert_like_a_build(s)


def test_an_edit_right_after_undo_is_enforced(enable):
    """The update undo causes itself is not compared again; the next edit is."""
    obj, s, before = ready(enable)
    drag_jaw_key(obj, 0.6)
    assert bpy.ops.ed.undo() == {'FINISHED'}
    obj = bpy.data.objects["Face"]
    assert blender_keys(obj) == before and sessions.get_session() is s
    fcurve(obj, "JawOpen").keyframe_points[1].co = (10, 0.9)  # no update in between
    update()
    k = keys(obj, "JawOpen")
    assert abs(k[1][1] - 0.9) < 1e-4 and k[0][1] > 0.5, k
