"""A user drags a key in the Graph Editor past its feasible range (real window, simulated input).

1. Click the key at frame 10, press G, drag it up far beyond what the requirement allows,
   click to confirm: the key stops at the boundary (0.6), its neighbours are repaired (0.3),
   every requirement holds. One Ctrl+Z restores the animation exactly; Ctrl+Shift+Z brings the
   repaired result back exactly (the repair is inside Blender's own Move undo step).
2. Freeze the key with local constraints and drag again: there is no acceptable repair, the
   animation stays exactly as it was, the status names the conflicting requirements, and one
   Ctrl+Z restores the state before the drag.
Screenshots of the Graph Editor with the overlay are written to $MIEN_SCREENSHOTS.
"""
import os
import sys

import bpy

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import common
from common import all_keys, ev, key_to_window, keys, screenshot

from conftest import REQ_JAW_STEP  # tests/blender/conftest.py

REQ = REQ_JAW_STEP


def O():
    return bpy.data.objects["Face"]  # references die on undo: look it up each time


def scenario(res):
    win, area = yield from common.face_in_graph_editor(
        REQ, {"JawOpen": [(1, 0.0), (10, 0.2), (20, 0.0), (60, 0.0)], "Smile": [(1, 0.1), (30, 1.0), (60, 0.1)]})
    before = all_keys(O())

    # ---- 1. drag past the feasible range
    x, y = key_to_window(area, 10, 0.2)
    ev(win, 'MOUSEMOVE', 'NOTHING', x, y)
    yield 0.2
    ev(win, 'LEFTMOUSE', 'PRESS', x, y)
    ev(win, 'LEFTMOUSE', 'RELEASE', x, y)
    yield 0.4
    fc = common.compat.find_fcurve(O().data.shape_keys, 'key_blocks["JawOpen"].value')
    sel = [k.select_control_point for k in fc.keyframe_points]
    res.check(sel == [False, True, False, False], "click selected the key at frame 10 (%s)" % sel)
    ev(win, 'G', 'PRESS', x, y, unicode='g')
    ev(win, 'G', 'RELEASE', x, y)
    yield 0.3
    _, y_top = key_to_window(area, 10, 0.98)
    steps = 14
    for i in range(1, steps + 1):
        ev(win, 'MOUSEMOVE', 'NOTHING', x, y + (y_top - y) * i / steps)
        yield 0.08
        if i == steps // 2:
            yield 0.3
            screenshot(win, "drag_middle.png")
    yield 0.4
    v_mid = keys(O(), "JawOpen")[1][1]
    res.check(v_mid <= 0.6 + 2e-3, "during the drag the key is held at the boundary (%.4f)" % v_mid)
    screenshot(win, "drag_at_boundary.png")
    ev(win, 'LEFTMOUSE', 'PRESS', x, y_top)
    ev(win, 'LEFTMOUSE', 'RELEASE', x, y_top)
    yield 1.0
    k = keys(O(), "JawOpen")
    res.check(abs(k[1][0] - 10) < 1e-6, "the key kept its frame (%g)" % k[1][0])
    res.check(abs(k[1][1] - 0.6) < 2e-3, "the key stopped at the boundary 0.6 (%.4f)" % k[1][1])
    res.check(abs(k[0][1] - 0.3) < 2e-3 and abs(k[2][1] - 0.3) < 2e-3,
              "the neighbours were repaired to 0.3 (%.4f, %.4f)" % (k[0][1], k[2][1]))
    res.check(k[3] == (60.0, 0.0), "the key outside the window is untouched")
    s = common.sessions.get_session()
    res.check(s.pending is None, "the edit was committed after the confirm")
    v = common.real_violations(s)
    res.check(v == [], "every requirement holds after the drag (%d violations)" % len(v))
    after = all_keys(O())
    shot = screenshot(win, "drag_confirmed.png")
    # the overlay is really drawn (paper 3.6): the key still selected, its feasible bands in
    # orange, the key in the set colour, the repaired neighbours free (green), the key outside
    # the window blocking (red)
    px = common.load_png(shot)
    from mien import overlay as mdraw, key_status
    band = mdraw.BAND_COLOR[:3]
    res.check(common.color_near(px, *key_to_window(area, 35, 0.6), band) > 0,
              "the time band of the grabbed key is drawn (orange line at its value)")
    res.check(common.color_near(px, *key_to_window(area, 10, 0.45), band) > 0,
              "the value band of the grabbed key is drawn (orange line at its frame)")
    for (f, val), st, what in (((10, 0.6), key_status.SET, "the grabbed key in the set colour"),
                               ((20, 0.3), key_status.FREE, "a repaired neighbour in the free colour"),
                               ((60, 0.0), key_status.BLOCKING, "the key outside the window in the blocking colour")):
        n = common.color_near(px, *key_to_window(area, f, val), key_status.DEFAULT_COLORS[st][:3], radius=4)
        res.check(n >= 9, "%s (%d pixels)" % (what, n))
    # the insertion region of the active channel (paper Figure 8) and the Mien sidebar tab
    bpy.context.scene.mien.show_insertion = True
    found, tabs = yield from common.open_sidebar_tab(win, area, "Mien")
    res.check(found, "the Mien tab of the sidebar was opened (tabs read: %s)" % tabs)
    for r in area.regions:
        r.tag_redraw()
    yield 0.8
    shot = screenshot(win, "insertion_region.png")
    # the panel as it reads on the screen after the drag
    ui = next(r for r in area.regions if r.type == 'UI')
    text = common.words_text(common.ocr_words(common.load_png(shot), ui.x, ui.y, ui.width,
                                              ui.height))
    print("panel after the drag:", text, flush=True)
    want = ["Live Enforcement", "Face: 2 channels, 2 animated", "stopped at the feasible boundary",
            "Blocking Policy", "Local Window"]
    missing = [w for w in want if w.lower() not in text.lower()]
    res.check(not missing, "the panel shows enforcement on, the object and the last edit's "
              "result (missing %s in %r)" % (missing, text))
    res.check("..." not in text, "no label of the Mien tab is clipped at the default sidebar width")
    # between the keys at 20 (0.3) and 60 (0.0) a new key may take values in [0, 0.3] only
    # (steps of at most 0.3 to both): the region is drawn at (50, 0.25), not at (50, 0.45)
    # (points off the curves and the bands)
    px = common.load_png(shot)
    xi, yi = key_to_window(area, 50, 0.25)
    xo, yo = key_to_window(area, 50, 0.45)
    inside, outside = px[int(yi), int(xi), :3], px[int(yo), int(xo), :3]
    res.check(inside[2] > outside[2] + 0.08 and inside[2] > inside[0] + 0.1,
              "the insertion region is drawn where a key fits and not where it does not (%s vs %s)"
              % (inside.round(2).tolist(), outside.round(2).tolist()))
    bpy.context.scene.mien.show_insertion = False
    yield 0.3

    ev(win, 'Z', 'PRESS', x, y_top, ctrl=True, unicode='z')
    ev(win, 'Z', 'RELEASE', x, y_top, ctrl=True)
    yield 1.0
    res.check(all_keys(O()) == before, "one Ctrl+Z restores the animation exactly")
    ev(win, 'Z', 'PRESS', x, y_top, ctrl=True, shift=True, unicode='Z')
    ev(win, 'Z', 'RELEASE', x, y_top, ctrl=True, shift=True)
    yield 1.0
    res.check(all_keys(O()) == after, "Ctrl+Shift+Z brings the repaired result back exactly")
    ev(win, 'Z', 'PRESS', x, y_top, ctrl=True, unicode='z')
    ev(win, 'Z', 'RELEASE', x, y_top, ctrl=True)
    yield 1.0
    res.check(all_keys(O()) == before, "undone again")

    # ---- 2. a drag with no acceptable repair
    s = common.sessions.get_session()
    fc = common.compat.find_fcurve(O().data.shape_keys, 'key_blocks["JawOpen"].value')
    for i, kp in enumerate(fc.keyframe_points):
        kp.select_control_point = (i == 1)
    r1 = bpy.ops.mien.add_local_constraint('EXEC_DEFAULT', True, kind='VALUE_RANGE', lo=0.19999, hi=0.20001,
                                           name="hold jaw value")
    r2 = bpy.ops.mien.add_local_constraint('EXEC_DEFAULT', True, kind='TIME_RANGE', lo=9.99, hi=10.01,
                                           name="hold jaw time")
    res.check(r1 == {'FINISHED'} and r2 == {'FINISHED'}, "local constraints added")
    yield 0.5
    frozen = all_keys(O())
    res.check(frozen == before, "adding constraints that already hold changed nothing")
    x, y = key_to_window(area, 10, 0.2)
    ev(win, 'MOUSEMOVE', 'NOTHING', x, y)
    yield 0.2
    ev(win, 'G', 'PRESS', x, y, unicode='g')
    ev(win, 'G', 'RELEASE', x, y)
    yield 0.3
    _, y_top = key_to_window(area, 14, 0.7)
    x_right, _ = key_to_window(area, 14, 0.7)
    for i in range(1, 9):
        ev(win, 'MOUSEMOVE', 'NOTHING', x + (x_right - x) * i / 8, y + (y_top - y) * i / 8)
        yield 0.08
    yield 0.4
    res.check(keys(O(), "JawOpen")[1] == (10.0, keys(O(), "JawOpen")[1][1]) and
              abs(keys(O(), "JawOpen")[1][1] - 0.2) < 1e-6,
              "during a drag with no repair the key stays at its good place")
    shot = screenshot(win, "drag_no_repair.png")
    n = common.color_near(common.load_png(shot), *key_to_window(area, 10, 0.2), (1.0, 0.15, 0.15),
                          tol=0.15, radius=8)
    res.check(n >= 10, "the stuck key is marked with a red cross (%d pixels)" % n)
    ev(win, 'LEFTMOUSE', 'PRESS', x_right, y_top)
    ev(win, 'LEFTMOUSE', 'RELEASE', x_right, y_top)
    yield 1.0
    res.check(all_keys(O()) == frozen, "after confirming, the animation is exactly the last good state")
    s = common.sessions.get_session()
    status = s.status
    res.check("no acceptable repair" in status, "the status says there is no acceptable repair")
    names = bpy.context.scene.mien.last_conflict_requirements
    res.check("hold jaw" in names or "hold jaw" in status,
              "the conflicting requirements are named (%r / %r)" % (names, status))
    screenshot(win, "drag_no_repair_confirmed.png")
    ev(win, 'Z', 'PRESS', x, y, ctrl=True, unicode='z')
    ev(win, 'Z', 'RELEASE', x, y, ctrl=True)
    yield 1.0
    res.check(all_keys(O()) == frozen, "one Ctrl+Z restores the state before the drag exactly")
    s = common.sessions.get_session()
    locals_ = [r["name"] for r in s.model.requirements().get("requirements", [])
               if r.get("scope") == "local"]
    res.check("hold jaw time" in locals_, "undoing the drag kept the local constraints (%s)" % locals_)


common.run(scenario)
