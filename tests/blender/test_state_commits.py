"""The state on the Key after edits of keys: a commit serialises mien_state_json only when the
state names one of the keys the edit touched (a local constraint's, an expression action's);
after every commit, whether it serialised or not, the Key holds exactly what a full
serialisation of the model gives. Undo and redo of a change of the requirements (a set posed or
withdrawn, requirements loaded, a local constraint added) keep the session, which is then what
a build from the restored file gives."""
import bpy

from conftest import (REQ_JAW_STEP, REQ_KEY_GAP, deselect_all, fcurve, load_requirements, move_key,
                      select, update)
from mien import engine, persistence, sessions
from test_undo_resync import assert_like_a_build, blender_keys, drag_jaw_key, ready


def stored(obj):
    return persistence.saved_state(obj.data.shape_keys)


def add_smile_local(s):
    """A local constraint on Smile's first two keys (the state names them by frame)."""
    ch = s.channels[s.by_name["Smile"]]
    s.model.local_add("smile gap", engine.LOCAL_TIME_DIFF, ch.good.ids[:2], 10.0, 20.0)
    s.model_changed()


def assert_state_is_the_models(obj, s):
    assert stored(obj) == s.model.state_json() == s.last_state


def test_commits_write_the_state_only_when_it_names_an_edited_key(enable):
    obj, s, _before = ready(enable)
    assert s.cp_channel.held_one_by_one() == 0  # each channel loaded whole: one range of ids
    add_smile_local(s)
    assert_state_is_the_models(obj, s)
    writes = s.state_writes
    drag_jaw_key(obj, 0.6)  # the jaw's keys: the state names none of them
    assert s.state_writes == writes
    assert_state_is_the_models(obj, s)
    kp = fcurve(obj, "JawOpen").keyframe_points
    kp.remove(kp[3], fast=True)  # a deleted key, then an inserted one
    update()
    kb = obj.data.shape_keys.key_blocks["JawOpen"]
    kb.value = 0.1
    kb.keyframe_insert("value", frame=45)
    update()
    assert s.state_writes == writes
    assert_state_is_the_models(obj, s)
    deselect_all(obj)  # Smile's second key, which the local constraint names by its frame
    select(obj, "Smile", {1})
    move_key(obj, "Smile", 1, 17, 0.3)
    update()
    sessions.flush()
    assert s.state_writes == writes + 1
    assert_state_is_the_models(obj, s)
    assert '"time":17.0' in stored(obj)
    kp = fcurve(obj, "Smile").keyframe_points
    kp.remove(kp[0], fast=True)  # a key it names deleted: the constraint goes with it
    update()
    assert s.state_writes == writes + 2
    assert_state_is_the_models(obj, s)
    assert "smile gap" not in stored(obj)


def test_undo_and_redo_of_withdrawing_a_set_keep_the_session(enable):
    obj, s, before = ready(enable)
    restored = []  # the pose flags alone are set: the state is not restored whole
    state_restore = s.model.state_restore
    s.model.state_restore = lambda text: (restored.append(text), state_restore(text))
    s.model.set_posed("face", False)
    s.model_changed()
    bpy.ops.ed.undo_push(message="Pose Requirement Set")
    assert not s.model.requirements()["requirements"][0]["posed"]
    for op, posed in ((bpy.ops.ed.undo, True), (bpy.ops.ed.redo, False)):
        assert op() == {'FINISHED'}
        update()
        assert sessions.get_session() is s, "the session was built again"
        assert [r["posed"] for r in s.model.requirements()["requirements"]] == [posed]
        assert blender_keys(bpy.data.objects["Face"]) == before
        assert_like_a_build(s)
    assert restored == []
    # withdrawn: a jump the jaw step forbids is kept as it is
    fcurve(bpy.data.objects["Face"], "JawOpen").keyframe_points[1].co = (10, 0.9)
    update()
    assert abs(fcurve(bpy.data.objects["Face"], "JawOpen").keyframe_points[0].co[1]) < 1e-6


def test_undo_and_redo_of_loading_requirements_keep_the_session(enable):
    obj, s, before = ready(enable)
    load_requirements(s, REQ_KEY_GAP, origin="gap.toml")
    bpy.ops.ed.undo_push(message="Load Requirements")
    after = blender_keys(obj)
    loaded = [r["name"] for r in s.model.requirements()["requirements"]]
    assert loaded == ["jaw step", "key gap"]
    for op, names, keys in ((bpy.ops.ed.undo, ["jaw step"], before),
                            (bpy.ops.ed.redo, loaded, after)):
        assert op() == {'FINISHED'}
        update()
        assert sessions.get_session() is s, "the session was built again"
        assert [r["name"] for r in s.model.requirements()["requirements"]] == names
        assert blender_keys(bpy.data.objects["Face"]) == keys
        assert_like_a_build(s)


def test_undo_and_redo_of_a_local_constraint_keep_the_session(enable):
    obj, s, before = ready(enable)
    add_smile_local(s)
    bpy.ops.ed.undo_push(message="Add Local Constraint")
    with_local = stored(obj)
    assert "smile gap" in with_local
    for op, has_local in ((bpy.ops.ed.undo, False), (bpy.ops.ed.redo, True)):
        assert op() == {'FINISHED'}
        update()
        assert sessions.get_session() is s, "the session was built again"
        assert ("smile gap" in s.model.state_json()) == has_local
        assert blender_keys(bpy.data.objects["Face"]) == before
        assert_like_a_build(s)
    assert s.model.state_json() == with_local
    # the kept session's next commit that touches the constraint's keys writes it anew
    obj = bpy.data.objects["Face"]
    deselect_all(obj)
    select(obj, "Smile", {1})
    move_key(obj, "Smile", 1, 17, 0.3)
    update()
    sessions.flush()
    assert_state_is_the_models(obj, s)
    assert '"time":17.0' in stored(obj)


def test_enforcement_switched_on_again_keeps_the_session(enable):
    """Keys edited while enforcement was off are taken as they are, neither repaired nor
    reverted: the session is kept when the model can hold them, built again otherwise, and is
    in either case what a build gives."""
    obj, s, _before = ready(enable)
    props = bpy.context.scene.mien
    props.enabled = False
    fcurve(obj, "Smile").keyframe_points[1].co = (15, 0.25)  # within every requirement
    update()
    props.enabled = True
    assert sessions.get_session() is s
    assert_like_a_build(s)
    props.enabled = False
    fcurve(obj, "JawOpen").keyframe_points[1].co = (10, 0.9)  # breaks the jaw step: kept so
    update()
    props.enabled = True
    s2 = sessions.get_session()
    assert abs(fcurve(obj, "JawOpen").keyframe_points[1].co[1] - 0.9) < 1e-6
    assert abs(fcurve(obj, "JawOpen").keyframe_points[0].co[1]) < 1e-6, "repaired on switching on"
    assert_like_a_build(s2)
