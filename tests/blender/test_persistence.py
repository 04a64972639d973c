"""Requirement sets, local constraints and pose states are saved in the .blend and come back."""
import os
import tempfile

import bpy
import pytest

from conftest import deselect_all, fcurve, keys, load_requirements, make_face, move_key, select, update
from mien import handlers, persistence, sessions

REQ = '''
set = "face"
source = "physical"
[[requirement]]
name = "jaw range"
scope = "channel"
channel = "JawOpen"
constraint = "v in [0, 0.8]"
'''


def test_state_survives_save_and_reload(enable):
    obj = make_face({"JawOpen": [(1, 0.0), (10, 0.2), (20, 0.0)], "Smile": [(1, 0.1), (10, 0.3)]})
    s = enable()
    load_requirements(s, REQ)
    deselect_all(obj)
    select(obj, "JawOpen", {1})
    select(obj, "Smile", {1})
    assert bpy.ops.mien.add_local_constraint(kind='SAME_TIME', name="sync jaw smile") == {'FINISHED'}
    path = os.path.join(tempfile.mkdtemp(prefix="mien-persist-"), "face.blend")
    bpy.ops.wm.save_as_mainfile(filepath=path)
    assert persistence.STATE_PROPERTY in obj.data.shape_keys.keys()

    bpy.ops.wm.read_homefile(use_empty=True)
    assert sessions.all_sessions() == []
    bpy.ops.wm.open_mainfile(filepath=path)
    obj = bpy.data.objects["Face"]
    bpy.context.view_layer.objects.active = obj
    assert bpy.context.scene.mien.enabled
    s = sessions.get_session()
    names = {r["name"]: r for r in s.model.requirements()["requirements"]}
    assert "jaw range" in names and "sync jaw smile" in names
    assert names["jaw range"]["set"] == "face"
    # the restored constraints are enforced: the value range holds on a script edit
    fcurve(obj, "JawOpen").keyframe_points[2].co = (20, 0.95)
    update()
    assert keys(obj, "JawOpen")[2] == (20.0, 0.0)
    # and the local constraint binds the restored CPs: moving the jaw key moves the smile key
    deselect_all(obj)
    select(obj, "JawOpen", {1})
    move_key(obj, "JawOpen", 1, 12, 0.2)
    update()
    sessions.flush()
    assert keys(obj, "JawOpen")[1][0] == keys(obj, "Smile")[1][0]


def test_withdrawn_set_stays_withdrawn(enable):
    obj = make_face({"JawOpen": [(1, 0.0), (10, 0.2)]})
    s = enable()
    load_requirements(s, REQ)
    assert bpy.ops.mien.pose_set(set_name="face", posed=False) == {'FINISHED'}
    path = os.path.join(tempfile.mkdtemp(prefix="mien-persist-"), "w.blend")
    bpy.ops.wm.save_as_mainfile(filepath=path)
    bpy.ops.wm.open_mainfile(filepath=path)
    bpy.context.view_layer.objects.active = bpy.data.objects["Face"]
    s = sessions.get_session()
    reqs = s.model.requirements()["requirements"]
    assert [r["posed"] for r in reqs if r["name"] == "jaw range"] == [False]
    # withdrawn: 0.95 is accepted now
    obj = bpy.data.objects["Face"]
    fcurve(obj, "JawOpen").keyframe_points[1].co = (10, 0.95)
    update()
    assert keys(obj, "JawOpen")[1] == (10.0, pytest.approx(0.95))


def test_session_after_undo_handler(enable):
    """undo_post re-resolves the F-curves by name (the references are dead after undo) and keeps
    a session whose keys and state are still the Key's; a state it does not have drops it, and
    the next use builds it from the state on the Key."""
    obj = make_face({"JawOpen": [(1, 0.0), (10, 0.2)]})
    s = enable()
    load_requirements(s, REQ)
    handlers.on_undo_redo()
    assert sessions.all_sessions() == [s]
    assert s.channels[0].fcurve == fcurve(obj, "JawOpen")
    s.model.requirements_load_string(REQ.replace("jaw range", "jaw range 2"), "other.toml")
    handlers.on_undo_redo()
    assert sessions.all_sessions() == []
    s2 = sessions.get_session()
    assert [r["name"] for r in s2.model.requirements()["requirements"]] == ["jaw range"]
    assert s2.channels[0].fcurve == fcurve(obj, "JawOpen")


def _action_keys(s, action):
    """The (channel, frame, value) of every key an expression action owns."""
    out = []
    for cp in action["cps"]:
        ch = s.channels[s.cp_channel[cp]]
        t, v = ch.good.pos(cp)
        out.append((ch.name, round(t, 3), round(v, 4)))
    return sorted(out)


def test_expression_actions_survive_save_and_reload(enable):
    root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    obj = make_face({"mouthSmileLeft": [(1, 0.0), (200, 0.0)],
                     "mouthSmileRight": [(1, 0.0), (200, 0.0)]})
    s = enable()
    props = bpy.context.scene.mien
    props.expressions_path = os.path.join(root, "expressions")
    assert bpy.ops.mien.load_expressions() == {'FINISHED'}
    props.expression = "smile"
    bpy.context.scene.frame_set(50)
    assert bpy.ops.mien.insert_expression() == {'FINISHED'}
    acts = s.model.actions()["actions"]
    assert len(acts) == 1 and acts[0]["expression"] == "smile"
    owned = _action_keys(s, acts[0])
    assert len(owned) == 8  # four CPs per side (paper Table 2)
    # the keys are in Blender
    for name, t, v in owned:
        assert any(abs(kt - t) < 1e-3 and abs(kv - v) < 1e-4 for kt, kv in keys(obj, name))
    path = os.path.join(tempfile.mkdtemp(prefix="mien-persist-"), "expr.blend")
    bpy.ops.wm.save_as_mainfile(filepath=path)
    bpy.ops.wm.open_mainfile(filepath=path)
    bpy.context.view_layer.objects.active = bpy.data.objects["Face"]
    s2 = sessions.get_session()
    acts2 = s2.model.actions()["actions"]
    assert [a["expression"] for a in acts2] == ["smile"]
    assert _action_keys(s2, acts2[0]) == owned
    # its constraints are posed again: moving its peak key out of [0.7, 1] is refused/stopped
    obj = bpy.data.objects["Face"]
    peak = max(owned, key=lambda x: x[2] if x[0] == "mouthSmileRight" else -1)
    kp = fcurve(obj, "mouthSmileRight").keyframe_points
    j = next(i for i, k in enumerate(kp) if abs(k.co[0] - peak[1]) < 1e-3)
    kp[j].co = (kp[j].co[0], 0.2)
    update()
    assert fcurve(obj, "mouthSmileRight").keyframe_points[j].co[1] >= 0.7 - 1e-4
