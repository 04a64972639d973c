"""One-shot edits in a real window: Blender pushes their undo step before Mien repairs (the UI
pushes it as the operator or field finishes, the depsgraph handler runs after), so these tests
do the same: change, push the step, let the event loop run the handler. Then one Ctrl+Z restores
the state before the edit exactly, and Ctrl+Shift+Z brings back the repaired state (not the
unrepaired one the step holds).
A. keyframe_insert that needs a repair of its neighbours; B. one that has no acceptable repair;
C. a value typed into the active key (co_ui, what the F-Curve sidebar field sets)."""
import os
import sys

import bpy

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import common  # noqa: E402
from common import all_keys, ev, keys, screenshot  # noqa: E402

from conftest import REQ_JAW_STEP, push_undo_before_the_handler  # noqa: E402

REQ = REQ_JAW_STEP


def O():
    return bpy.data.objects["Face"]


def approx(a, b, tol=2e-3):
    return len(a) == len(b) and all(abs(p[0] - q[0]) < tol and abs(p[1] - q[1]) < tol
                                    for p, q in zip(a, b))


def scenario(res):
    win, area = yield from common.face_in_graph_editor(REQ)
    x, y = area.x + area.width // 2, area.y + area.height // 2
    ev(win, 'MOUSEMOVE', 'NOTHING', x, y)

    # ---- A. insert a key that needs its neighbours repaired
    before = all_keys(O())
    kb = O().data.shape_keys.key_blocks["JawOpen"]
    kb.value = 0.6
    kb.keyframe_insert("value", frame=15)
    push_undo_before_the_handler("Insert Keyframe")
    yield 0.8
    k = keys(O(), "JawOpen")
    res.check(approx(k, [(1, 0.0), (10, 0.3), (15, 0.6), (20, 0.3), (60, 0.0)]),
              "A: the key was inserted and its neighbours repaired (%s)" % k)
    after = all_keys(O())
    screenshot(win, "insert_repaired.png")
    yield from common.undo_redo(res, win, x, y, lambda: all_keys(O()), before, after, "A")
    s = common.sessions.get_session()
    res.check(common.real_violations(s) == [], "A: every requirement holds after redo")

    # ---- B. an insert with no acceptable repair (values of other keys are kept)
    bpy.context.scene.mien.block_keep_values = True
    bpy.ops.ed.undo_push(message="keep values")
    yield 0.5
    before_b = all_keys(O())
    kb = O().data.shape_keys.key_blocks["JawOpen"]
    kb.value = 0.95
    kb.keyframe_insert("value", frame=40)
    push_undo_before_the_handler("Insert Keyframe")
    yield 0.8
    res.check(all_keys(O()) == before_b, "B: the rejected key is gone, the rest exactly as before")
    s = common.sessions.get_session()
    res.check("no acceptable repair" in s.status, "B: the status says why (%s)" % s.status)
    screenshot(win, "insert_rejected.png")
    yield from common.undo_redo(res, win, x, y, lambda: all_keys(O()), before_b, before_b, "B")
    scene = bpy.context.scene
    scene.mien.block_keep_values = False
    bpy.ops.ed.undo_push(message="no keep values")
    yield 0.5

    # ---- C. a value typed into the active key (the sidebar field sets co_ui)
    before_c = all_keys(O())
    fc = common.compat.find_fcurve(O().data.shape_keys, 'key_blocks["JawOpen"].value')
    for i, kp in enumerate(fc.keyframe_points):
        kp.select_control_point = (i == 1)
    # 20 is held at <= 0.3 by the blocked key at 60, so 15 stays <= 0.6 and 10 <= 0.9
    fc.keyframe_points[1].co_ui = (10, 0.95)
    push_undo_before_the_handler("Value")
    yield 0.8
    k = keys(O(), "JawOpen")
    res.check(abs(k[1][1] - 0.9) < 2e-3, "C: the typed key stopped at its boundary 0.9 (%.4f)" % k[1][1])
    s = common.sessions.get_session()
    common.sessions.flush()
    res.check(common.real_violations(s) == [], "C: every requirement holds")
    after_c = all_keys(O())
    yield from common.undo_redo(res, win, x, y, lambda: all_keys(O()), before_c, after_c, "C")


common.run(scenario)
