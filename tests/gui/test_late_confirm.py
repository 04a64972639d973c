"""A drag whose last mouse move and confirming click reach Blender together (real window,
simulated input): both are handled in one pass of the event loop, so Blender pushes the "Move"
undo step with the keys where the mouse left them, before Mien's handler repairs that move.

Click the key at frame 10, press G, move it a little, then in one go move it far beyond what the
requirement allows and click: the key stops at its boundary (0.6) and its neighbours are
repaired (0.3). One Ctrl+Z restores the state before the drag exactly; Ctrl+Shift+Z brings the
repaired keys back exactly, not the unrepaired ones the undo step holds.
"""
import os
import sys

import bpy

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import common  # noqa: E402
from common import all_keys, ev, key_to_window, keys  # noqa: E402
from mien import enforcement  # noqa: E402

from conftest import REQ_JAW_STEP  # noqa: E402  (tests/blender/conftest.py)


def O():
    return bpy.data.objects["Face"]  # references die on undo: look it up each time


def watch_for_late_moves():
    """Wrap the handler's entry: a list that gets True for each pass that finds a drag going
    on whose transform has already finished (its operator is registered)."""
    seen = []
    process = enforcement.process

    def watching(s, full=False):
        p = s.pending
        if p is not None and not full and p.op_marker is not None:
            marker = enforcement.operator_marker()
            seen.append(marker is not None and marker != p.op_marker)
        return process(s, full)

    enforcement.process = watching
    return seen


def scenario(res):
    win, area = yield from common.face_in_graph_editor(REQ_JAW_STEP)
    before = all_keys(O())
    late = watch_for_late_moves()

    x, y = yield from common.grab_key(win, area, 10, 0.2)
    _, y_low = key_to_window(area, 10, 0.3)
    for i in range(1, 4):
        ev(win, 'MOUSEMOVE', 'NOTHING', x, y + (y_low - y) * i / 3)
        yield 0.1
    yield 0.3
    res.check(common.sessions.get_session().pending is not None, "the drag is going on")
    res.check(not any(late), "no pass so far found the transform finished (%s)" % late)
    # the last move and the confirm in one step of the test: one pass of Blender's event loop
    _, y_top = key_to_window(area, 10, 0.98)
    ev(win, 'MOUSEMOVE', 'NOTHING', x, y_top)
    ev(win, 'LEFTMOUSE', 'PRESS', x, y_top)
    ev(win, 'LEFTMOUSE', 'RELEASE', x, y_top)
    yield 1.0
    res.check(any(late), "Mien's handler saw the last move after the transform had finished (%s)" % late)
    k = keys(O(), "JawOpen")
    res.check(abs(k[1][0] - 10) < 1e-6, "the key kept its frame (%g)" % k[1][0])
    res.check(abs(k[1][1] - 0.6) < 2e-3, "the key stopped at the boundary 0.6 (%.4f)" % k[1][1])
    res.check(abs(k[0][1] - 0.3) < 2e-3 and abs(k[2][1] - 0.3) < 2e-3,
              "the neighbours were repaired to 0.3 (%.4f, %.4f)" % (k[0][1], k[2][1]))
    s = common.sessions.get_session()
    res.check(s.pending is None, "the edit was committed after the confirm")
    v = common.real_violations(s)
    res.check(v == [], "every requirement holds after the drag (%d violations)" % len(v))
    after = all_keys(O())
    common.screenshot(win, "late_confirm.png")
    yield from common.undo_redo(res, win, x, y_top, lambda: all_keys(O()), before, after, "late confirm")
    s = common.sessions.get_session()
    res.check(common.real_violations(s) == [], "every requirement holds after redo")


common.run(scenario)
