"""No native object outlives its use: after commits that fail, edits without an acceptable repair,
refused inserts (which roll the model back) and repairs with no solution, the engine holds one
model per session and no edit (engine.live_objects counts what the binding created and did not
destroy)."""
import gc

import bpy
import pytest

from conftest import FACE_SET, REQ_KEY_GAP, fcurve, jaw_face, keys, load_requirements, update
from mien import engine

IMPOSSIBLE = FACE_SET + '''[[requirement]]
name = "jaw impossible"
scope = "channel"
channel = "JawOpen"
constraint = "v in [0.5, 0.6]"
'''


def live():
    gc.collect()
    return engine.live_objects()


def test_failed_commits_free_their_edits():
    m = engine.Model()
    ch = m.channel_add("JawOpen", 0.0, 1.0, 0.0)
    cps = m.channel_set_cps(ch, [1.0, 10.0, 20.0], [0.0, 0.2, 0.0])
    before = live()
    for _ in range(20):
        edit = m.drag_begin([cps[1]])
        with pytest.raises(engine.MienError, match="no result to commit"):
            edit.commit()  # no successful update: mien_edit_commit fails
        assert not edit.alive
        with pytest.raises(engine.MienError, match="committed or cancelled already"):
            edit.commit()
    assert live() == before
    edit = m.drag_begin([cps[1]])
    edit.update([10.0], [0.3])
    edit.commit()
    assert live() == before
    assert m.cp_get(cps[1]) == (10.0, pytest.approx(0.3))
    m.close()
    assert live()["models"] == before["models"] - 1


def test_refused_edits_leave_one_model_and_no_edit(enable):
    obj = jaw_face()
    s = enable()
    load_requirements(s, REQ_KEY_GAP)
    assert live() == {"models": 1, "edits": 0}
    for _ in range(5):
        # out of the slider range: no acceptable repair, the good state is shown again
        fcurve(obj, "JawOpen").keyframe_points[1].co = (10, 1.7)
        update()
        assert "no acceptable repair" in s.status
        # a key 2 frames from another with Keep Timing: refused, the model is rolled back
        bpy.context.scene.mien.block_keep_timing = True
        obj.data.shape_keys.key_blocks["JawOpen"].value = 0.4
        obj.data.shape_keys.key_blocks["JawOpen"].keyframe_insert("value", frame=12)
        update()
        bpy.context.scene.mien.block_keep_timing = False
        assert "no acceptable repair" in s.status
        assert keys(obj, "JawOpen") == [(1.0, 0.0), (10.0, pytest.approx(0.2)), (20.0, 0.0),
                                        (60.0, 0.0)]
        assert live() == {"models": 1, "edits": 0}


def test_repair_without_solution_leaves_no_edit(enable):
    jaw_face()
    s = enable()
    load_requirements(s, IMPOSSIBLE)
    bpy.context.scene.mien.block_keep_values = True
    for _ in range(5):
        with pytest.raises(RuntimeError, match="No animation meets every posed requirement"):
            bpy.ops.mien.repair()
        assert live() == {"models": 1, "edits": 0}
    bpy.context.scene.mien.block_keep_values = False
    assert bpy.ops.mien.repair(dry_run=True) == {'FINISHED'}
    assert live() == {"models": 1, "edits": 0}
